// The sqp backend's sparse KKT matrix (backends/sqp/sqp_kkt.hpp) against the same matrix built dense:
// its product (used by iterative refinement), its solve and its inertia, with duplicate Hessian
// entries, a decoupled (fixed) variable and a free row, under both orderings.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "backends/sqp/sqp_kkt.hpp"
#include "tests/backends/dense_newton_matrix.hpp"

namespace tb::test_sqp_kkt {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Case {
  int n = 7, m = 4;
  Sparsity h, a;
  std::vector<double> hv, av;
  std::vector<char> fixed, free_row;
  double s = 0.7;
  VectorXd dx, dy;

  Case() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    // lower-triangle Hessian: diagonal, a band, and one entry given twice (summed)
    for (int i = 0; i < n; ++i) h.rows.push_back(i), h.cols.push_back(i), hv.push_back(2 + u(rng));
    for (int i = 1; i < n; ++i) h.rows.push_back(i), h.cols.push_back(i - 1), hv.push_back(u(rng));
    h.rows.push_back(4), h.cols.push_back(3), hv.push_back(0.3);
    for (int j = 0; j < m; ++j)
      for (int i = j; i < n; i += 2) a.rows.push_back(j), a.cols.push_back(i), av.push_back(u(rng));
    fixed.assign(n, 0);
    fixed[5] = 1;
    free_row.assign(m, 0);
    free_row[2] = 1;
    dx = VectorXd::Zero(n);
    dy = VectorXd::Zero(m);
    for (int i = 0; i < n; ++i) dx(i) = 0.5 + 0.5 * (1 + u(rng));
    for (int j = 0; j < m; ++j) dy(j) = 1e-3 * (1 + u(rng) + 1.0);
  }

  MatrixXd dense() const {
    return test_dense_newton::dense_newton_matrix(n, m, h, hv, s, a, av, dx, dy, fixed, free_row);
  }
};

class SparseKktOrderings : public ::testing::TestWithParam<sqp::KktOrdering> {};

TEST_P(SparseKktOrderings, ProductSolveAndInertiaMatchTheDenseMatrix) {
  Case c;
  sqp::SparseKkt kkt;
  kkt.analyze(c.n, c.m, c.h, c.a, c.fixed, c.free_row, GetParam());
  kkt.set_values(c.hv.data(), c.s, c.av.data());
  const MatrixXd K = c.dense();
  const VectorXd x = VectorXd::LinSpaced(c.n + c.m, -1.0, 2.0);

  VectorXd y;
  kkt.multiply(c.dx, c.dy, x, y);
  EXPECT_LE((y - K * x).lpNorm<Eigen::Infinity>(), 1e-14 * (1 + (K * x).lpNorm<Eigen::Infinity>()));

  sqp::Inertia in;
  ASSERT_TRUE(kkt.factor(c.dx, c.dy, &in));
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(K);
  int pos = 0, neg = 0;
  for (int k = 0; k < K.rows(); ++k) (eig.eigenvalues()(k) > 0 ? pos : neg)++;
  EXPECT_EQ(in.positive, pos);
  EXPECT_EQ(in.negative, neg);
  EXPECT_EQ(in.zero, 0);

  VectorXd b = K * x;
  kkt.solve(b);
  EXPECT_LE((b - x).lpNorm<Eigen::Infinity>(), 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Orderings, SparseKktOrderings,
                         ::testing::Values(sqp::KktOrdering::kDualFirst, sqp::KktOrdering::kAmd));

}  // namespace
}  // namespace tb::test_sqp_kkt
