// prepare_first_solve (the solve of a pipeline's first NLP set up as run_pipeline sets it up, timed alone by
// throwbench-micro) and warm_start_from (a warm run's source), on the coarse paper-a2 (delta = 0.125 s).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_pipeline.hpp"

namespace tb::test_first_solve {
namespace {

Scenario coarse_a2() {
  Scenario s = load_scenario("paper-a2");
  set_discretization(s, "delta", 0.125, "test");
  s.goal = 11.5;
  return s;
}

RunConfig sqp_config(const Scenario& s) {
  RunConfig c;
  c.backend = "sqp";
  c.integrator_options = s.integrator_options;
  return c;
}

TEST(FirstSolve, SolvesTheNlpThatRunPipelineSolves) {
  const Scenario s = coarse_a2();
  for (const char* backend : {"sqp", "ipopt"}) {
    RunConfig c = sqp_config(s);
    c.backend = backend;
    const PipelineResult r = run_pipeline(s, c);
    ASSERT_TRUE(r.nlp_solved) << backend;
    FirstSolve f = prepare_first_solve(s, c);
    EXPECT_EQ(f.nlp->num_variables(), r.nlps[0].num_variables);
    EXPECT_EQ(f.nlp->num_constraints(), r.nlps[0].num_constraints);
    EXPECT_EQ(f.options.w0.size(), 0) << "cold";
    const SolveSummary alone = f.solver->solve(*f.nlp, f.options);
    // The same computation: the same iterations and objective (to rounding of a deterministic run).
    EXPECT_EQ(alone.status, Termination::kSuccess) << backend;
    EXPECT_EQ(alone.iterations, r.nlps[0].summary.iterations) << backend;
    EXPECT_NEAR(alone.objective, r.nlps[0].summary.objective, 1e-12 * std::abs(r.nlps[0].summary.objective))
        << backend;
    EXPECT_GT(alone.objective, 0);
  }
}

TEST(FirstSolve, WarmStartFromTheNeighbouringGoal) {
  const Scenario s = coarse_a2();
  const RunConfig c = sqp_config(s);
  const suite::WarmStart w = suite::warm_start_from(s, c, -0.1);
  EXPECT_DOUBLE_EQ(w.source.goal, 11.4);
  EXPECT_EQ(w.source.status, "success");
  EXPECT_TRUE(w.source.used);
  EXPECT_TRUE(w.nlp_solved);
  ASSERT_EQ(w.solutions.size(), 1u);

  RunConfig warm = c;
  warm.warm_start = w.solutions;
  FirstSolve f = prepare_first_solve(s, warm);
  EXPECT_DOUBLE_EQ(f.scenario.goal, 11.5);
  ASSERT_EQ(f.options.w0.size(), f.nlp->num_variables());
  EXPECT_EQ(f.options.w0, w.solutions[0].w);
  EXPECT_EQ(f.options.lambda0, w.solutions[0].lambda);  // multipliers too
  EXPECT_EQ(f.options.z_l0.size(), f.nlp->num_variables());
  const SolveSummary alone = f.solver->solve(*f.nlp, f.options);
  const PipelineResult cold = run_pipeline(s, c), piped = run_pipeline(s, warm);
  ASSERT_TRUE(piped.nlp_solved);
  EXPECT_EQ(alone.iterations, piped.nlps[0].summary.iterations);
  EXPECT_LT(alone.iterations, cold.nlps[0].summary.iterations);
  EXPECT_NEAR(alone.objective, cold.nlps[0].summary.objective, 1e-6 * cold.nlps[0].summary.objective);

  // The goal given in the configuration moves the source with it.
  RunConfig at = c;
  at.goal = 11.6;
  EXPECT_DOUBLE_EQ(suite::warm_start_from(s, at, -0.1).source.goal, 11.5);
}

TEST(FirstSolve, BadConfigurationThrowsAsRunPipelineDoes) {
  const Scenario s = coarse_a2();
  RunConfig c = sqp_config(s);
  c.goal = s.x_init(0) - 1;  // behind the robot
  EXPECT_THROW(prepare_first_solve(s, c), std::invalid_argument);
  c = sqp_config(s);
  c.solver.backend["no_such"] = "1";
  EXPECT_THROW(prepare_first_solve(s, c), std::invalid_argument);
  c = sqp_config(s);
  SolveSummary wrong;
  wrong.w = Eigen::VectorXd::Zero(3);
  c.warm_start = {wrong};
  try {
    prepare_first_solve(s, c);
    ADD_FAILURE() << "a warm start of the wrong size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("warm_start[0] ((26)): w has 3 entries"), std::string::npos) << e.what();
  }
  c.warm_start = {wrong, wrong};
  EXPECT_THROW(prepare_first_solve(s, c), std::invalid_argument);
}

}  // namespace
}  // namespace tb::test_first_solve
