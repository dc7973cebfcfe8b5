// The SQP's infeasibility verdict on a paper-scale NLP (optimized build only): (26) of paper-a2 with the
// goal at 100 m, far beyond any throw the robot can make (its largest is about 20 m). Ipopt ends in
// `infeasible` (Infeasible_Problem_Detected, about 400 iterations); the custom SQP must say the same within
// a few tens of iterations, at a point whose violation is of the same order as Ipopt's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backends/factory/factory.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb::test_sqp_infeasible_heavy {
namespace {

Scenario goal_100() {
  Scenario sc = load_scenario("paper-a2");
  sc.goal = 100;
  return sc;
}

TEST(SqpInfeasibleGoal, PaperA2AtOneHundredMetresIsInfeasibleForBothBackends) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp{make_ocp_26(goal_100()), rk4};
  SolverOptions options;
  options.time_limit_s = 300;
  const SolveSummary ipopt = create_solver("ipopt")->solve(nlp, options);
  const SolveSummary sqp = create_solver("sqp")->solve(nlp, options);
  std::printf("ipopt: %s\nsqp: %s\n  %s\n", ipopt.BriefReport().c_str(), sqp.BriefReport().c_str(), sqp.message.c_str());
  ASSERT_EQ(ipopt.status, Termination::kInfeasible) << ipopt.FullReport();
  ASSERT_EQ(sqp.status, Termination::kInfeasible) << sqp.FullReport();
  EXPECT_EQ(sqp.native_status, "infeasible_stationary");
  EXPECT_LT(sqp.iterations, 60) << "the verdict comes promptly, not after the penalty's growth";
  // the landing row's violation (88 m at the start): both end near 80 m (measured: Ipopt 80.0, SQP 81.9)
  EXPECT_GT(sqp.primal_inf, 0.5 * ipopt.primal_inf);
  EXPECT_LT(sqp.primal_inf, 2.0 * ipopt.primal_inf);
  for (const IterationRecord& r : sqp.history) {
    if (std::isfinite(r.penalty)) {
      EXPECT_LE(r.penalty, 1e12) << "iteration " << r.iter << ": the elastic weight (7e30 once)";
    }
  }
}

}  // namespace
}  // namespace tb::test_sqp_infeasible_heavy
