// Every backend's returned point re-measured by the one KKT measure (backends/nlp/kkt.hpp), with least-squares
// multipliers computed from the point alone, against plain numbers: what a backend reports about itself, and
// the constants of the verified rule, play no part. The numbers are ten times the tolerance the backend was
// given, as the nlp_solved rule states (README): Ipopt relaxes every bound by its bound_relax_factor (1e-8
// relative) and returns points up to 3e-8 outside them on HS071/HS035 at tol 1e-8.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include "backends/factory/factory.hpp"
#include "backends/nlp/kkt.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb::test_kkt_of_backends {
namespace {

const char* const kBackends[] = {"ipopt", "slsqp", "sqp"};

KktMeasure solve_and_measure(const std::string& backend, Nlp& nlp, double tol,
                             HessianMode hessian = HessianMode::kExact) {
  SolverOptions o;
  o.tol = tol;
  o.hessian = hessian;
  const SolveSummary s = create_solver(backend)->solve(nlp, o);
  EXPECT_EQ(s.status, Termination::kSuccess) << backend << " on " << nlp.name() << ": " << s.message;
  KktOptions k;
  k.active_tol = 1e-6;
  const KktMeasure m = measure_kkt(nlp, s.w, nullptr, k);
  std::printf("%-6s %-12s primal %.2e  dual %.2e  compl %.2e  (reported: primal %.2e, dual %.2e)\n", backend.c_str(),
              nlp.name().c_str(), m.primal_inf, m.dual_inf, m.complementarity, s.primal_inf, s.dual_inf);
  return m;
}

TEST(KktOfBackends, Hs071AtTolerance1e8) {
  for (const char* backend : kBackends) {
    auto p = testing::hs071();
    const KktMeasure k = solve_and_measure(backend, *p, 1e-8);
    EXPECT_LE(k.primal_inf, 1e-7) << backend;
    EXPECT_LE(k.dual_inf, 1e-7) << backend;
    EXPECT_LE(k.complementarity, 1e-7) << backend;
    EXPECT_NEAR(p->f(p->w_star), 17.0140173, 1e-6);  // Hock and Schittkowski's optimum of problem 71
  }
}

// Quasi-Newton iterations converge superlinearly, not quadratically, so a stopping test that is looser than
// the tolerance returns a point that is measurably worse.
TEST(KktOfBackends, Hs071QuasiNewtonAtTolerance1e8) {
  for (const char* backend : kBackends) {
    auto p = testing::hs071();
    const KktMeasure k = solve_and_measure(backend, *p, 1e-8, HessianMode::kQuasiNewton);
    EXPECT_LE(k.primal_inf, 1e-7) << backend;
    EXPECT_LE(k.dual_inf, 1e-7) << backend;
    EXPECT_LE(k.complementarity, 1e-7) << backend;
  }
}

TEST(KktOfBackends, Hs035AtTolerance1e8) {
  for (const char* backend : kBackends) {
    auto p = testing::hs035();
    const KktMeasure k = solve_and_measure(backend, *p, 1e-8);
    EXPECT_LE(k.primal_inf, 1e-7) << backend;
    EXPECT_LE(k.dual_inf, 1e-7) << backend;
    EXPECT_LE(k.complementarity, 1e-7) << backend;
  }
}

// Paper-a2 at delta = 0.125 s (18 intervals, 168 variables): the paper's NLP (26), small enough for dense SLSQP
// under the sanitizers.
TEST(KktOfBackends, CoarsePaperA2AtTolerance1e6) {
  Scenario sc = load_scenario("paper-a2");
  set_discretization(sc, "delta", 0.125, "test");
  for (const char* backend : kBackends) {
    Rk4Integrator rk4;
    MultipleShootingNlp nlp(make_ocp_26(sc), rk4);
    ASSERT_EQ(nlp.num_variables(), 168);
    const KktMeasure k = solve_and_measure(backend, nlp, 1e-6);
    EXPECT_LE(k.primal_inf, 1e-5) << backend;
    EXPECT_LE(k.dual_inf, 1e-5) << backend;
  }
}

}  // namespace
}  // namespace tb::test_kkt_of_backends
