// Warm starts of the sqp backend (QpOptions::warm_face_repairs, warm_point): a QP marked warm repairs a
// rejected predicted active set and may start its interior point from the given multipliers; both reach
// the cold QP's solution. On a coarse paper-a2 the SQP warm-started from the neighbouring goal's
// solution takes fewer QP iterations than cold and ends at the same minimum.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "backends/factory/factory.hpp"
#include "backends/sqp/sqp_qp.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb {
namespace test_sqp_warm {

using Eigen::VectorXd;
using sqp::InteriorPointQp;
using sqp::QpData;
using sqp::QpOptions;
using sqp::QpResult;
constexpr double kInfinite = std::numeric_limits<double>::infinity();

// min 1/2 |d|^2 + g^T d, g = (-2, -0.5, 3), s.t. d0 + d1 = 1, d0 - d2 <= 1.5, -1 <= d <= 1 (3 variables, 2 rows):
// the solution d = (0.5, 0.5, -1) with y = (0, 1.5) and z_l(2) = 0.5 (d2 at its lower bound, the row active).
struct WarmQp {
  Sparsity h, a;
  std::vector<double> hv{1, 1, 1}, av{1, 1, 1, -1};
  QpData qp;
  InteriorPointQp solver;
  double delta_last = 0;

  explicit WarmQp(QpOptions options = {}) {
    h.rows = h.cols = {0, 1, 2};
    a.rows = {0, 0, 1, 1};
    a.cols = {0, 1, 0, 2};
    qp.n = 3;
    qp.m = 2;
    qp.h_values = hv.data();
    qp.a_values = av.data();
    qp.h_pattern = &h;
    qp.a_pattern = &a;
    qp.g = VectorXd{{-2.0, -0.5, 3.0}};
    qp.c = VectorXd::Zero(2);
    qp.r_l = VectorXd{{1.0, -kInfinite}};
    qp.r_u = VectorXd{{1.0, 1.5}};
    qp.d_l = VectorXd::Constant(3, -1.0);
    qp.d_u = VectorXd::Constant(3, 1.0);
    solver.analyze(3, 2, h, a, {}, {}, sqp::KktOrdering::kDualFirst, options);
  }
  QpResult solve() { return solver.solve(qp, &delta_last, std::chrono::steady_clock::time_point::max()); }
};

void expect_same_solution(const QpResult& r, const QpResult& ref, double tol) {
  ASSERT_EQ(r.status, sqp::QpStatus::kOptimal) << r.message;
  ASSERT_EQ(ref.status, sqp::QpStatus::kOptimal) << ref.message;
  EXPECT_LE((r.d - ref.d).lpNorm<Eigen::Infinity>(), tol);
  EXPECT_LE((r.y - ref.y).lpNorm<Eigen::Infinity>(), tol);
  EXPECT_LE((r.z_l - ref.z_l).lpNorm<Eigen::Infinity>(), tol);
  EXPECT_LE((r.z_u - ref.z_u).lpNorm<Eigen::Infinity>(), tol);
}

TEST(SqpWarmQp, AWarmQpRepairsAWrongPredictionToTheColdSolution) {
  // predicted: both rows active, every bound inactive (d2's multiplier not yet seen). The face's
  // equality-constrained QP has d = (7/6, -1/6, -7/6), y = (-1/6, 11/6): d2 crosses its lower bound -1;
  // marked warm, the QP adds that bound to the face and solves the right one.
  WarmQp cold;
  const QpResult ref = cold.solve();  // no multipliers: the interior point
  ASSERT_FALSE(ref.predicted);
  EXPECT_NEAR(ref.d(0), 0.5, 1e-9);
  EXPECT_NEAR(ref.d(2), -1.0, 1e-9);
  EXPECT_NEAR(ref.y(1), 1.5, 1e-9);
  EXPECT_NEAR(ref.z_l(2), 0.5, 1e-9);

  WarmQp w;
  w.qp.y0 = VectorXd{{0.0, 1.5}};
  w.qp.z_l0 = VectorXd::Zero(3);
  w.qp.z_u0 = VectorXd::Zero(3);
  const QpResult not_warm = w.solve();
  EXPECT_FALSE(not_warm.predicted);  // unmarked: the prediction is rejected, the interior point solves it
  EXPECT_GT(not_warm.iterations, 3);
  w.qp.warm = true;
  const QpResult r = w.solve();
  EXPECT_TRUE(r.predicted);
  EXPECT_EQ(r.iterations, 2);  // the rejected face and the repaired one
  EXPECT_LT(r.iterations, not_warm.iterations);
  expect_same_solution(r, ref, 1e-9);
  EXPECT_NEAR(r.d(1), 0.5, 1e-11);  // the face's equality-constrained QP, to rounding
  EXPECT_NEAR(r.y(1), 1.5, 1e-11);
}

TEST(SqpWarmQp, NoRepairsLeaveTheWarmQpToTheInteriorPoint) {
  QpOptions o;
  o.warm_face_repairs = 0;
  WarmQp w(o);
  w.qp.y0 = VectorXd{{0.0, 1.5}};
  w.qp.z_l0 = VectorXd::Zero(3);
  w.qp.z_u0 = VectorXd::Zero(3);
  w.qp.warm = true;
  const QpResult r = w.solve();
  EXPECT_FALSE(r.predicted);
  EXPECT_GT(r.iterations, 2);
  EXPECT_NEAR(r.d(0), 0.5, 1e-9);
}

TEST(SqpWarmQp, TheWarmInteriorPointReachesTheColdSolution) {
  // the interior point alone (no prediction), from the default start and from near-solution multipliers
  QpOptions o;
  o.predict_active_set = false;
  WarmQp cold(o);
  const QpResult ref = cold.solve();
  o.warm_point = true;
  WarmQp w(o);
  w.qp.y0 = VectorXd{{0.1, 1.4}};
  w.qp.z_l0 = VectorXd{{0.0, 0.0, 0.6}};
  w.qp.z_u0 = VectorXd::Zero(3);
  w.qp.warm = true;
  const QpResult r = w.solve();
  EXPECT_FALSE(r.predicted);
  expect_same_solution(r, ref, 1e-9);
  EXPECT_GT(r.iterations, 1);
  std::printf("interior point: cold start %d iterations, warm point %d\n", ref.iterations, r.iterations);
}

// (26) of paper-a2 at delta = 0.25 s (87 variables, RK4), as in test_backend_agreement.cpp.
Scenario coarse_paper_a2(double goal) {
  Scenario s = load_scenario("paper-a2");
  s.delta = 0.25;
  s.goal = goal;
  return s;
}

long qp_iterations(const SolveSummary& s) {
  long k = 0;
  for (const IterationRecord& r : s.history) k += r.qp_iterations;
  return k;
}

TEST(SqpWarm, AWarmSolveFromTheNeighbouringGoalTakesFewerQpIterations) {
  Rk4Integrator rk4;
  auto solver = create_solver("sqp");
  SolverOptions o;
  o.time_limit_s = 120;
  MultipleShootingNlp source_nlp{make_ocp_26(coarse_paper_a2(11.4)), rk4};
  const SolveSummary source = solver->solve(source_nlp, o);
  ASSERT_EQ(source.status, Termination::kSuccess) << source.FullReport();

  MultipleShootingNlp nlp{make_ocp_26(coarse_paper_a2(11.5)), rk4};
  const SolveSummary cold = solver->solve(nlp, o);
  ASSERT_EQ(cold.status, Termination::kSuccess) << cold.FullReport();
  SolverOptions wo = o;
  wo.w0 = source.w;
  wo.lambda0 = source.lambda;
  wo.z_l0 = source.z_l;
  wo.z_u0 = source.z_u;
  const SolveSummary warm = solver->solve(nlp, wo);
  ASSERT_EQ(warm.status, Termination::kSuccess) << warm.FullReport();
  wo.backend = {{"qp_warm_face_repairs", "0"}};
  const SolveSummary unrepaired = solver->solve(nlp, wo);
  ASSERT_EQ(unrepaired.status, Termination::kSuccess) << unrepaired.FullReport();
  std::printf("cold: %d iterations, %ld QP iterations; warm: %d, %ld; warm without face repairs: %d, %ld\n",
              cold.iterations, qp_iterations(cold), warm.iterations, qp_iterations(warm), unrepaired.iterations,
              qp_iterations(unrepaired));
  EXPECT_LT(warm.iterations, cold.iterations);
  EXPECT_LT(qp_iterations(warm), qp_iterations(cold));
  EXPECT_LE(qp_iterations(warm), qp_iterations(unrepaired));
  // the same minimum: a relative 1e-8 is far below the difference of two local minima
  EXPECT_NEAR(warm.objective, cold.objective, 1e-8 * std::abs(cold.objective));
  EXPECT_NEAR(unrepaired.objective, cold.objective, 1e-8 * std::abs(cold.objective));
  EXPECT_GT(cold.objective, 1e3);
}

}  // namespace test_sqp_warm
}  // namespace tb
