// Small classic NLPs with known optima, for testing every backend through the NLP contract.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "backends/nlp/nlp.hpp"

namespace tb::testing {

/// A dense small NLP given by lambdas; Hessian of the Lagrangian by the provided callback (lower triangle, dense).
class DenseNlp : public Nlp {
 public:
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  std::string label;
  int n = 0, m = 0;
  Vec w_l, w_u, g_l, g_u, w0;
  std::function<double(const Vec&)> f;
  std::function<Vec(const Vec&)> grad_f;
  std::function<Vec(const Vec&)> c;
  std::function<Mat(const Vec&)> jac_c;                            // m x n dense
  std::function<Mat(const Vec&, double, const Vec&)> hess_lag;     // n x n dense (full symmetric)
  double f_star = 0;                                               // known optimal objective
  Vec w_star;                                                      // known optimum (may be empty)

  std::string name() const override { return label; }
  int num_variables() const override { return n; }
  int num_constraints() const override { return m; }
  void bounds(VecRef wl, VecRef wu, VecRef gl, VecRef gu) const override {
    wl = w_l;
    wu = w_u;
    gl = g_l;
    gu = g_u;
  }
  void initial_point(VecRef x) const override { x = w0; }
  const Sparsity& jacobian_sparsity() const override {
    if (jac_.rows.empty())
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) jac_.rows.push_back(i), jac_.cols.push_back(j);
    return jac_;
  }
  const Sparsity& hessian_sparsity() const override {
    if (hes_.rows.empty())
      for (int i = 0; i < n; ++i)
        for (int j = 0; j <= i; ++j) hes_.rows.push_back(i), hes_.cols.push_back(j);
    return hes_;
  }
  bool has_exact_hessian() const override { return static_cast<bool>(hess_lag); }
  double objective(CVecRef x) override { return f(x); }
  void gradient(CVecRef x, VecRef g) override { g = grad_f(x); }
  void constraints(CVecRef x, VecRef cv) override { cv = c(x); }
  void jacobian_values(CVecRef x, VecRef v) override {
    const Mat J = jac_c(x);
    int k = 0;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) v(k++) = J(i, j);
  }
  void hessian_values(CVecRef x, double sigma, CVecRef lambda, VecRef v) override {
    const Mat H = hess_lag(x, sigma, lambda);
    int k = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= i; ++j) v(k++) = H(i, j);
  }

 private:
  mutable Sparsity jac_, hes_;
};

/// Hock-Schittkowski 71: min x1 x4 (x1+x2+x3) + x3, x1x2x3x4 >= 25, sum x^2 = 40, 1 <= x <= 5.
/// Optimum f* = 17.0140173, x* = (1, 4.7429994, 3.8211503, 1.3794082).
inline std::unique_ptr<DenseNlp> hs071() {
  auto p = std::make_unique<DenseNlp>();
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  p->label = "hs071";
  p->n = 4;
  p->m = 2;
  p->w_l = Vec::Constant(4, 1.0);
  p->w_u = Vec::Constant(4, 5.0);
  p->g_l = Vec(2);
  p->g_l << 25.0, 40.0;
  p->g_u = Vec(2);
  p->g_u << kInf, 40.0;
  p->w0 = Vec(4);
  p->w0 << 1.0, 5.0, 5.0, 1.0;
  p->f = [](const Vec& x) { return x(0) * x(3) * (x(0) + x(1) + x(2)) + x(2); };
  p->grad_f = [](const Vec& x) {
    Vec g(4);
    g << x(3) * (2 * x(0) + x(1) + x(2)), x(0) * x(3), x(0) * x(3) + 1.0, x(0) * (x(0) + x(1) + x(2));
    return g;
  };
  p->c = [](const Vec& x) {
    Vec c(2);
    c << x.prod(), x.squaredNorm();
    return c;
  };
  p->jac_c = [](const Vec& x) {
    Mat J(2, 4);
    J << x(1) * x(2) * x(3), x(0) * x(2) * x(3), x(0) * x(1) * x(3), x(0) * x(1) * x(2), 2 * x(0), 2 * x(1), 2 * x(2),
        2 * x(3);
    return J;
  };
  p->hess_lag = [](const Vec& x, double s, const Vec& l) {
    Mat H = Mat::Zero(4, 4);
    // objective
    H(0, 0) += s * 2 * x(3);
    H(1, 0) += s * x(3);
    H(2, 0) += s * x(3);
    H(3, 0) += s * (2 * x(0) + x(1) + x(2));
    H(3, 1) += s * x(0);
    H(3, 2) += s * x(0);
    // product constraint
    H(1, 0) += l(0) * x(2) * x(3);
    H(2, 0) += l(0) * x(1) * x(3);
    H(3, 0) += l(0) * x(1) * x(2);
    H(2, 1) += l(0) * x(0) * x(3);
    H(3, 1) += l(0) * x(0) * x(2);
    H(3, 2) += l(0) * x(0) * x(1);
    // sum of squares
    for (int i = 0; i < 4; ++i) H(i, i) += l(1) * 2;
    return Mat(H.selfadjointView<Eigen::Lower>());
  };
  p->f_star = 17.014017289;
  p->w_star = Vec(4);
  p->w_star << 1.0, 4.742999637, 3.821149984, 1.379408291;
  return p;
}

