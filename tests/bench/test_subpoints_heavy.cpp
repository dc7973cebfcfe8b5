// Velocity bounds and balance at sub-points inside the intervals (optimized build only): aggressive-c1-s1,
// whose arm reaches q2_dot's bound, solved with two RK4 substeps with and without sub-point rows (its file's
// default: one); the plan's velocities checked on the exact flow of each interval from its planned knot
// (Validation's fine grid). Then the balance between knots of aggressive-c2-s2 and -c1-s2 at their files'
// sub-points.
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

// aggressive-c1-s2 (Ipopt, warm started from its solution at 12.9 m, as the paper matrix's warm runs): a
// better local optimum (f 9.91e6 against 11.7e6 cold) whose balance constraint is active on the last throwing
// intervals. With the paper's rows at the knots and one sub-point (the old defaults), the rear margin falls
// through each of intervals 72-79 to its end under the interval's own input (-4.74 N m, measured) and jumps
// back at the next knot under the next input. The file's end rows and 7 sub-points hold it (-0.0050 N m at the
// dip, 0.925 of interval 79, before its active end row); the SQP (its cold optimum, the balance inactive) stays
// nlp_solved and consistent with them.
TEST(SubpointsHeavy, AggressiveC1S2WarmOptimumNeedsTheFilesEndRowsAndSubpoints) {
  const Scenario file = load_scenario("aggressive-c1-s2");
  EXPECT_TRUE(file.constraints_at_interval_end);
  EXPECT_EQ(file.constraints_at_subpoints, 7);
  auto solve = [&](const std::string& backend, const Scenario& s, bool warm) {
    RunConfig c;
    c.backend = backend;
    c.solver.time_limit_s = 300;
    c.integrator_options = s.integrator_options;
    if (warm) {
      RunConfig source = c;
      source.goal = s.goal - 0.1;
      const PipelineResult from = run_pipeline(s, source);
      EXPECT_TRUE(from.nlp_solved) << human_summary(from);
      for (const NlpRun& n : from.nlps) c.warm_start.push_back(n.summary);
    }
    const PipelineResult r = run_pipeline(s, c);
    std::printf("%s", human_summary(r).c_str());
    return r;
  };
  Scenario old_defaults = file;
  old_defaults.constraints_at_interval_end = false;
  old_defaults.constraints_at_subpoints = 1;
  const PipelineResult old_ipopt = solve("ipopt", old_defaults, true);
  const PipelineResult ipopt = solve("ipopt", file, true);
  const PipelineResult sqp = solve("sqp", file, false);
  ASSERT_TRUE(old_ipopt.nlp_solved) << human_summary(old_ipopt);
  ASSERT_TRUE(ipopt.nlp_solved) << human_summary(ipopt);
  ASSERT_TRUE(sqp.nlp_solved) << human_summary(sqp);
  // The old defaults: every knot inside the support (1.24 N m at least), the interval ends outside.
  const Validation& a = old_ipopt.validation;
  EXPECT_LT(a.min_margin_interval, -1.0);
  EXPECT_GT(a.min_margin_knots, 0.0);
  EXPECT_TRUE(a.knots_outside_support.empty());
  EXPECT_GE(a.intervals_outside_support.size(), 5u);
  ASSERT_FALSE(a.intervals_outside_support.empty());
  EXPECT_EQ(a.intervals_outside_support.back(), old_ipopt.release_index - 1);
  EXPECT_FALSE(old_ipopt.plan_consistent);
  // The file's defaults: the same optimum, restricted; the margin within the tolerance, read at the dip's
  // minimum (-0.0050 N m at 0.925 of interval 79; the fine grid's samples alone: -0.0037).
  EXPECT_GT(ipopt.validation.min_margin_interval, -PlanTolerances{}.margin);
  EXPECT_LT(ipopt.validation.min_margin_interval, -0.0045);
  EXPECT_TRUE(ipopt.plan_consistent) << ipopt.plan_check;
  const double f_old = old_ipopt.nlps.front().summary.objective, f = ipopt.nlps.front().summary.objective;
  EXPECT_GT(f, f_old);
  EXPECT_LT(f, f_old * (1 + 1e-3));
  EXPECT_TRUE(sqp.plan_consistent) << sqp.plan_check;
}

}  // namespace subpoints_heavy
}  // namespace tb
