// Ipopt and the custom sparse SQP on the same coarse paper-scale NLP: (26) of paper-a2 with delta = 0.25 s
// (4 throwing and 5 stopping intervals, 87 variables, RK4), cheap enough for the default tests. Both
// returned points are measured by the one KKT measure, in plain numbers, and the two objectives must agree:
// two independent algorithms reaching the same minimum.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backends/factory/factory.hpp"
#include "backends/nlp/kkt.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb {
namespace test_backend_agreement {

Scenario coarse_paper_a2() {
  Scenario s = load_scenario("paper-a2");
  s.delta = 0.25;
  s.goal = 11.5;
  return s;
}

TEST(CoarsePaperA2Backends, IpoptAndSqpReachTheSameMinimum) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp{make_ocp_26(coarse_paper_a2()), rk4};
  ASSERT_EQ(nlp.num_variables(), 9 * 9 + 6);
  SolverOptions o;  // tol 1e-6, exact Hessian
  o.time_limit_s = 120;
  KktOptions ko;  // an epsilon-active set for interior-point slacks, as the verified rule's
  ko.active_tol = 1e-4;
  ko.ls_regularization = 1e-13;
  double f[2] = {0, 0};
  int k = 0;
  for (const char* backend : {"ipopt", "sqp"}) {
    SCOPED_TRACE(backend);
    const SolveSummary s = create_solver(backend)->solve(nlp, o);
    std::printf("%s: %s\n", backend, s.BriefReport().c_str());
    ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
    const KktMeasure m = measure_kkt(nlp, s.w, nullptr, ko);
    EXPECT_LE(m.primal_inf, 1e-6) << "defects, bounds, the landing constraint";
    EXPECT_LE(m.dual_inf, 1e-5) << "scaled stationarity";
    EXPECT_GT(s.evals.hess, 0);
    f[k++] = s.objective;
  }
  // The objective is dominated by rho x_b^2 (about 5 * 9.4^2 * 9 = 4e3); a relative 1e-6 is far below any
  // difference between two local minima and above what two points within tol of the same minimum differ by.
  EXPECT_GT(f[0], 1e3);
  EXPECT_NEAR(f[1], f[0], 1e-6 * std::abs(f[0]));
}

}  // namespace test_backend_agreement
}  // namespace tb