/// Hock-Schittkowski 35: min 9 - 8x1 - 6x2 - 4x3 + 2x1^2 + 2x2^2 + x3^2 + 2x1x2 + 2x1x3,
/// x1 + x2 + 2 x3 <= 3, x >= 0. f* = 1/9, x* = (4/3, 7/9, 4/9).
inline std::unique_ptr<DenseNlp> hs035() {
  auto p = std::make_unique<DenseNlp>();
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  p->label = "hs035";
  p->n = 3;
  p->m = 1;
  p->w_l = Vec::Zero(3);
  p->w_u = Vec::Constant(3, kInf);
  p->g_l = Vec::Constant(1, -kInf);
  p->g_u = Vec::Constant(1, 3.0);
  p->w0 = Vec::Constant(3, 0.5);
  Mat Q(3, 3);
  Q << 4, 2, 2, 2, 4, 0, 2, 0, 2;
  Vec b(3);
  b << -8, -6, -4;
  p->f = [Q, b](const Vec& x) { return 9.0 + b.dot(x) + 0.5 * x.dot(Q * x); };
  p->grad_f = [Q, b](const Vec& x) { return Vec(b + Q * x); };
  p->c = [](const Vec& x) { return Vec::Constant(1, x(0) + x(1) + 2 * x(2)); };
  p->jac_c = [](const Vec&) {
    Mat J(1, 3);
    J << 1, 1, 2;
    return J;
  };
  p->hess_lag = [Q](const Vec&, double s, const Vec&) { return Mat(s * Q); };
  p->f_star = 1.0 / 9.0;
  p->w_star = Vec(3);
  p->w_star << 4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0;
  return p;
}

/// Rosenbrock on the unit disc: min (1-x)^2 + 100 (y - x^2)^2, x^2 + y^2 <= 1.
/// f* = 0.0456748087, x* = (0.7864151, 0.6176983).
inline std::unique_ptr<DenseNlp> rosenbrock_disc() {
  auto p = std::make_unique<DenseNlp>();
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  p->label = "rosenbrock_disc";
  p->n = 2;
  p->m = 1;
  p->w_l = Vec::Constant(2, -kInf);
  p->w_u = Vec::Constant(2, kInf);
  p->g_l = Vec::Constant(1, -kInf);
  p->g_u = Vec::Constant(1, 1.0);
  p->w0 = Vec::Zero(2);
  p->f = [](const Vec& x) { return std::pow(1 - x(0), 2) + 100 * std::pow(x(1) - x(0) * x(0), 2); };
  p->grad_f = [](const Vec& x) {
    Vec g(2);
    g << -2 * (1 - x(0)) - 400 * x(0) * (x(1) - x(0) * x(0)), 200 * (x(1) - x(0) * x(0));
    return g;
  };
  p->c = [](const Vec& x) { return Vec::Constant(1, x.squaredNorm()); };
  p->jac_c = [](const Vec& x) {
    Mat J(1, 2);
    J << 2 * x(0), 2 * x(1);
    return J;
  };
  p->hess_lag = [](const Vec& x, double s, const Vec& l) {
    Mat H(2, 2);
    H << s * (2 - 400 * (x(1) - 3 * x(0) * x(0))) + 2 * l(0), -400 * s * x(0), -400 * s * x(0), 200 * s + 2 * l(0);
    return H;
  };
  p->f_star = 0.0456748087;
  p->w_star = Vec(2);
  p->w_star << 0.7864151, 0.6176983;
  return p;
}

