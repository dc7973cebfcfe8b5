// Velocity bounds and balance at sub-points inside the intervals (optimized build only): aggressive-c1-s1,
// whose arm reaches q2_dot's bound, solved with two RK4 substeps with and without sub-point rows (its file's
// default: one); the plan's velocities checked on the exact flow of each interval from its planned knot
// (Validation's fine grid).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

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

}  // namespace subpoints_heavy
}  // namespace tb
