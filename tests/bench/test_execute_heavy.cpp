// Solved plans executed in MuJoCo with contacts (optimized build only): paper-a2 is executable with
// tracking and the tracking brings it to rest; aggressive-c2-s1, whose landing point is 1e5 times more
// sensitive to a state error, is not executable open loop.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "bench/execute/execute.hpp"
#include "bench/lib/pipeline.hpp"

namespace tb::test_execute_heavy {
namespace {

const Plan& plan_of(const std::string& scenario) {
  static std::map<std::string, Plan> cache;
  auto it = cache.find(scenario);
  if (it == cache.end()) {
    RunConfig c;  // Ipopt, RK4: the cheapest solve
    const PipelineResult r = run_pipeline(load_scenario(scenario), c);
    EXPECT_TRUE(r.nlp_solved) << scenario;
    it = cache.emplace(scenario, make_plan(r.scenario, r.motion, r.release_index)).first;
  }
  return it->second;
}

ExecutionResult run(const std::string& scenario, bool tracking) {
  ExecuteOptions o;
  o.tracking = tracking;
  const ExecutionResult r = execute_plan(plan_of(scenario), o);
  std::printf("%s: %s\n", scenario.c_str(), one_line_summary(r).c_str());
  return r;
}

TEST(ExecuteHeavy, PaperA2IsExecutableWithTrackingAndComesToRest) {
  const ExecutionResult closed = run("paper-a2", true);
  EXPECT_TRUE(closed.executable) << closed.reasons;
  EXPECT_LT(std::abs(closed.landing_error), 0.005);
  EXPECT_LT(closed.end_speed, 0.01);
  EXPECT_GT(std::min({closed.min_f_wheel, closed.min_f_rear, closed.min_f_front}), 20.0);
  EXPECT_LT(closed.du_max.maxCoeff(), 1.0);  // the plan needs little feedback
  const ExecutionResult open = run("paper-a2", false);
  EXPECT_GT(open.end_speed, 0.1);  // without the tracking law it does not come to rest
  EXPECT_FALSE(open.executable);
  EXPECT_LT(closed.sensitivity, 1e3);
}

TEST(ExecuteHeavy, AggressiveC2S1IsNotExecutableOpenLoop) {
  const ExecutionResult open = run("aggressive-c2-s1", false);
  EXPECT_FALSE(open.executable);
  EXPECT_GT(std::abs(open.landing_error), 0.5);
  EXPECT_GT(open.sensitivity, 1e5);
  const ExecutionResult closed = run("aggressive-c2-s1", true);
  EXPECT_TRUE(closed.executable) << closed.reasons;
}

}  // namespace
}  // namespace tb::test_execute_heavy
