// The run's budget (RunConfig::run_time_limit_s from budget_start) bounds the whole run: the solvers get what is
// left, and past it the verification, the plan's validation and the execution are not made; validate_plan stops
// at its deadline naming the interval reached. Deadlines already past, so that no clock decides the outcome.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "bench/lib/pipeline.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/validation.hpp"

namespace tb::test_run_budget {

using SteadyClock = std::chrono::steady_clock;

// paper-a2 on a coarse grid: delta = 0.25 s (4 throwing, 5 stopping intervals).
Scenario coarse_a2() {
  Scenario s = load_scenario("paper-a2");
  set_discretization(s, "delta", 0.25, "test");
  return s;
}

TEST(RunBudget, ValidationStopsAtItsDeadlineNamingTheInterval) {
  const Scenario s = coarse_a2();
  Trajectory t;
  const int N = s.N_t() + s.N_s();
  for (int i = 0; i <= N; ++i) {
    t.t.push_back(i * s.delta);
    t.x.push_back(s.x_init);
    if (i < N) t.u.push_back(Vec3::Zero());
  }
  Rk4Integrator rk4{1};
  try {
    (void)validate_plan(s, t, s.N_t(), rk4, nullptr, PlanTolerances{}.margin, SteadyClock::now() - std::chrono::seconds(1));
    ADD_FAILURE() << "validated past its deadline";
  } catch (const ValidationTimeLimit& e) {
    EXPECT_EQ(std::string(e.what()),
              "time limit reached in the plan's validation (each interval's flow, interval 0 of " + std::to_string(N) + ")");
  }
  EXPECT_NO_THROW((void)validate_plan(s, t, s.N_t(), rk4));  // no deadline: the whole plan
}

TEST(RunBudget, ABudgetUsedUpInSetUpLeavesNoCheckUnbounded) {
  RunConfig c;
  c.backend = "sqp";
  c.execute = true;
  c.run_time_limit_s = 1;
  c.budget_start = SteadyClock::now() - std::chrono::seconds(10);  // set-up took the whole budget
  const PipelineResult r = run_pipeline(coarse_a2(), c);
  ASSERT_EQ(r.nlps.size(), 1u);
  EXPECT_EQ(r.nlps[0].summary.status, Termination::kTimeLimit);  // the solver got 1 ms
  EXPECT_EQ(r.status, Termination::kTimeLimit);
  EXPECT_FALSE(r.nlps[0].success);  // not verified: not solved
  EXPECT_FALSE(r.nlp_solved);
  EXPECT_FALSE(r.plan_consistent);
  EXPECT_EQ(r.plan_check, "time limit of 1 s: time limit reached before the plan's validation");
  EXPECT_NE(r.message.find("time limit of 1 s reached before the verification of (26)"), std::string::npos) << r.message;
  EXPECT_FALSE(r.execution.has_value());
}

}  // namespace tb::test_run_budget
