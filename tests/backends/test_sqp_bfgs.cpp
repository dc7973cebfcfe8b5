// The sqp backend's block-diagonal damped BFGS (backends/sqp/sqp_bfgs.hpp) on hand-made steps: the blocks
// it finds in a Hessian pattern, the secant condition and the first update's scaling against the BFGS
// formula written out here, Powell's damping keeping the blocks positive definite, and the updates it skips.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "backends/sqp/sqp_bfgs.hpp"

namespace tb {
namespace test_sqp_bfgs {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The dense symmetric matrix of a lower-triangle pattern and its values.
MatrixXd dense(int n, const Sparsity& p, const std::vector<double>& v) {
  MatrixXd B = MatrixXd::Zero(n, n);
  for (int k = 0; k < p.nnz(); ++k) {
    B(p.rows[k], p.cols[k]) = v[k];
    B(p.cols[k], p.rows[k]) = v[k];
  }
  return B;
}
MatrixXd dense(int n, const sqp::BlockBfgs& b) { return dense(n, b.pattern(), b.values()); }

/// The BFGS formula (Nocedal & Wright eq. 6.19) on one dense block, written out independently.
MatrixXd bfgs(const MatrixXd& B, const VectorXd& s, const VectorXd& r) {
  const VectorXd Bs = B * s;
  return B - Bs * Bs.transpose() / s.dot(Bs) + r * r.transpose() / s.dot(r);
}

/// n = 5 with the Hessian pattern coupling {0, 1} and {2, 3}; variable 4 alone (diagonal entry only).
/// Entries are given partly in the upper triangle and duplicated, as an NLP may.
Sparsity three_block_pattern() {
  Sparsity p;
  for (auto [r, c] : {std::pair{1, 0}, {0, 1}, {2, 3}, {3, 3}, {4, 4}, {1, 0}}) {
    p.rows.push_back(r);
    p.cols.push_back(c);
  }
  return p;
}

TEST(SqpBlockBfgs, BlocksAreTheConnectedComponentsOfTheHessianPattern) {
  sqp::BlockBfgs b;
  b.init(5, three_block_pattern());
  EXPECT_EQ(b.num_blocks(), 3);
  EXPECT_EQ(b.largest_block(), 2);
  // Lower triangle of each block, each entry once: 3 + 3 + 1.
  std::set<std::pair<int, int>> entries;
  for (int k = 0; k < b.pattern().nnz(); ++k) {
    EXPECT_GE(b.pattern().rows[k], b.pattern().cols[k]) << k;
    entries.insert({b.pattern().rows[k], b.pattern().cols[k]});
  }
  EXPECT_EQ(b.pattern().nnz(), 7);
  EXPECT_EQ(entries, (std::set<std::pair<int, int>>{{0, 0}, {1, 0}, {1, 1}, {2, 2}, {3, 2}, {3, 3}, {4, 4}}));
  ASSERT_EQ(b.values().size(), 7u);
  EXPECT_EQ(dense(5, b), MatrixXd::Identity(5, 5));

  // An empty pattern: one dense block over all variables.
  sqp::BlockBfgs d;
  d.init(4, Sparsity{});
  EXPECT_EQ(d.num_blocks(), 1);
  EXPECT_EQ(d.largest_block(), 4);
  EXPECT_EQ(d.pattern().nnz(), 10);
  EXPECT_EQ(dense(4, d), MatrixXd::Identity(4, 4));
}

TEST(SqpBlockBfgs, UpdateKeepsTheBlocksApartAndMatchesTheBfgsFormula) {
  sqp::BlockBfgs b;
  b.init(5, three_block_pattern());
  // y = A s with A symmetric positive definite and block diagonal: curvature s^T y > 0 in every block.
  MatrixXd A = MatrixXd::Zero(5, 5);
  A.block(0, 0, 2, 2) << 4.0, 1.0, 1.0, 3.0;
  A.block(2, 2, 2, 2) << 2.0, -0.5, -0.5, 1.0;
  A(4, 4) = 7.0;
  const VectorXd s{{0.3, -0.2, 0.5, 0.1, -0.4}};
  const VectorXd y = A * s;
  b.update(s, y);
  const MatrixXd B = dense(5, b);

  // Expected, block by block: the first update scales I by y^T y / s^T y (Shanno-Phua), then BFGS.
  MatrixXd expected = MatrixXd::Zero(5, 5);
  for (auto [first, size] : {std::pair{0, 2}, {2, 2}, {4, 1}}) {
    const VectorXd sb = s.segment(first, size), yb = y.segment(first, size);
    const MatrixXd B0 = yb.squaredNorm() / sb.dot(yb) * MatrixXd::Identity(size, size);
    expected.block(first, first, size, size) = bfgs(B0, sb, yb);
  }
  EXPECT_LE((B - expected).lpNorm<Eigen::Infinity>(), 1e-12) << B << "\n\n" << expected;
  // Nothing couples the blocks, and the secant condition B s = y holds.
  EXPECT_EQ(B.block(0, 2, 2, 3).norm(), 0.0);
  EXPECT_EQ(B.block(2, 4, 2, 1).norm(), 0.0);
  EXPECT_LE((B * s - y).lpNorm<Eigen::Infinity>(), 1e-12 * y.lpNorm<Eigen::Infinity>());
  // A one-variable block after one update is the curvature y / s itself: 7.
  EXPECT_NEAR(B(4, 4), 7.0, 1e-12);
}

TEST(SqpBlockBfgs, RepeatedUpdatesStaySymmetricAndSatisfyTheLatestSecantCondition) {
  // A dense block of 4 learning a fixed SPD matrix A from steps in changing directions.
  sqp::BlockBfgs b;
  b.init(4, Sparsity{});
  MatrixXd A(4, 4);
  A << 5, 1, 0, 0.5, 1, 4, 1, 0, 0, 1, 3, 1, 0.5, 0, 1, 2;
  std::srand(7);
  MatrixXd expected;
  for (int k = 0; k < 12; ++k) {
    const VectorXd s = VectorXd::Random(4);
    const VectorXd y = A * s;
    if (k == 0) expected = y.squaredNorm() / s.dot(y) * MatrixXd::Identity(4, 4);
    expected = bfgs(expected, s, y);
    b.update(s, y);
    const MatrixXd B = dense(4, b);
    EXPECT_LE((B * s - y).norm(), 1e-10 * y.norm()) << "update " << k;
    EXPECT_LE((B - expected).lpNorm<Eigen::Infinity>(), 1e-9 * expected.lpNorm<Eigen::Infinity>()) << "update " << k;
  }
}

TEST(SqpBlockBfgs, NegativeCurvatureIsDampedAndTheBlockStaysPositiveDefinite) {
  sqp::BlockBfgs b;
  b.init(2, Sparsity{});
  // s^T y = -1 < 0.2 s^T B s: Powell's damping with theta = 0.8 s^T B s / (s^T B s - s^T y), after
  // which s^T B+ s = s^T r = 0.2 s^T B s (B = I, not scaled: the scaling needs s^T y > 0).
  const VectorXd s{{1.0, 0.0}}, y{{-1.0, 0.5}};
  b.update(s, y);
  const MatrixXd B = dense(2, b);
  const double sBs = 1.0, sy = -1.0;
  const double theta = 0.8 * sBs / (sBs - sy);
  const VectorXd r = theta * y + (1 - theta) * s;
  EXPECT_LE((B - bfgs(MatrixXd::Identity(2, 2), s, r)).lpNorm<Eigen::Infinity>(), 1e-14) << B;
  EXPECT_NEAR(s.dot(B * s), 0.2 * sBs, 1e-14);
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(B);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << eig.eigenvalues().transpose();

  // Updates with indefinite curvature (y = A s, A with eigenvalues about -3 .. 2): each keeps at least a
  // fifth of the curvature along its step (s^T B+ s >= 0.2 s^T B s, the damping's guarantee) and the
  // block positive definite.
  sqp::BlockBfgs c;
  c.init(3, Sparsity{});
  MatrixXd A(3, 3);
  A << -3, 0.5, 0, 0.5, 1, 0.2, 0, 0.2, 2;
  std::srand(11);
  int damped = 0;
  for (int k = 0; k < 10; ++k) {
    const VectorXd sk = VectorXd::Random(3);
    const MatrixXd before = dense(3, c);
    c.update(sk, A * sk);
    const MatrixXd after = dense(3, c);
    const double sBs = sk.dot(before * sk);
    if (sk.dot(A * sk) < 0.2 * sBs) ++damped;
    EXPECT_GE(sk.dot(after * sk), 0.2 * sBs * (1 - 1e-12)) << "update " << k;
    Eigen::SelfAdjointEigenSolver<MatrixXd> e(after);
    EXPECT_GT(e.eigenvalues().minCoeff(), 1e-6 * e.eigenvalues().maxCoeff())
        << "update " << k << ": " << e.eigenvalues().transpose();
  }
  EXPECT_GE(damped, 2);  // the sequence exercises the damping
}

TEST(SqpBlockBfgs, DegenerateStepsLeaveTheirBlockUnchanged) {
  sqp::BlockBfgs b;
  b.init(5, three_block_pattern());
  // First a proper update of every block.
  const VectorXd s0{{0.3, -0.2, 0.5, 0.1, -0.4}};
  const VectorXd y0 = 2.0 * s0 + VectorXd{{0.1, 0.0, 0.0, 0.2, 0.0}};
  b.update(s0, y0);
  const MatrixXd B0 = dense(5, b);

  // s zero on block {2, 3} (|s_b|^2 <= 1e-24), y non-finite on block {4}: only block {0, 1} changes.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const VectorXd s1{{0.1, 0.4, 1e-13, 0.0, 0.2}};
  const VectorXd y1{{0.5, 1.1, 3.0, -2.0, nan}};
  b.update(s1, y1);
  const MatrixXd B1 = dense(5, b);
  EXPECT_EQ(B1.block(2, 2, 3, 3), B0.block(2, 2, 3, 3));
  const MatrixXd expected01 = bfgs(B0.block(0, 0, 2, 2), s1.head(2), y1.head(2));  // already scaled: no new scaling
  EXPECT_LE((B1.block(0, 0, 2, 2) - expected01).lpNorm<Eigen::Infinity>(), 1e-12);

  // reset(): B = I again, and the next update scales again.
  b.reset();
  EXPECT_EQ(dense(5, b), MatrixXd::Identity(5, 5));
  b.update(s0, y0);
  EXPECT_LE((dense(5, b) - B0).lpNorm<Eigen::Infinity>(), 1e-14);
}

}  // namespace test_sqp_bfgs
}  // namespace tb
