// The NLP contract's shared pieces (backends/nlp): the counting wrapper every backend's solve runs on
// (counts per kind of call, values and arguments passed through unchanged, structure queries not counted)
// and the sparse products of a triplet pattern, against dense matrices built here.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "backends/nlp/counting_nlp.hpp"
#include "backends/nlp/nlp.hpp"

namespace tb {
namespace test_counting_nlp {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// n = 2, m = 1: f = w0^2 + 3 w1, c = w0 w1, and what the last call was given.
class Probe final : public Nlp {
 public:
  std::string name() const override { return "probe"; }
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 1; }
  void bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const override {
    w_l << -1, -2;
    w_u << 1, 2;
    g_l << 0.5;
    g_u << kInf;
  }
  void initial_point(VecRef w0) const override { w0 << 0.25, -0.75; }
  const Sparsity& jacobian_sparsity() const override { return jac_; }
  const Sparsity& hessian_sparsity() const override { return hes_; }
  bool has_exact_hessian() const override { return false; }
  double objective(CVecRef w) override { return w(0) * w(0) + 3 * w(1); }
  void gradient(CVecRef w, VecRef g) override { g << 2 * w(0), 3; }
  void constraints(CVecRef w, VecRef c) override { c << w(0) * w(1); }
  void jacobian_values(CVecRef w, VecRef v) override { v << w(1), w(0); }
  void hessian_values(CVecRef w, double sigma, CVecRef lambda, VecRef v) override {
    last_sigma = sigma;
    last_lambda = lambda(0);
    v << 2 * sigma, lambda(0) + 0 * w(0);  // (0,0): sigma f'' ; (1,0): lambda c''
  }
  double last_sigma = -1, last_lambda = -1;

 private:
  Sparsity jac_{{0, 0}, {0, 1}};
  Sparsity hes_{{0, 1}, {0, 0}};
};

TEST(CountingNlpWrapper, CountsEachKindOfCallAndForwardsValues) {
  Probe inner;
  CountingNlp nlp(inner);
  // Structure: the inner NLP's, and not counted.
  EXPECT_EQ(nlp.name(), "probe");
  EXPECT_EQ(nlp.num_variables(), 2);
  EXPECT_EQ(nlp.num_constraints(), 1);
  EXPECT_FALSE(nlp.has_exact_hessian());
  EXPECT_EQ(&nlp.jacobian_sparsity(), &inner.jacobian_sparsity());
  EXPECT_EQ(&nlp.hessian_sparsity(), &inner.hessian_sparsity());
  VectorXd wl(2), wu(2), gl(1), gu(1), w0(2);
  nlp.bounds(wl, wu, gl, gu);
  nlp.initial_point(w0);
  EXPECT_EQ(wl, (VectorXd{{-1, -2}}));
  EXPECT_EQ(wu, (VectorXd{{1, 2}}));
  EXPECT_EQ(gl(0), 0.5);
  EXPECT_EQ(gu(0), kInf);
  EXPECT_EQ(w0, (VectorXd{{0.25, -0.75}}));
  const EvalCounts none = nlp.counts();
  EXPECT_EQ(none.f + none.grad + none.con + none.jac + none.hess, 0);
  EXPECT_EQ(nlp.eval_seconds(), 0.0);

  // Values: f = 0.25^2 - 2.25 = -2.1875, grad = (0.5, 3), c = -0.1875, J = (-0.75, 0.25).
  VectorXd g(2), c(1), j(2), h(2);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(nlp.objective(w0), -2.1875);
  for (int k = 0; k < 2; ++k) nlp.gradient(w0, g);
  nlp.constraints(w0, c);
  for (int k = 0; k < 4; ++k) nlp.jacobian_values(w0, j);
  nlp.hessian_values(w0, 0.5, VectorXd::Constant(1, -4.0), h);
  EXPECT_EQ(g, (VectorXd{{0.5, 3}}));
  EXPECT_EQ(c(0), -0.1875);
  EXPECT_EQ(j, (VectorXd{{-0.75, 0.25}}));
  EXPECT_EQ(h, (VectorXd{{1.0, -4.0}}));
  EXPECT_EQ(inner.last_sigma, 0.5);
  EXPECT_EQ(inner.last_lambda, -4.0);
  const EvalCounts n = nlp.counts();
  EXPECT_EQ(n.f, 3);
  EXPECT_EQ(n.grad, 2);
  EXPECT_EQ(n.con, 1);
  EXPECT_EQ(n.jac, 4);
  EXPECT_EQ(n.hess, 1);
  // Time inside the evaluations only: measured (eleven evaluations on a nanosecond clock) and finite.
  EXPECT_GT(nlp.eval_seconds(), 0.0);
  EXPECT_TRUE(std::isfinite(nlp.eval_seconds()));
}

/// A 3 x 4 matrix in triplets with a duplicate entry (1, 2) given twice (they add up), and its dense form.
struct Triplets {
  Sparsity p{{0, 1, 2, 1, 0, 1}, {0, 2, 3, 2, 3, 0}};
  std::vector<double> v{2.0, 1.5, -3.0, 0.5, 4.0, -1.0};
  MatrixXd dense() const {
    MatrixXd A(3, 4);
    A << 2, 0, 0, 4,  //
        -1, 0, 2, 0,  // 1.5 + 0.5 at (1, 2)
        0, 0, 0, -3;
    return A;
  }
};

TEST(SparseProducts, TimesAndTransposeTimesAddToTheTarget) {
  const Triplets t;
  const VectorXd x{{1.0, -2.0, 0.5, 3.0}}, z{{-1.0, 0.25, 2.0}};
  VectorXd y{{10.0, 20.0, 30.0}};
  add_times(t.p, t.v.data(), x, y);
  // A x = (2 + 12, -1 + 1, -9) = (14, 0, -9), added to (10, 20, 30).
  EXPECT_EQ(y, (VectorXd{{24.0, 20.0, 21.0}}));
  EXPECT_EQ(y - (VectorXd{{10.0, 20.0, 30.0}}), t.dense() * x);

  VectorXd u = VectorXd::Constant(4, 1.0);
  add_transpose_times(t.p, t.v.data(), z, u);
  // A^T z = (-2 - 0.25, 0, 0.5, -4 - 6) = (-2.25, 0, 0.5, -10), added to ones.
  EXPECT_EQ(u, (VectorXd{{-1.25, 1.0, 1.5, -9.0}}));
  EXPECT_EQ(u - VectorXd::Constant(4, 1.0), t.dense().transpose() * z);
}

TEST(SparseProducts, SymmetricTimesMirrorsTheLowerTriangle) {
  // H = [[4, 1, 0], [1, 3, -2], [0, -2, 5]] by its lower triangle, the (2, 1) entry split in two.
  const Sparsity p{{0, 1, 1, 2, 2, 2}, {0, 0, 1, 1, 1, 2}};
  const std::vector<double> v{4.0, 1.0, 3.0, -1.5, -0.5, 5.0};
  MatrixXd H(3, 3);
  H << 4, 1, 0, 1, 3, -2, 0, -2, 5;
  const VectorXd x{{1.0, 2.0, -1.0}};
  VectorXd y = VectorXd::Zero(3);
  add_symmetric_times(p, v.data(), x, y);
  // H x = (4 + 2, 1 + 6 + 2, -4 - 5) = (6, 9, -9); a diagonal entry is not counted twice.
  EXPECT_EQ(y, (VectorXd{{6.0, 9.0, -9.0}}));
  EXPECT_EQ(y, H * x);
}

}  // namespace test_counting_nlp
}  // namespace tb
