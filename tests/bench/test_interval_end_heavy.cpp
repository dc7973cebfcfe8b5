// Balance between knots (optimized build only): paper-a2-torque70, whose balance constraint is active,
// solved with and without constraints_at_interval_end; the plan's support margins checked on the exact flow
// of each interval from its planned knot.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>

#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"
#include "integrators/cvodes.hpp"
#include "problem/model/model.hpp"

namespace tb::test_interval_end_heavy {
namespace {

// Smallest support margin min(mu_r, mu_f) (eqs. 10-11) of a plan on the exact flow of each interval from
// its planned knot x_i under u_i (CVODES, rtol 1e-10), with the interval's model, at the knot, at 10
// interior points and at the interval's end; `at_end` gets the smallest over the ends alone.
double min_margin_between_knots(const PipelineResult& r, double& at_end) {
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  o.max_steps = 200000;
  CvodesIntegrator exact(o);
  const RobotParams& p = r.scenario.robot;
  const RobotDynamics loaded(p, true), unloaded(p, false);
  const std::vector<OcpStage> st = stages(r.motion, r.release_index);
  double m = std::numeric_limits<double>::infinity();
  at_end = m;
  constexpr int kSub = 11;  // sub-points j = 1..11 of delta / 11; j = 11 is the interval's end
  for (std::size_t i = 0; i < st.size(); ++i) {
    const ContinuousDynamics& f = st[i].loaded ? static_cast<const ContinuousDynamics&>(loaded) : unloaded;
    const Vec3& u = r.motion.u[i];
    Vec6 x = r.motion.x[i];
    m = std::min(m, balance_margins<double>(p, x, u, st[i].loaded).minCoeff());
    for (int j = 1; j <= kSub; ++j) {
      Vec6 next;
      exact.step(f, x, u, st[i].delta / kSub, next, nullptr);
      x = next;
      const double b = balance_margins<double>(p, x, u, st[i].loaded).minCoeff();
      m = std::min(m, b);
      if (j == kSub) at_end = std::min(at_end, b);
    }
  }
  return m;
}

PipelineResult solve(const std::string& scenario, bool at_interval_end) {
  Scenario s = load_scenario(scenario);
  s.constraints_at_interval_end = at_interval_end;
  // The end rows alone, at the paper's discretization (one RK4 step, no sub-points; the sub-points' own
  // test is test_subpoints_heavy.cpp).
  s.constraints_at_subpoints = 0;
  s.integrator_options.rk4_substeps = 1;
  RunConfig c;
  c.integrator_options = s.integrator_options;
  c.solver.time_limit_s = 300;
  const PipelineResult r = run_pipeline(s, c);
  std::printf("%s", human_summary(r).c_str());
  return r;
}

TEST(IntervalEndHeavy, Torque70BalanceHoldsBetweenKnotsOnlyWithTheOption) {
  const PipelineResult off = solve("paper-a2-torque70", false);
  const PipelineResult on = solve("paper-a2-torque70", true);
  ASSERT_TRUE(off.nlp_solved) << human_summary(off);
  ASSERT_TRUE(on.nlp_solved) << human_summary(on);
  // The verdict (issue: "fails plan_consistent without the option and passes with it").
  EXPECT_FALSE(off.plan_consistent) << off.plan_check;
  EXPECT_TRUE(on.plan_consistent) << on.plan_check;
  EXPECT_EQ(on.nlps.front().num_variables, off.nlps.front().num_variables);      // 816
  EXPECT_EQ(on.nlps.front().num_constraints, off.nlps.front().num_constraints + 2 * 90);  // 904 vs 724

  double end_off = 0, end_on = 0;
  const double m_off = min_margin_between_knots(off, end_off);
  const double m_on = min_margin_between_knots(on, end_on);
  std::printf("min support margin between knots [N m]: without %.4f (ends %.4f), with %.4f (ends %.4f)\n", m_off,
              end_off, m_on, end_on);
  // Without the option the knots balance but the interval ends do not: the margin leaks to -8.67 N m
  // (measured), the open-loop re-simulation's fine grid to -7.8 N m.
  EXPECT_GE(off.validation.min_margin_knots, -1e-5);
  EXPECT_LT(end_off, -5.0);
  EXPECT_LT(m_off, -5.0);
  // With it, no support force goes negative between knots beyond the plan's own integration error (RK4
  // against the exact flow: -1e-4 N m measured).
  EXPECT_GE(end_on, -1e-3);
  EXPECT_GE(m_on, -1e-3);
  EXPECT_GE(on.validation.min_margin_fine, 0.0);  // the open-loop re-simulation: +0.52 N m measured
  // The price: a slightly higher cost (the set is smaller).
  EXPECT_GT(on.nlps.front().summary.objective, off.nlps.front().summary.objective);
}

// The aggressive S2 scenarios, whose balance constraint is active at the knots too (their files turn the end
// rows on): measured on the exact flow from each knot, as above.
TEST(IntervalEndHeavy, AggressiveS2BalanceHoldsBetweenKnotsWithTheOption) {
  for (const std::string sc : {"aggressive-c2-s2", "aggressive-c3-s2"}) {
    SCOPED_TRACE(sc);
    EXPECT_TRUE(load_scenario(sc).constraints_at_interval_end) << "the file's default";
    const PipelineResult off = solve(sc, false);
    const PipelineResult on = solve(sc, true);
    ASSERT_TRUE(off.nlp_solved);
    ASSERT_TRUE(on.nlp_solved);
    double end_off = 0, end_on = 0;
    const double m_off = min_margin_between_knots(off, end_off);
    const double m_on = min_margin_between_knots(on, end_on);
    std::printf("%s: min support margin between knots [N m]: without %.4f (ends %.4f), with %.4f (ends %.4f)\n",
                sc.c_str(), m_off, end_off, m_on, end_on);
    // Without: -9.37 / -9.38 N m (measured). With: the ends hold (>= -1e-4), inside the intervals the margin
    // dips below its end values by up to 0.014 N m (measured: -0.0138 / -0.0110), as rows at the ends
    // alone allow; 0.15 % of the leak without them.
    EXPECT_LT(m_off, -5.0);
    EXPECT_LT(end_off, -5.0);
    EXPECT_GE(end_on, -1e-3);
    EXPECT_GE(m_on, -0.02);
  }
}

}  // namespace
}  // namespace tb::test_interval_end_heavy
