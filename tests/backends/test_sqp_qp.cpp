// The sqp backend's QP solver (backends/sqp/sqp_qp.hpp) on a QP whose solution is known in closed form:
//
//   min 1/2 ||d - a||^2,  a = (2, 0.5, -3)
//   s.t. d0 + d1 = 1,  d0 - d2 <= 1.5,  -1 <= d <= 1.
//
// Solution (worked by hand): d = (0.5, 0.5, -1); the inequality row is active with y1 = 1.5 (upper
// side, y >= 0), the equality's multiplier is y0 = 0, the lower bound of d2 is active with z_l = 0.5.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "backends/sqp/sqp_qp.hpp"

namespace tb {
namespace test_sqp_qp {

using Eigen::VectorXd;
using sqp::InteriorPointQp;
using sqp::QpData;
using sqp::QpOptions;
using sqp::QpResult;
constexpr double kInfty = std::numeric_limits<double>::infinity();

struct SmallQp {
  Sparsity h, a;
  std::vector<double> hv, av;
  QpData qp;
  InteriorPointQp solver;
  double delta_last = 0;

  // rows: the equality d0 + d1 = 1 and the inequality d0 - d2 <= 1.5; with `inconsistent`, a third row
  // d0 + d1 = 3 contradicts the first, so the l1-elastic QP must violate the pair by 2 in total.
  explicit SmallQp(bool inconsistent = false, QpOptions options = {}) {
    h.rows = h.cols = {0, 1, 2};
    hv = {1, 1, 1};
    a.rows = {0, 0, 1, 1};
    a.cols = {0, 1, 0, 2};
    av = {1, 1, 1, -1};
    const int m = inconsistent ? 3 : 2;
    if (inconsistent) {
      a.rows.insert(a.rows.end(), {2, 2});
      a.cols.insert(a.cols.end(), {0, 1});
      av.insert(av.end(), {1, 1});
    }
    qp.n = 3;
    qp.m = m;
    qp.h_values = hv.data();
    qp.a_values = av.data();
    qp.h_pattern = &h;
    qp.a_pattern = &a;
    qp.g = -VectorXd{{2.0, 0.5, -3.0}};
    qp.c = VectorXd::Zero(m);
    qp.r_l = VectorXd::Zero(m);
    qp.r_u = VectorXd::Zero(m);
    qp.r_l << 1, -kInfty, VectorXd::Constant(m - 2, 3.0);
    qp.r_u << 1, 1.5, VectorXd::Constant(m - 2, 3.0);
    qp.d_l = VectorXd::Constant(3, -1.0);
    qp.d_u = VectorXd::Constant(3, 1.0);
    solver.analyze(3, m, h, a, {}, {}, sqp::KktOrdering::kDualFirst, options);
  }
  QpResult solve() {
    return solver.solve(qp, &delta_last, std::chrono::steady_clock::time_point::max());  // no deadline
  }
  /// The initial multipliers, from which the active set is predicted.
  void start_from(VectorXd y0, VectorXd z_l0, VectorXd z_u0) {
    qp.y0 = std::move(y0);
    qp.z_l0 = std::move(z_l0);
    qp.z_u0 = std::move(z_u0);
  }
};

void expect_known_solution(const QpResult& r) {
  ASSERT_EQ(r.status, sqp::QpStatus::kOptimal) << r.message;
  EXPECT_NEAR(r.d(0), 0.5, 1e-8);
  EXPECT_NEAR(r.d(1), 0.5, 1e-8);
  EXPECT_NEAR(r.d(2), -1.0, 1e-8);
  EXPECT_NEAR(r.y(0), 0.0, 1e-7);
  EXPECT_NEAR(r.y(1), 1.5, 1e-7);
  EXPECT_NEAR(r.z_l(2), 0.5, 1e-7);
  EXPECT_NEAR(r.z_l(0), 0.0, 1e-7);
  EXPECT_NEAR(r.z_u(0), 0.0, 1e-7);
}

TEST(SqpQp, InteriorPointFindsTheKnownSolution) {
  SmallQp s;
  const QpResult r = s.solve();
  expect_known_solution(r);
  EXPECT_FALSE(r.predicted);  // no initial multipliers: nothing to predict from
  EXPECT_GT(r.iterations, 1);
  EXPECT_NEAR(r.qp_objective, (-1.0 - 0.25 - 3.0) + 0.5 * 1.5, 1e-7);  // g^T d + 1/2 |d|^2
}

TEST(SqpQp, ConsistentRowsLeaveTheElasticVariablesAtZero) {
  SmallQp s;
  const QpResult r = s.solve();
  ASSERT_EQ(r.elastic.size(), 2);
  // exactly zero: the interior point leaves p_j + n_j ~ mu / nu > 0 in every row, but no row's multiplier
  // comes near the elastic weight, so none of it is a violation the QP chose (QpResult::elastic)
  ASSERT_GT(r.y.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(r.y.cwiseAbs().maxCoeff(), 0.5 * s.qp.nu);
  EXPECT_EQ(r.elastic.maxCoeff(), 0.0);
  EXPECT_EQ(r.elastic_l1, 0.0);
  EXPECT_LE(r.lin_infeasibility, 1e-8);
}

TEST(SqpQp, InconsistentRowsAreMetByTheElasticVariables) {
  SmallQp s(/*inconsistent=*/true);
  const QpResult r = s.solve();
  ASSERT_EQ(r.status, sqp::QpStatus::kOptimal) << r.message;
  // rows 0 and 2 ask d0 + d1 = 1 and = 3: at least 2 of l1 violation, all of it in the elastic variables
  EXPECT_NEAR(r.elastic_l1, 2.0, 1e-6);
  EXPECT_NEAR(r.lin_infeasibility, 2.0, 1e-6);
  EXPECT_NEAR(r.elastic(0) + r.elastic(2), 2.0, 1e-6);
  EXPECT_EQ(r.elastic(1), 0.0);  // met, its multiplier away from +-nu
}

TEST(SqpQp, TheRightPredictedActiveSetIsOneFactorization) {
  SmallQp s;
  s.start_from(VectorXd{{0.0, 1.5}}, VectorXd{{0.0, 0.0, 0.5}}, VectorXd::Zero(3));
  const QpResult r = s.solve();
  expect_known_solution(r);
  EXPECT_TRUE(r.predicted);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_EQ(r.elastic_l1, 0.0);
  // multipliers of the predicted set are exact, not the interior point's mu / slack
  EXPECT_EQ(r.z_l(0), 0.0);
  EXPECT_NEAR(r.y(1), 1.5, 1e-12);
  EXPECT_NEAR(r.z_l(2), 0.5, 1e-12);
}

TEST(SqpQp, AWrongPredictionFallsBackToTheInteriorPoint) {
  // predicted: the row inactive and d0 at its upper bound (the unconstrained step's guess); the
  // equality-constrained QP on that set violates the row (d0 - d2 = 2 > 1.5) and is rejected
  SmallQp s;
  s.start_from(VectorXd{{0.0, 0.0}}, VectorXd{{0.0, 0.0, 0.5}}, VectorXd{{1.0, 0.0, 0.0}});
  const QpResult r = s.solve();
  expect_known_solution(r);
  EXPECT_FALSE(r.predicted);
  EXPECT_GT(r.iterations, 1);
}

TEST(SqpQp, AWrongSignedMultiplierRejectsThePrediction) {
  // predicted: d0 at its lower bound -1 (then d1 = 2 is out of its box) and d2 free
  SmallQp s;
  s.start_from(VectorXd{{0.0, 1.5}}, VectorXd{{0.5, 0.0, 0.0}}, VectorXd::Zero(3));
  const QpResult r = s.solve();
  expect_known_solution(r);
  EXPECT_FALSE(r.predicted);
}

TEST(SqpQp, NoPredictionWhereTheHessianNeedsRegularizationOnTheFace) {
  // H = diag(1, -3, 1): along (1, -1, 0), in the equality's null space, the curvature is -1. With only
  // the equality predicted active the face's Newton matrix has the wrong inertia at delta = 0; an
  // earlier QP's delta (here 10) must not be reused for it (steps ~ g / delta crawl; with it the face's
  // QP would pass the optimality test at d = (0.47, 0.53, -0.27)), so the interior point, with its own
  // inertia correction, solves the QP.
  SmallQp s;
  s.hv = {1, -3, 1};
  s.delta_last = 10;
  s.start_from(VectorXd::Zero(2), VectorXd::Zero(3), VectorXd::Zero(3));
  const QpResult r = s.solve();
  ASSERT_EQ(r.status, sqp::QpStatus::kOptimal) << r.message;
  EXPECT_FALSE(r.predicted);
  EXPECT_NEAR(r.d(0) + r.d(1), 1.0, 1e-8);
  EXPECT_LE(r.d(0) - r.d(2), 1.5 + 1e-8);
}

TEST(SqpQp, PredictionCanBeSwitchedOff) {
  QpOptions o;
  o.predict_active_set = false;
  SmallQp s(false, o);
  s.start_from(VectorXd{{0.0, 1.5}}, VectorXd{{0.0, 0.0, 0.5}}, VectorXd::Zero(3));
  const QpResult r = s.solve();
  expect_known_solution(r);
  EXPECT_FALSE(r.predicted);
  EXPECT_GT(r.iterations, 1);
}

// The interior point's products with A, A^T and H gathered by output (GatherProduct) sum every output in
// the triplet loops' order: bit for bit their results, on a pattern with duplicates, a diagonal entry,
// an empty row and an empty column.
TEST(SqpQp, GatheredProductsEqualTheTripletLoopsBitForBit) {
  Sparsity p;
  p.rows = {0, 2, 1, 2, 0, 3, 2, 0};
  p.cols = {1, 0, 1, 2, 1, 0, 0, 3};  // (0, 1) and (2, 0) twice; row 4 and column 4 empty
  std::vector<double> v = {0.1, -2.7, 1.0 / 3.0, 5.5e-9, 7.25, -0.3, 1e8, -1.0 / 7.0};
  VectorXd x(5), y_ref, y;
  x << 0.7, -1.0 / 3.0, 2.0e5, 1.0 / 9.0, -4.0;
  for (auto kind : {sqp::GatherProduct::Kind::kRows, sqp::GatherProduct::Kind::kColumns,
                    sqp::GatherProduct::Kind::kSymmetric}) {
    sqp::GatherProduct g;
    g.build(p, 5, kind);
    g.set_values(v.data());
    g.apply(x, y);
    y_ref.setZero(5);
    if (kind == sqp::GatherProduct::Kind::kRows) add_times(p, v.data(), x, y_ref);
    else if (kind == sqp::GatherProduct::Kind::kColumns) add_transpose_times(p, v.data(), x, y_ref);
    else add_symmetric_times(p, v.data(), x, y_ref);
    ASSERT_EQ(y.size(), 5);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(y(i), y_ref(i)) << "output " << i;
    EXPECT_EQ(y(4), 0.0);
  }
}

// Every kind of missing complementarity pair at once: a free variable, one-sided bounds, a fixed
// variable, one-sided inequality rows and a free row. The interior point treats a missing pair through
// zero reciprocals and fixed variables and free rows afterwards (backends/sqp/sqp_qp_newton.cpp); its
// answer must meet the QP's optimality conditions, checked here on the dense data, with the missing
// pairs' multipliers exactly zero.
TEST(SqpQp, MissingBoundsFixedVariablesAndFreeRowsMeetTheOptimalityConditions) {
  constexpr int n = 5, m = 4;
  Sparsity h, a;
  h.rows = {0, 1, 2, 3, 4, 4};  // H = diag(1, 2, 1, 1, 3) with H(4, 0) = 0.5 (lower triangle)
  h.cols = {0, 1, 2, 3, 4, 0};
  std::vector<double> hv = {1, 2, 1, 1, 3, 0.5};
  // rows: d0 + d1 + d4 = 0.5 - 0.1;  d1 - d2 >= 0.3;  d0 + d4 <= 0.2 + 0.05;  d0 + d2 + d3 free
  a.rows = {0, 0, 0, 1, 1, 2, 2, 3, 3, 3};
  a.cols = {0, 1, 4, 1, 2, 0, 4, 0, 2, 3};
  std::vector<double> av = {1, 1, 1, 1, -1, 1, 1, 1, 1, 1};
  QpData qp;
  qp.n = n;
  qp.m = m;
  qp.h_values = hv.data();
  qp.a_values = av.data();
  qp.h_pattern = &h;
  qp.a_pattern = &a;
  qp.g = VectorXd{{-1.0, 0.5, -2.0, 0.7, 1.0}};
  qp.c = VectorXd{{0.1, 0.0, -0.05, 0.3}};
  qp.r_l = VectorXd{{0.5, 0.3, -kInfty, -kInfty}};
  qp.r_u = VectorXd{{0.5, kInfty, 0.2, kInfty}};
  qp.d_l = VectorXd{{-kInfty, -0.2, -kInfty, -1.0, -1.0}};
  qp.d_u = VectorXd{{kInfty, kInfty, 0.1, 1.0, 1.0}};
  qp.var_fixed = {0, 0, 0, 1, 0};
  qp.row_free = {0, 0, 0, 1};
  InteriorPointQp solver;
  solver.analyze(n, m, h, a, qp.var_fixed, qp.row_free, sqp::KktOrdering::kDualFirst, QpOptions{});
  double delta_last = 0;
  const QpResult r = solver.solve(qp, &delta_last, std::chrono::steady_clock::time_point::max());
  ASSERT_EQ(r.status, sqp::QpStatus::kOptimal) << r.message;
  EXPECT_EQ(r.d(3), 0.0);  // fixed
  EXPECT_EQ(r.y(3), 0.0);  // free row
  for (double z : {r.z_l(0), r.z_u(0), r.z_u(1), r.z_l(2), r.z_l(3), r.z_u(3)}) EXPECT_EQ(z, 0.0);
  EXPECT_LE(r.elastic_l1, 1e-9);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n), A = Eigen::MatrixXd::Zero(m, n);
  for (std::size_t k = 0; k < hv.size(); ++k) {
    H(h.rows[k], h.cols[k]) += hv[k];
    if (h.rows[k] != h.cols[k]) H(h.cols[k], h.rows[k]) += hv[k];
  }
  for (std::size_t k = 0; k < av.size(); ++k) A(a.rows[k], a.cols[k]) += av[k];
  // stationarity (Ipopt's signs: H d + g + A^T y - z_l + z_u = 0) on the free components
  const VectorXd st = H * r.d + qp.g + A.transpose() * r.y - r.z_l + r.z_u;
  for (int i = 0; i < n; ++i) {
    if (i != 3) {
      EXPECT_NEAR(st(i), 0.0, 1e-7) << "component " << i;
    }
  }
  // feasibility and complementarity of the bounds
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(r.z_l(i), 0.0);
    EXPECT_GE(r.z_u(i), 0.0);
    EXPECT_GE(r.d(i), qp.d_l(i) - 1e-10);
    EXPECT_LE(r.d(i), qp.d_u(i) + 1e-10);
    if (std::isfinite(qp.d_l(i))) {
      EXPECT_LE(r.z_l(i) * (r.d(i) - qp.d_l(i)), 1e-7) << "lower bound " << i;
    }
    if (std::isfinite(qp.d_u(i))) {
      EXPECT_LE(r.z_u(i) * (qp.d_u(i) - r.d(i)), 1e-7) << "upper bound " << i;
    }
  }
  // the rows: the equality met, the lower-sided row with y <= 0, the upper-sided one with y >= 0
  const VectorXd row = qp.c + A * r.d;
  EXPECT_NEAR(row(0), 0.5, 1e-8);
  EXPECT_GE(row(1), 0.3 - 1e-8);
  EXPECT_LE(r.y(1), 1e-8);
  EXPECT_LE(std::abs(r.y(1) * (row(1) - 0.3)), 1e-7);
  EXPECT_LE(row(2), 0.2 + 1e-8);
  EXPECT_GE(r.y(2), -1e-8);
  EXPECT_LE(std::abs(r.y(2) * (0.2 - row(2))), 1e-7);
  // not the unconstrained minimizer: some inequality holds the answer
  const double active = r.z_l.sum() + r.z_u.sum() + std::abs(r.y(1)) + std::abs(r.y(2));
  EXPECT_GT(active, 1e-3);
}

}  // namespace test_sqp_qp
}  // namespace tb
