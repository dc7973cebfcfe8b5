// The SQP backends on large NLPs (optimized build only): (26) of paper-a2 (816 variables, RK4) by the
// custom sparse SQP against Ipopt's objective, (26) of paper-a2 at delta = 0.0625 (330 variables) by NLopt's
// dense SLSQP against Ipopt's on the same NLP, and (26) of an aggressive manoeuvre (T_t = 2 s, 1176
// variables) by the custom SQP. Every point is judged by the same KKT measure (least-squares multipliers),
// never by the solver's own word. Dense SLSQP at paper scale (816 variables, about 100 s) is measured in
// bench/, not here: the paper matrix (bench/matrices/paper.toml) and BM_Solve_paper_a2/slsqp/cold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backends/factory/factory.hpp"
#include "backends/nlp/kkt.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb::test_sqp_paper_heavy {
namespace {

SolveSummary solve(const std::string& backend, Nlp& nlp, const SolverOptions& o) {
  SolveSummary s = create_solver(backend)->solve(nlp, o);
  std::printf("%s by %s\n%s", nlp.name().c_str(), backend.c_str(), s.FullReport().c_str());
  return s;
}

/// Least-squares multipliers on an epsilon-active set of 1e-4 (interior-point slacks), as the suite.
KktMeasure verify(Nlp& nlp, const SolveSummary& s) {
  KktOptions ko;
  ko.active_tol = 1e-4;
  ko.ls_regularization = 1e-13;
  return measure_kkt(nlp, s.w, nullptr, ko);
}

struct PaperA2Sparse : ::testing::Test {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp{make_ocp_26(load_scenario("paper-a2")), rk4};
  SolverOptions options;
  PaperA2Sparse() { options.time_limit_s = 300; }
};

TEST_F(PaperA2Sparse, SparseSqpReachesIpoptsObjective) {
  ASSERT_EQ(nlp.num_variables(), 816);
  const SolveSummary ip = solve("ipopt", nlp, options);
  ASSERT_EQ(ip.status, Termination::kSuccess);
  const double f_ipopt = ip.objective;
  const SolveSummary s = solve("sqp", nlp, options);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_NEAR(s.objective, f_ipopt, 1e-4 * std::abs(f_ipopt));
  const KktMeasure k = verify(nlp, s);
  EXPECT_LE(k.primal_inf, 1e-6);
  EXPECT_LE(k.dual_inf, 1e-5) << "scaled stationarity of the returned point";
  EXPECT_GT(s.evals.hess, 0);  // exact Hessian
  EXPECT_LT(s.iterations, 100);
}

// Dense SLSQP costs O(n^2 m) an iteration: at paper scale (816 variables) about 2.5 s, 39 iterations. At
// delta = 0.0625 (36 intervals, 330 variables) the same mechanism is at work in 3-5 s: its first run stops by
// its step test short of the verified rule (3.8e-4 without restarts), and fresh-BFGS restarts with
// B0 = gamma I (gamma = s^T H s / s^T s of the last step, the default) bring the returned point to Ipopt's
// minimum of the same NLP, verified (1.5e-6). At this size restarts with B0 = I pass too (8.4e-6); at 816
// variables they stall at 1.4e-5 and only the scaled ones pass (6e-8; bench/, above).
TEST(PaperA2Dense, SlsqpReachesIpoptsMinimumWithCurvatureScaledRestarts) {
  Scenario sc = load_scenario("paper-a2");
  sc.delta = 0.0625;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp{make_ocp_26(sc), rk4};
  ASSERT_EQ(nlp.num_variables(), 330);
  SolverOptions options;
  options.time_limit_s = 300;
  const SolveSummary ip = solve("ipopt", nlp, options);
  ASSERT_EQ(ip.status, Termination::kSuccess);
  const double f_ipopt = ip.objective;
  const SolveSummary s = solve("slsqp", nlp, options);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_NEAR(s.objective, f_ipopt, 1e-4 * std::abs(f_ipopt)) << "another local minimum?";
  const KktMeasure k = verify(nlp, s);
  EXPECT_LE(k.primal_inf, 10 * options.primal_tol());
  EXPECT_LE(k.dual_inf, 10 * options.tol) << "the verified rule's stationarity";
  EXPECT_NE(s.message.find("objective scale per run"), std::string::npos) << s.message;
  std::printf("slsqp: %d iterations, %.1f s, objective gap %.2e, verified primal %.2e, scaled stationarity %.2e\n",
              s.iterations, s.wall_s, std::abs(s.objective - f_ipopt) / std::abs(f_ipopt), k.primal_inf, k.dual_inf);
}

TEST(AggressiveManoeuvre, SparseSqpSolvesTwoSecondThrowing) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp{make_ocp_26(load_scenario("aggressive-c1-s1")), rk4};
  ASSERT_EQ(nlp.num_variables(), 1176);
  SolverOptions options;
  options.time_limit_s = 300;
  const SolveSummary s = solve("sqp", nlp, options);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  const KktMeasure k = verify(nlp, s);
  EXPECT_LE(k.primal_inf, 1e-6);
  EXPECT_LE(k.dual_inf, 1e-5);
  const SolveSummary ip = solve("ipopt", nlp, options);
  ASSERT_EQ(ip.status, Termination::kSuccess);
  EXPECT_NEAR(s.objective, ip.objective, 1e-4 * std::abs(ip.objective));
}

}  // namespace
}  // namespace tb::test_sqp_paper_heavy
