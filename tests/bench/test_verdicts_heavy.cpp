// The verdict plan_consistent on paper-scale plans (optimized build only): a plan whose balance leaks
// between knots fails it, a good plan passes, a plan with a perturbed knot fails on its defect.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"
#include "integrators/cvodes.hpp"

namespace tb::test_verdicts_heavy {
namespace {

// Solves `s` with Ipopt and RK4 (the defaults) and prints its summary; the verdicts are the result's.
// A test of another OCP option edits the scenario before (e.g. solve_scenario(with_option(s))).
PipelineResult solve_scenario(const Scenario& s, RunConfig c = {}) {
  c.solver.time_limit_s = 300;
  PipelineResult r = run_pipeline(s, c);
  std::printf("%s", human_summary(r).c_str());
  return r;
}

// Each built-in scenario solved once, shared by the tests below.
const PipelineResult& solved(const std::string& scenario) {
  static std::map<std::string, PipelineResult> cache;
  auto it = cache.find(scenario);
  if (it == cache.end()) it = cache.emplace(scenario, solve_scenario(load_scenario(scenario))).first;
  return it->second;
}

TEST(VerdictsHeavy, PaperA2IsSolvedAndConsistent) {
  const PipelineResult& r = solved("paper-a2");
  EXPECT_TRUE(r.nlp_solved);
  EXPECT_TRUE(r.plan_consistent) << r.plan_check;
  EXPECT_TRUE(r.success());
  const Validation& v = r.validation;
  EXPECT_LT(v.max_defect, 2e-4);              // measured 7.0e-5 (RK4, delta 0.025)
  EXPECT_LT(v.landing_error_exact_m, 1e-3);   // measured 3.2e-5
  EXPECT_GT(v.min_margin_interval, 50.0);     // measured 52.4 N m: balance inactive under (28)
  EXPECT_GT(v.min_lambda_z_interval, 500.0);  // measured 521 N
  EXPECT_TRUE(v.intervals_outside_support.empty());
  EXPECT_LT(v.resim_state_diff, 1e-5);        // measured 2.7e-6: the re-simulation's own accuracy
}

TEST(VerdictsHeavy, Torque70LeaksBetweenKnotsAndIsNotConsistent) {
  // Under (29) the balance constraint is active at the knots; between them, the front margin goes negative
  // unless the balance rows are also imposed at each interval's end (the file's default; its half "passes with
  // the option" is in test_interval_end_heavy.cpp).
  Scenario s = load_scenario("paper-a2-torque70");
  s.constraints_at_interval_end = false;
  const PipelineResult r = solve_scenario(s);
  EXPECT_TRUE(r.nlp_solved);
  EXPECT_TRUE(r.validation.knots_outside_support.empty());  // every knot is balanced
  EXPECT_GE(r.validation.min_margin_knots, -1e-6);
  EXPECT_FALSE(r.plan_consistent);
  EXPECT_EQ(r.plan_check.rfind("min margin", 0), 0u) << r.plan_check;
  EXPECT_FALSE(r.validation.intervals_outside_support.empty());  // measured 5 intervals
  EXPECT_NEAR(r.validation.min_margin_interval, -8.67, 0.3);     // measured -8.668 N m
  EXPECT_FALSE(r.success());
}

TEST(VerdictsHeavy, APerturbedKnotOfAGoodPlanFailsOnItsDefect) {
  const PipelineResult& r = solved("paper-a2");
  ASSERT_TRUE(r.plan_consistent) << r.plan_check;
  Trajectory motion = r.motion;
  motion.x[20](1) += 0.01;  // q1 of knot 20 off by 0.01 rad
  CvodesIntegrator resim(resim_options()), check(resim_check_options());
  const Validation v = validate_plan(r.scenario, motion, r.release_index, resim, &check);
  EXPECT_NEAR(v.max_defect, 0.01, 2e-3);
  EXPECT_TRUE(v.max_defect_interval == 19 || v.max_defect_interval == 20) << v.max_defect_interval;
  EXPECT_EQ(plan_inconsistency(v).rfind("max defect", 0), 0u) << plan_inconsistency(v);
}

}  // namespace
}  // namespace tb::test_verdicts_heavy
