// The paper's own figures (spec, "The paper's reported results"): release velocity, flight time and range of
// Approaches 0, 1 and 2 at their maximum goals, against this project's solves of the same experiments
// (default robot, SQP, optimized build only). The paper solved with its own robot and MATLAB's SQP, so the
// figures agree to a stated tolerance, not to digits; each tolerance says what it allows and why.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"

namespace tb::test_paper_figures_heavy {
namespace {

struct PaperThrow {
  const char* scenario;
  double vx, vz, t_f, range;  // the spec's table [m/s, m/s, s, m]
};

PipelineResult solve_with_sqp(const std::string& scenario) {
  RunConfig c;
  c.backend = "sqp";
  c.solver.time_limit_s = 300;
  const PipelineResult r = run_pipeline(load_scenario(scenario), c);
  std::printf("%s", human_summary(r).c_str());
  return r;
}

// Tolerances, from the measured gaps (docs/decisions.md, "The paper's figures"):
// - range and the horizontal release speed within 10 %: the default robot's throws are 6-9 % shorter than the
//   paper's at the same goals (the same reach, other link and mass parameters);
// - flight time within 5 %: it depends mostly on the release height, which the goal and the arm fix;
// - the vertical release speed within 0.3 m/s: small against vx (the paper's are 0.03-0.34 m/s) and the least
//   determined figure of the throw (a flat optimum between height and speed).
TEST(PaperFigures, ReleaseVelocityFlightTimeAndRangeOfApproaches0To2) {
  const PaperThrow table[] = {{"paper-a0", 3.2243, 0.0284, 0.6404, 2.0648},
                              {"paper-a1", 4.8297, 0.1100, 0.6174, 2.9817},
                              {"paper-a2", 4.6793, 0.3393, 0.6439, 3.0130}};
  double range[3];
  for (int i = 0; i < 3; ++i) {
    const PaperThrow& t = table[i];
    SCOPED_TRACE(t.scenario);
    const PipelineResult r = solve_with_sqp(t.scenario);
    ASSERT_TRUE(r.nlp_solved) << human_summary(r);
    EXPECT_NEAR(r.release.v0(0), t.vx, 0.10 * t.vx);
    EXPECT_NEAR(r.release.v0(1), t.vz, 0.3);
    EXPECT_NEAR(r.release.t_f, t.t_f, 0.05 * t.t_f);
    EXPECT_NEAR(r.range, t.range, 0.10 * t.range);
    range[i] = r.range;
  }
  // The paper's ordering: Approach 0 throws shortest; 1 and 2 within 3 % of each other (2.98 and 3.01 m).
  EXPECT_LT(range[0], 0.8 * range[1]);
  EXPECT_NEAR(range[1], range[2], 0.03 * range[2]);
}

}  // namespace
}  // namespace tb::test_paper_figures_heavy
