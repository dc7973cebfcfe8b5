// Paper-scale solves of the built-in scenarios with Ipopt (optimized build only): every paper experiment
// solves, its plan lands and balances when re-simulated, and the balance switch matters under (29).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"

namespace tb::test_solve_heavy {
namespace {

// Each scenario solved once per integrator, shared by the tests below.
const PipelineResult& solved(const std::string& scenario, const std::string& integrator = "rk4") {
  static std::map<std::string, PipelineResult> cache;
  const std::string key = scenario + "/" + integrator;
  auto it = cache.find(key);
  if (it == cache.end()) {
    RunConfig c;
    c.integrator = integrator;
    c.solver.time_limit_s = 300;
    it = cache.emplace(key, run_pipeline(load_scenario(scenario), c)).first;
    std::printf("%s", human_summary(it->second).c_str());
  }
  return it->second;
}

void expect_success(const PipelineResult& r) {
  ASSERT_EQ(r.status, Termination::kSuccess) << human_summary(r);
  EXPECT_TRUE(r.nlp_solved) << "verified KKT (pipeline.hpp)";
  for (const NlpRun& n : r.nlps) {
    SCOPED_TRACE(n.nlp);
    EXPECT_LE(n.verified.primal_inf, kVerifyFactor * 1e-6);
    EXPECT_LE(n.verified.dual_inf, kVerifyFactor * 1e-6);
  }
  EXPECT_NEAR(r.release.x_land, r.scenario.goal, 1e-6);
  EXPECT_LT(r.motion.x.back().tail<3>().norm(), 1e-6);
  EXPECT_LT(r.validation.max_bound_violation, 1e-6);
  EXPECT_TRUE(r.message.empty()) << r.message;
}

TEST(SolveHeavy, PaperA0ByContinuationFromTheGoalBefore) {
  // The paper's goal 11.9 m is reached warm-started from 11.8 m's solution (the scenario file says why).
  RunConfig c;
  c.solver.time_limit_s = 300;
  c.goal = 11.8;
  const Scenario s = load_scenario("paper-a0");
  const PipelineResult before = run_pipeline(s, c);
  expect_success(before);
  for (const NlpRun& n : before.nlps) c.warm_start.push_back(n.summary);
  c.goal.reset();
  const PipelineResult r = run_pipeline(s, c);
  std::printf("%s", human_summary(r).c_str());
  expect_success(r);
  EXPECT_DOUBLE_EQ(r.scenario.goal, 11.9);
}
TEST(SolveHeavy, PaperA1) { expect_success(solved("paper-a1")); }
TEST(SolveHeavy, PaperA2) { expect_success(solved("paper-a2")); }
TEST(SolveHeavy, PaperA2Torque70) { expect_success(solved("paper-a2-torque70")); }
TEST(SolveHeavy, PaperA2Cvodes) {
  const PipelineResult& r = solved("paper-a2", "cvodes");
  EXPECT_EQ(r.hessian_used, HessianMode::kQuasiNewton);  // CVODES gives no second derivatives
  expect_success(r);
  // CVODES integrates the defects accurately: its plan lands where it aims when re-simulated.
  EXPECT_LT(r.validation.landing_error_m, 1e-3);
  // The defects hold to CVODES' rtol 1e-8 per interval, but the plan is open loop: the re-simulation
  // (rtol 1e-10) drifts from the knots by 0.023 at most (measured), RK4's plan by 0.35.
  EXPECT_LT(r.validation.max_resim_deviation, 0.05);
  EXPECT_LT(r.validation.final_speed, 0.05);  // and comes to rest (measured 0.024; RK4's plan 0.37)
}

TEST(SolveHeavy, PaperA2LandsWithinTwoCentimetres) {
  const PipelineResult& r = solved("paper-a2");
  ASSERT_EQ(r.status, Termination::kSuccess);
  EXPECT_LT(r.validation.landing_error_m, 0.02);
  // The stopping phase is open loop: RK4's O(delta^4) defect error drifts in the exact re-simulation
  // (final speed 0.37 measured); the planned final velocity itself is zero.
  EXPECT_LT(r.validation.final_speed, 1.0);
}

TEST(SolveHeavy, BalanceUnderBounds28IsInactive) {
  // Paper section 5.4: under (28) the ZMP stays far from the support's ends.
  const PipelineResult& r = solved("paper-a2");
  ASSERT_EQ(r.status, Termination::kSuccess);
  EXPECT_GT(r.validation.min_margin_knots, 1.0);
  EXPECT_TRUE(r.validation.knots_outside_support.empty());
}

TEST(SolveHeavy, Torque70KeepsTheZmpInsideAndNoBalanceLeavesIt) {
  const PipelineResult& on = solved("paper-a2-torque70");
  ASSERT_EQ(on.status, Termination::kSuccess);
  EXPECT_TRUE(on.validation.knots_outside_support.empty());
  EXPECT_GE(on.validation.min_margin_knots, -1e-6);
  EXPECT_GE(on.validation.zmp_min_knots, on.scenario.robot.p_r - 1e-6);
  EXPECT_LE(on.validation.zmp_max_knots, on.scenario.robot.p_f + 1e-6);
  // The balance constraint is active under (29): with the rows at the interval ends (the scenario's
  // constraints_at_interval_end) it is active there, the knots keep 6.2 N m (measured), the fine grid >= 0.
  EXPECT_TRUE(on.scenario.constraints_at_interval_end);
  EXPECT_LT(on.validation.min_margin_knots, 10.0);
  EXPECT_GE(on.validation.min_margin_fine, 0.0);

  const PipelineResult& off = solved("paper-a2-torque70-nobalance");
  ASSERT_EQ(off.status, Termination::kSuccess) << human_summary(off);
  EXPECT_FALSE(off.validation.knots_outside_support.empty());
  EXPECT_LT(off.validation.min_margin_knots, 0.0);
  // Not plan_consistent by design: the verdict requires the margins also without balance rows (README
  // "Verdicts": a plan that tips is not a motion of the model).
  EXPECT_FALSE(off.plan_consistent);
  EXPECT_NE(off.plan_check.find("min margin"), std::string::npos) << off.plan_check;
  std::printf("paper-a2-torque70-nobalance: %zu knots outside the support, first %d, ZMP in [%.4f, %.4f] m\n",
              off.validation.knots_outside_support.size(), off.validation.knots_outside_support.front(),
              off.validation.zmp_min_knots, off.validation.zmp_max_knots);
}

}  // namespace
}  // namespace tb::test_solve_heavy
