// Any NLP's derivatives through the NLP contract alone, against finite differences of its own values: the
// objective's gradient, the constraint Jacobian (its pattern's entries, duplicates summed; entries outside
// the pattern must vanish) and the Lagrangian's Hessian sigma Hess f + sum lambda_j Hess c_j (the lower
// triangle of its pattern, mirrored) against differences of sigma grad f + J^T lambda.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <string>

#include "backends/nlp/nlp.hpp"
#include "tests/derivative_check.hpp"

namespace tb::testing {

inline void expect_nlp_derivatives(Nlp& nlp, const Eigen::VectorXd& w, unsigned seed, double tol = 1e-7) {
  namespace dc = derivative_check;
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  SCOPED_TRACE(nlp.name() + ", seed " + std::to_string(seed));
  auto dense_jacobian = [&](const Vec& x) {
    const Sparsity& p = nlp.jacobian_sparsity();
    Vec v(p.nnz());
    nlp.jacobian_values(x, v);
    Mat J = Mat::Zero(m, n);
    for (int k = 0; k < p.nnz(); ++k) J(p.rows[k], p.cols[k]) += v(k);
    return J;
  };
  auto in_jacobian = [&](int i, int j) {
    const Sparsity& p = nlp.jacobian_sparsity();
    for (int k = 0; k < p.nnz(); ++k)
      if (p.rows[k] == i && p.cols[k] == j) return true;
    return false;
  };
  auto all = [](int, int) { return true; };

  const dc::Fn f = [&](const Vec& x) { return Vec::Constant(1, nlp.objective(x)); };
  Vec g(n);
  nlp.gradient(w, g);
  const dc::Report rg = dc::check_dense(f, w, g.transpose(), all);
  EXPECT_LT(rg.worst, tol) << "gradient: " << rg.describe();
  EXPECT_EQ(rg.checked, n);

  if (m > 0) {
    const dc::Fn c = [&](const Vec& x) {
      Vec v(m);
      nlp.constraints(x, v);
      return v;
    };
    const dc::Report rj = dc::check_dense(c, w, dense_jacobian(w), in_jacobian);
    EXPECT_LT(rj.worst, tol) << "Jacobian: " << rj.describe();
    EXPECT_EQ(rj.nonzero_outside, 0) << rj.describe();
    EXPECT_GT(rj.checked, 0);
  }

  if (!nlp.has_exact_hessian()) return;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  Vec lambda(m);
  for (int j = 0; j < m; ++j) lambda(j) = U(gen);
  const double sigma = 0.7;
  const dc::Fn grad_lagrangian = [&](const Vec& x) {
    Vec gx(n);
    nlp.gradient(x, gx);
    Vec r = sigma * gx;
    if (m > 0) r += dense_jacobian(x).transpose() * lambda;
    return r;
  };
  const Sparsity& hp = nlp.hessian_sparsity();
  Vec hv(hp.nnz());
  nlp.hessian_values(w, sigma, lambda, hv);
  Mat H = Mat::Zero(n, n);
  for (int k = 0; k < hp.nnz(); ++k) {
    ASSERT_GE(hp.rows[k], hp.cols[k]) << "the Hessian's pattern is its lower triangle";
    H(hp.rows[k], hp.cols[k]) += hv(k);
    if (hp.rows[k] != hp.cols[k]) H(hp.cols[k], hp.rows[k]) += hv(k);
  }
  auto in_hessian = [&](int i, int j) {
    for (int k = 0; k < hp.nnz(); ++k)
      if ((hp.rows[k] == i && hp.cols[k] == j) || (hp.rows[k] == j && hp.cols[k] == i)) return true;
    return false;
  };
  const dc::Report rh = dc::check_dense(grad_lagrangian, w, H, in_hessian);
  EXPECT_LT(rh.worst, tol) << "Hessian of the Lagrangian: " << rh.describe();
  EXPECT_EQ(rh.nonzero_outside, 0) << rh.describe();
  EXPECT_GT(rh.checked, 0);
}

/// A point near w0 strictly inside the bounds (a random shift of up to `spread` times max(1, |w0_i|)).
inline Eigen::VectorXd near_start(const Nlp& nlp, unsigned seed, double spread = 0.3) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  Eigen::VectorXd w0(n), wl(n), wu(n), gl(m), gu(m);
  nlp.initial_point(w0);
  nlp.bounds(wl, wu, gl, gu);
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int i = 0; i < n; ++i) {
    w0(i) += spread * std::max(1.0, std::abs(w0(i))) * U(gen);
    const double lo = wl(i) + 1e-3 * (wu(i) - wl(i)), hi = wu(i) - 1e-3 * (wu(i) - wl(i));
    if (std::isfinite(lo) && std::isfinite(hi)) w0(i) = std::clamp(w0(i), lo, hi);
    else if (std::isfinite(wl(i))) w0(i) = std::max(w0(i), wl(i) + 1e-3);
    else if (std::isfinite(wu(i))) w0(i) = std::min(w0(i), wu(i) - 1e-3);
  }
  return w0;
}

}  // namespace tb::testing