/// Infeasible: x^2 + y^2 <= 1 and x + y >= 3 (no point satisfies both).
inline std::unique_ptr<DenseNlp> infeasible_toy() {
  auto p = std::make_unique<DenseNlp>();
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  p->label = "infeasible_toy";
  p->n = 2;
  p->m = 2;
  p->w_l = Vec::Constant(2, -10);
  p->w_u = Vec::Constant(2, 10);
  p->g_l = Vec(2);
  p->g_l << -kInf, 3.0;
  p->g_u = Vec(2);
  p->g_u << 1.0, kInf;
  p->w0 = Vec::Zero(2);
  p->f = [](const Vec& x) { return x.squaredNorm(); };
  p->grad_f = [](const Vec& x) { return Vec(2 * x); };
  p->c = [](const Vec& x) {
    Vec c(2);
    c << x.squaredNorm(), x(0) + x(1);
    return c;
  };
  p->jac_c = [](const Vec& x) {
    Mat J(2, 2);
    J << 2 * x(0), 2 * x(1), 1, 1;
    return J;
  };
  p->hess_lag = [](const Vec&, double s, const Vec& l) { return Mat((2 * s + 2 * l(0)) * Mat::Identity(2, 2)); };
  p->f_star = std::nan("");
  return p;
}

/// Hard for an iteration budget: the n-dimensional extended Rosenbrock from a far start
/// (unconstrained but for one loose inequality); with max_iter = 5 no backend converges.
inline std::unique_ptr<DenseNlp> extended_rosenbrock(int n = 20) {
  auto p = std::make_unique<DenseNlp>();
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  p->label = "extended_rosenbrock";
  p->n = n;
  p->m = 1;
  p->w_l = Vec::Constant(n, -kInf);
  p->w_u = Vec::Constant(n, kInf);
  p->g_l = Vec::Constant(1, -kInf);
  p->g_u = Vec::Constant(1, 1e6);
  p->w0 = Vec::Constant(n, -1.2);
  p->f = [n](const Vec& x) {
    double s = 0;
    for (int i = 0; i + 1 < n; ++i) s += 100 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1 - x(i), 2);
    return s;
  };
  p->grad_f = [n](const Vec& x) {
    Vec g = Vec::Zero(n);
    for (int i = 0; i + 1 < n; ++i) {
      const double r = x(i + 1) - x(i) * x(i);
      g(i) += -400 * x(i) * r - 2 * (1 - x(i));
      g(i + 1) += 200 * r;
    }
    return g;
  };
  p->c = [](const Vec& x) { return Vec::Constant(1, x.squaredNorm()); };
  p->jac_c = [](const Vec& x) { return Mat(2 * x.transpose()); };
  p->hess_lag = [n](const Vec& x, double s, const Vec& l) {
    Mat H = Mat::Zero(n, n);
    for (int i = 0; i + 1 < n; ++i) {
      H(i, i) += s * (1200 * x(i) * x(i) - 400 * x(i + 1) + 2);
      H(i, i + 1) += -400 * s * x(i);
      H(i + 1, i) += -400 * s * x(i);
      H(i + 1, i + 1) += 200 * s;
    }
    H += 2 * l(0) * Mat::Identity(n, n);
    return H;
  };
  p->f_star = 0.0;
  p->w_star = Vec::Ones(n);
  return p;
}

/// An ill-conditioned convex quadratic: min 1/2 sum_i a_i (x_i - 1)^2  s.t.  sum_i x_i = n / 2, with a_i
/// log-spaced from 1 to kappa. Optimum x_i = 1 - mu / a_i, mu = (n / 2) / sum_i (1 / a_i). A BFGS matrix
/// started at the identity needs many updates here, so step-based stopping tests fire early.
inline std::unique_ptr<DenseNlp> ill_conditioned_quadratic(int n = 40, double kappa = 1e6) {
  auto p = std::make_unique<DenseNlp>();
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  p->label = "ill_conditioned_quadratic";
  p->n = n;
  p->m = 1;
  Vec a(n);
  for (int i = 0; i < n; ++i) a(i) = std::pow(kappa, static_cast<double>(i) / (n - 1));
  p->w_l = Vec::Constant(n, -kInf);
  p->w_u = Vec::Constant(n, kInf);
  p->g_l = p->g_u = Vec::Constant(1, 0.5 * n);
  p->w0 = Vec::Constant(n, 3.0);
  p->f = [a](const Vec& x) { return 0.5 * (a.array() * (x.array() - 1).square()).sum(); };
  p->grad_f = [a](const Vec& x) { return Vec(a.array() * (x.array() - 1)); };
  p->c = [](const Vec& x) { return Vec::Constant(1, x.sum()); };
  p->jac_c = [n](const Vec&) { return Mat(Mat::Ones(1, n)); };
  p->hess_lag = [a](const Vec&, double s, const Vec&) { return Mat((s * a).asDiagonal()); };
  const double mu = 0.5 * n / a.cwiseInverse().sum();
  p->w_star = (1.0 - mu * a.cwiseInverse().array()).matrix();
  p->f_star = 0.5 * mu * mu * a.cwiseInverse().sum();
  return p;
}

}  // namespace tb::testing
