// The Ipopt backend on a paper-scale NLP (optimized build only): (26) of paper-a2, multiple shooting
// with RK4, exact and limited-memory Hessians, the returned multipliers checked by the suite's KKT
// measure, and a primal-dual warm start from the optimum.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/nlp/kkt.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb::test_ipopt_paper_heavy {
namespace {

SolveSummary solve(Nlp& nlp, const SolverOptions& o) {
  SolveSummary s = make_ipopt_solver()->solve(nlp, o);
  std::printf("%s\n%s", nlp.name().c_str(), s.FullReport().c_str());
  return s;
}

struct PaperA2Ipopt : ::testing::Test {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp{make_ocp_26(load_scenario("paper-a2")), rk4};
  SolverOptions options;
  PaperA2Ipopt() { options.time_limit_s = 300; }
  /// The cold exact-Hessian solve, once for all tests.
  const SolveSummary& cold() {
    static const SolveSummary s = solve(nlp, options);
    return s;
  }
};

TEST_F(PaperA2Ipopt, ExactHessianSolvesWithMultipliersTheKktMeasureAccepts) {
  const SolveSummary& s = cold();
  ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_GT(s.iterations, 0);
  EXPECT_LE(s.primal_inf, options.primal_tol());
  EXPECT_GT(s.evals.hess, 0);
  EXPECT_GT(s.t_linalg_s, 0);
  EXPECT_LT(s.t_linalg_s + s.t_eval_s, s.wall_s * 1.01);
  ASSERT_EQ(static_cast<int>(s.history.size()), s.iterations + 1);
  EXPECT_LE(s.history.back().primal_inf, options.primal_tol());

  // Ipopt's own multipliers in backends/nlp/kkt.hpp's sign convention. Ipopt solves with bounds relaxed
  // by bound_relax_factor (1e-8) and then projects w onto the original bounds (honor_original_bounds),
  // which moves the returned point by up to ~1e-8 off the one its multipliers belong to: the
  // stationarity measured here (~2e-5 scaled) is therefore looser than Ipopt's own final dual_inf.
  // Active sides within 1e-4 (interior-point slacks ~ mu / z).
  KktOptions ko;
  ko.active_tol = 1e-4;
  const KktMeasure k = measure_kkt(nlp, s.w, &s.lambda, ko);
  EXPECT_LT(k.primal_inf, 1e-6);
  EXPECT_LT(k.dual_inf, 1e-4) << "unscaled " << k.dual_inf_unscaled;
  EXPECT_LT(k.complementarity, 1e-5);
  // The test can fail: with the opposite sign convention the same multipliers are far from stationary.
  const Eigen::VectorXd flipped = -s.lambda;
  EXPECT_GT(measure_kkt(nlp, s.w, &flipped, ko).dual_inf, 1.0);
  // The suite's verification (least-squares multipliers, active_tol = tol) agrees.
  const KktMeasure v = measure_kkt(nlp, s.w, nullptr, KktOptions{});
  EXPECT_LT(v.dual_inf, 1e-4);
  EXPECT_LT(v.primal_inf, 1e-6);
}

TEST_F(PaperA2Ipopt, LimitedMemoryReachesTheSameObjective) {
  const SolveSummary& exact = cold();
  ASSERT_EQ(exact.status, Termination::kSuccess);
  SolverOptions qn = options;
  qn.hessian = HessianMode::kQuasiNewton;
  const SolveSummary s = solve(nlp, qn);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_EQ(s.evals.hess, 0);
  EXPECT_NEAR(s.objective, exact.objective, 1e-4 * std::abs(exact.objective));
}

TEST_F(PaperA2Ipopt, WarmStartFromTheOptimumTakesFewerIterations) {
  const SolveSummary& c = cold();
  ASSERT_EQ(c.status, Termination::kSuccess);
  SolverOptions o = options;
  o.w0 = c.w;
  o.lambda0 = c.lambda;
  o.z_l0 = c.z_l;
  o.z_u0 = c.z_u;
  const SolveSummary warm = solve(nlp, o);
  ASSERT_EQ(warm.status, Termination::kSuccess) << warm.FullReport();
  // From the optimum itself Ipopt still has to bring mu down from the warm start's 1e-3 (6 iterations
  // measured, cold 23); the pushes are sized for neighbouring problems (the next test).
  EXPECT_LE(warm.iterations, c.iterations / 3);
  EXPECT_NEAR(warm.objective, c.objective, 1e-6 * std::abs(c.objective));
}

TEST_F(PaperA2Ipopt, WarmStartFromTheNeighbouringGoalSavesIterations) {
  // max-range's use: the solution at goal 12.9 m starts the solve at 13 m (measured: 12 iterations
  // against 23 cold; with pushes and mu_init of 1e-9 it took 34).
  const SolveSummary& c = cold();
  ASSERT_EQ(c.status, Termination::kSuccess);
  Scenario before = load_scenario("paper-a2");
  before.goal = 12.9;
  MultipleShootingNlp nlp_before{make_ocp_26(before), rk4};
  const SolveSummary b = solve(nlp_before, options);
  ASSERT_EQ(b.status, Termination::kSuccess);
  SolverOptions o = options;
  o.w0 = b.w;
  o.lambda0 = b.lambda;
  o.z_l0 = b.z_l;
  o.z_u0 = b.z_u;
  const SolveSummary warm = solve(nlp, o);
  ASSERT_EQ(warm.status, Termination::kSuccess) << warm.FullReport();
  EXPECT_LT(warm.iterations, c.iterations * 3 / 4) << "cold " << c.iterations << ", warm " << warm.iterations;
  EXPECT_NEAR(warm.objective, c.objective, 1e-6 * std::abs(c.objective));
}

}  // namespace
}  // namespace tb::test_ipopt_paper_heavy
