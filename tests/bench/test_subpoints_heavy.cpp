// Velocity bounds and balance at sub-points inside the intervals (optimized build only): aggressive-c1-s1,
// whose arm reaches q2_dot's bound, solved with two RK4 substeps with and without sub-point rows (its file's
// default: one); the plan's velocities checked on the exact flow of each interval from its planned knot
// (Validation's fine grid).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"

namespace tb {
namespace subpoints_heavy {

PipelineResult solve_with_subpoints(int subpoints) {
  Scenario s = load_scenario("aggressive-c1-s1");
  s.integrator_options.rk4_substeps = 2;
  s.constraints_at_subpoints = subpoints;
  RunConfig c;
  c.solver.time_limit_s = 300;
  c.integrator_options = s.integrator_options;
  const PipelineResult r = run_pipeline(s, c);
  std::printf("%s", human_summary(r).c_str());
  return r;
}

TEST(SubpointsHeavy, VelocityBoundHoldsInsideIntervalsOnlyWithSubpoints) {
  const PipelineResult off = solve_with_subpoints(0);
  const PipelineResult on = solve_with_subpoints(1);
  ASSERT_TRUE(off.nlp_solved) << human_summary(off);
  ASSERT_TRUE(on.nlp_solved) << human_summary(on);
  // 130 intervals, one sub-point each: 3 velocity rows and 2 balance rows; no variable.
  EXPECT_EQ(on.nlps.front().num_variables, off.nlps.front().num_variables);
  EXPECT_EQ(on.nlps.front().num_constraints, off.nlps.front().num_constraints + 130 * 5);
  const Validation& a = off.validation;
  const Validation& b = on.validation;
  std::printf("largest relative bound violation on the fine grid: without %.4f (variable %d), with %.4f\n",
              a.max_rel_bound_violation_interval, a.bound_violation_variable, b.max_rel_bound_violation_interval);
  // Without: q2_dot (variable 5) passes its bound inside an interval by 1.10 % (measured), more than the 1 %
  // tolerance, which fails the verdict; the knots themselves are within their bounds.
  EXPECT_GT(a.max_rel_bound_violation_interval, PlanTolerances{}.bound);
  EXPECT_EQ(a.bound_violation_variable, 5);
  EXPECT_LT(a.max_bound_violation, 1e-6);
  EXPECT_NE(off.plan_check.find("q2_dot"), std::string::npos) << off.plan_check;
  // With the midpoint rows: 0.26 % measured, within the tolerance, and the plan consistent.
  EXPECT_LT(b.max_rel_bound_violation_interval, 0.5 * PlanTolerances{}.bound);
  EXPECT_TRUE(on.plan_consistent) << on.plan_check;
}

// aggressive-c2-s2 (SQP, cold): the margin of the last loaded interval dips below its active end row, to a
// minimum at about 0.92 of the interval. One sub-point (the midpoint) leaves the dip; the file's 11 sub-points
// put the last one at 11/12 of the interval, and the plan is consistent.
TEST(SubpointsHeavy, AggressiveC2S2MarginDipBeforeTheEndRowNeedsItsFilesSubpoints) {
  const Scenario file = load_scenario("aggressive-c2-s2");
  EXPECT_EQ(file.constraints_at_subpoints, 11);
  EXPECT_TRUE(file.constraints_at_interval_end);
  auto solve = [&](int subpoints) {
    Scenario s = file;
    s.constraints_at_subpoints = subpoints;
    RunConfig c;
    c.backend = "sqp";
    c.solver.time_limit_s = 300;
    c.integrator_options = s.integrator_options;
    const PipelineResult r = run_pipeline(s, c);
    std::printf("%s", human_summary(r).c_str());
    return r;
  };
  const PipelineResult one = solve(1);
  const PipelineResult eleven = solve(11);
  ASSERT_TRUE(one.nlp_solved) << human_summary(one);
  ASSERT_TRUE(eleven.nlp_solved) << human_summary(eleven);
  // One sub-point: -0.0138 N m on interval 79 (measured), below the -0.01 N m tolerance.
  EXPECT_LT(one.validation.min_margin_interval, -PlanTolerances{}.margin);
  EXPECT_EQ(one.validation.intervals_outside_support, std::vector<int>{79});
  EXPECT_FALSE(one.plan_consistent);
  // Eleven: +4e-7 N m (measured), within the tolerance by far; the objective rises by 0.003 %.
  EXPECT_GT(eleven.validation.min_margin_interval, -0.1 * PlanTolerances{}.margin);
  EXPECT_TRUE(eleven.plan_consistent) << eleven.plan_check;
  const double f1 = one.nlps.front().summary.objective, f11 = eleven.nlps.front().summary.objective;
  EXPECT_GT(f11, f1);
  EXPECT_LT(f11, f1 * (1 + 1e-4));
}

// Many active rows (balance at interval ends and at 3 sub-points: about a thousand active columns): the
// least-squares multipliers of the verified rule need 80 rounds at the SQP's converged point. With 30 the
// loop stopped early and read stationarity 0.24 at a point whose own is below 1e-7, so nlp_solved was false.
TEST(SubpointsHeavy, ManyActiveRowsStillVerifiedAtTheSolversPoint) {
  Scenario s = load_scenario("aggressive-c1-s2");
  s.constraints_at_interval_end = true;
  s.constraints_at_subpoints = 3;
  RunConfig c;
  c.backend = "sqp";
  c.solver.time_limit_s = 300;
  c.integrator_options = s.integrator_options;
  const PipelineResult r = run_pipeline(s, c);
  ASSERT_EQ(r.nlps.size(), 1u);
  EXPECT_TRUE(r.nlp_solved) << human_summary(r);
  EXPECT_LT(r.nlps.front().verified.dual_inf, 1e-6) << human_summary(r);
  EXPECT_LT(r.nlps.front().verified.primal_inf, 1e-6) << human_summary(r);
}

}  // namespace subpoints_heavy
}  // namespace tb
