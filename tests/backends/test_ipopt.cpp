// The Ipopt backend on the classic problems shared with the other backends' tests: known optima,
// statuses for infeasible, iteration- and time-limited and failing problems, warm start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "backends/factory/factory.hpp"
#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/nlp/solver.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb {
namespace test_ipopt {

using testing::DenseNlp;

/// Solves and logs one line (status, iterations, objective; the message when there is one).
SolveSummary solve(Nlp& nlp, const SolverOptions& o = {}) {
  SolveSummary s = make_ipopt_solver()->solve(nlp, o);
  std::fprintf(stderr, "%s: %s%s%s\n", nlp.name().c_str(), s.BriefReport().c_str(), s.message.empty() ? "" : " -- ",
               s.message.c_str());
  return s;
}

/// Solved to the known optimum: objective within 1e-6 relative, x within 1e-5. A start at the
/// optimum may legitimately take zero iterations (min_iterations = 0).
void expect_known_optimum(const DenseNlp& p, const SolveSummary& s, int min_iterations = 1) {
  ASSERT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_EQ(s.native_status, "Solve_Succeeded");
  EXPECT_NEAR(s.objective, p.f_star, 1e-6 * std::max(1.0, std::abs(p.f_star))) << s.BriefReport();
  ASSERT_EQ(s.w.size(), p.n);
  for (int i = 0; i < p.n; ++i) EXPECT_NEAR(s.w(i), p.w_star(i), 1e-5) << "x(" << i << ")";
  EXPECT_LE(s.primal_inf, 1e-6);
  EXPECT_LE(s.dual_inf, 1e-4);
  EXPECT_GE(s.iterations, min_iterations);
  EXPECT_GT(s.evals.f, 0);
  EXPECT_GT(s.evals.grad, 0);
  EXPECT_GT(s.evals.con, 0);
  EXPECT_GT(s.evals.jac, 0);
  EXPECT_EQ(s.lambda.size(), p.m);
  EXPECT_EQ(s.z_l.size(), p.n);
  EXPECT_EQ(s.z_u.size(), p.n);
  EXPECT_GT(s.wall_s, 0);
  EXPECT_GE(s.wall_s, s.t_eval_s);
  // History: iteration 0 plus one row per iteration; infeasibility driven down at the end (some
  // of these problems start feasible, so the primal part need only stay at round-off).
  ASSERT_EQ(static_cast<int>(s.history.size()), s.iterations + 1);
  EXPECT_EQ(s.history.front().iter, 0);
  EXPECT_EQ(s.history.back().iter, s.iterations);
  EXPECT_LE(s.history.back().primal_inf, 1e-6);
  EXPECT_LE(s.history.back().dual_inf, 1e-6 * 100);
  EXPECT_LE(s.history.back().primal_inf, std::max(s.history.front().primal_inf, 1e-12));
  if (s.iterations > 0) {
    EXPECT_LT(std::max(s.history.back().primal_inf, s.history.back().dual_inf),
              std::max(s.history.front().primal_inf, s.history.front().dual_inf));
  }
  EXPECT_NEAR(s.history.back().objective, s.objective, 1e-9 * std::max(1.0, std::abs(s.objective)));
  for (const IterationRecord& r : s.history) {
    EXPECT_GT(r.barrier_mu, 0) << "barrier mu at iter " << r.iter;
    EXPECT_TRUE(std::isnan(r.penalty));
    EXPECT_GE(r.step_length, 0);
    EXPECT_LE(r.step_length, 1);
    EXPECT_EQ(r.qp_iterations, 0);
    // The iterate mapped back from Ipopt's internal one (regular mode), with its time and the step taken.
    ASSERT_EQ(r.w.size(), s.w.size()) << "iterate at iter " << r.iter;
    EXPECT_GE(r.step_norm, 0) << "iter " << r.iter;
    EXPECT_GE(r.cpu_s, 0);
    EXPECT_LE(r.wall_s, s.wall_s);
  }
  EXPECT_EQ(s.history.front().step_norm, 0.0);
  // The last iterate is the point Ipopt returns, up to its final projection into the original bounds
  // (honor_original_bounds; its bounds are relaxed by bound_relax_factor = 1e-8 while it iterates).
  EXPECT_LE((s.history.back().w - s.w).lpNorm<Eigen::Infinity>(), 1e-7 * std::max(1.0, s.w.lpNorm<Eigen::Infinity>()));
}

/// Stationarity of the Lagrangian in Ipopt's (and backends/nlp/kkt.hpp's) sign convention:
/// grad f + J^T lambda - z_l + z_u = 0.
double stationarity(DenseNlp& p, const SolveSummary& s) {
  const Eigen::VectorXd r = p.grad_f(s.w) + p.jac_c(s.w).transpose() * s.lambda - s.z_l + s.z_u;
  return r.lpNorm<Eigen::Infinity>();
}

TEST(Ipopt, FactoryNamesIt) {
  EXPECT_EQ(create_solver("ipopt")->name(), "ipopt");
  EXPECT_EQ(make_ipopt_solver()->name(), "ipopt");
}

TEST(Ipopt, Hs071) {
  auto p = testing::hs071();
  const SolveSummary s = solve(*p);
  expect_known_optimum(*p, s);
  EXPECT_GT(s.evals.hess, 0);
  EXPECT_EQ(s.backend, "ipopt");
  // x1 sits on its lower bound 1 with a positive multiplier; the product constraint is active.
  EXPECT_GT(s.z_l(0), 0.1);
  EXPECT_LT(s.z_u.lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LT(s.lambda(0), 0);  // >= constraint active: lambda <= 0 in Ipopt's convention
  EXPECT_LT(stationarity(*p, s), 1e-6);
  // Ipopt 3.11 times its augmented-system solves (MUMPS).
  EXPECT_GT(s.t_linalg_s, 0);
  EXPECT_LE(s.t_linalg_s, s.wall_s);
}

TEST(Ipopt, Hs035) {
  auto p = testing::hs035();
  const SolveSummary s = solve(*p);
  expect_known_optimum(*p, s);
  EXPECT_LT(stationarity(*p, s), 1e-6);
}

TEST(Ipopt, RosenbrockDisc) {
  auto p = testing::rosenbrock_disc();
  const SolveSummary s = solve(*p);
  expect_known_optimum(*p, s);
  EXPECT_NEAR(s.w.squaredNorm(), 1.0, 1e-6);  // the disc constraint is active
  EXPECT_LT(stationarity(*p, s), 1e-6);
}

TEST(Ipopt, QuasiNewtonSolvesHs071WithoutHessian) {
  auto p = testing::hs071();
  SolverOptions o;
  o.hessian = HessianMode::kQuasiNewton;
  const SolveSummary s = solve(*p, o);
  expect_known_optimum(*p, s);
  EXPECT_EQ(s.evals.hess, 0);
}

TEST(Ipopt, NoExactHessianFallsBackToQuasiNewton) {
  struct NoHessian : DenseNlp {
    bool has_exact_hessian() const override { return false; }
    void hessian_values(CVecRef, double, CVecRef, VecRef) override { throw std::logic_error("no Hessian here"); }
  };
  NoHessian p;
  static_cast<DenseNlp&>(p) = *testing::hs071();
  const SolveSummary s = solve(p);
  expect_known_optimum(p, s);
  EXPECT_EQ(s.evals.hess, 0);
  EXPECT_EQ(s.hessian_given, HessianMode::kExact);
  EXPECT_EQ(s.hessian_used, HessianMode::kQuasiNewton);
  EXPECT_TRUE(s.message.empty()) << s.message;
}

TEST(Ipopt, InfeasibleToyIsInfeasible) {
  auto p = testing::infeasible_toy();
  const SolveSummary s = solve(*p);
  EXPECT_EQ(s.status, Termination::kInfeasible) << s.FullReport();
  EXPECT_EQ(s.native_status, "Infeasible_Problem_Detected");
  EXPECT_GT(s.primal_inf, 0.1);  // it cannot get near feasibility
  ASSERT_EQ(s.w.size(), 2);
}

TEST(Ipopt, IterationLimit) {
  auto p = testing::extended_rosenbrock();
  SolverOptions o;
  o.max_iter = 5;
  const SolveSummary s = solve(*p, o);
  EXPECT_EQ(s.status, Termination::kIterationLimit) << s.FullReport();
  EXPECT_EQ(s.native_status, "Maximum_Iterations_Exceeded");
  EXPECT_EQ(s.iterations, 5);
  EXPECT_EQ(s.history.size(), 6u);
  ASSERT_EQ(s.w.size(), p->n);
  EXPECT_GT(std::abs(s.objective - p->f_star), 1e-3);

  // The same problem with the default budget is solved, so the limit was the reason.
  const SolveSummary full = solve(*p);
  EXPECT_EQ(full.status, Termination::kSuccess) << full.BriefReport();
  EXPECT_GT(full.iterations, 5);
}

TEST(Ipopt, WallClockLimitStopsQuickly) {
  // The limit is checked in Ipopt's intermediate callback: a limit of 1 ns has passed at the first one
  // (iteration 0), so Ipopt stops there (no clock read here; a positive limit is required).
  auto p = testing::extended_rosenbrock();
  SolverOptions o;
  o.time_limit_s = 1e-9;
  const SolveSummary s = solve(*p, o);
  EXPECT_EQ(s.status, Termination::kTimeLimit) << s.FullReport();
  EXPECT_EQ(s.native_status, "User_Requested_Stop");
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(s.history.size(), 1u);
  ASSERT_EQ(s.w.size(), p->n);
  EXPECT_NE(s.message.find("wall-clock"), std::string::npos) << s.message;
  // Under the default limit the same problem is solved (Ipopt.IterationLimit): the limit was the reason.
}

TEST(Ipopt, PrimalDualWarmStartFromOptimumTakesFewIterations) {
  auto p = testing::hs071();
  const SolveSummary cold = solve(*p);
  ASSERT_EQ(cold.status, Termination::kSuccess);
  SolverOptions o;
  o.w0 = cold.w;
  o.lambda0 = cold.lambda;
  o.z_l0 = cold.z_l;
  o.z_u0 = cold.z_u;
  const SolveSummary warm = solve(*p, o);
  expect_known_optimum(*p, warm, 0);
  EXPECT_LT(warm.iterations, cold.iterations) << "cold " << cold.iterations << ", warm " << warm.iterations;
  EXPECT_LE(warm.iterations, 3);
}

TEST(Ipopt, PrimalOnlyWarmStartIsUsed) {
  auto p = testing::rosenbrock_disc();
  SolverOptions o;
  o.w0 = p->w_star;
  const SolveSummary warm = solve(*p, o);
  expect_known_optimum(*p, warm);
  const SolveSummary cold = solve(*p);
  EXPECT_LT(warm.iterations, cold.iterations);
}

TEST(Ipopt, ThrowingObjectiveIsAStatusNotACrash) {
  auto p = testing::hs071();
  p->f = [](const Eigen::VectorXd&) -> double { throw std::runtime_error("objective exploded"); };
  const SolveSummary s = solve(*p);
  EXPECT_EQ(s.status, Termination::kNumericalTrouble) << s.FullReport();
  EXPECT_NE(s.message.find("objective exploded"), std::string::npos) << s.message;
  EXPECT_GT(s.evals.f, 0);
  EXPECT_EQ(s.w.size(), p->n);
  EXPECT_TRUE(std::isnan(s.objective));  // the start point was never evaluated
}

TEST(Ipopt, ThrowingJacobianIsAStatusNotACrash) {
  auto p = testing::hs035();
  p->jac_c = [](const Eigen::VectorXd&) -> Eigen::MatrixXd { throw std::out_of_range("jacobian index"); };
  const SolveSummary s = solve(*p);
  EXPECT_NE(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_NE(s.message.find("jacobian: jacobian index"), std::string::npos) << s.message;
}

TEST(Ipopt, OccasionalEvaluationFailuresAreCutBack) {
  // Every third objective evaluation after the first throws: Ipopt treats the trial point as
  // failed, shortens the step and converges anyway; the failures are reported in the message.
  auto p = testing::rosenbrock_disc();
  auto f = p->f;
  auto calls = std::make_shared<int>(0);
  p->f = [f, calls](const Eigen::VectorXd& x) {
    if (++*calls % 3 == 0) throw std::domain_error("outside the model's domain");
    return f(x);
  };
  const SolveSummary s = solve(*p);
  EXPECT_EQ(s.status, Termination::kSuccess) << s.FullReport();
  EXPECT_NEAR(s.objective, p->f_star, 1e-6);
  EXPECT_NE(s.message.find("outside the model's domain"), std::string::npos) << s.message;
}

TEST(Ipopt, InvalidOptionsAreRejectedWithTheirName) {
  auto p = testing::hs071();
  SolverOptions o;
  o.tol = -1;
  SolveSummary s = solve(*p, o);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("tol"), std::string::npos) << s.message;
  EXPECT_EQ(s.evals.f, 0);

  SolverOptions w;
  w.w0 = Eigen::VectorXd::Zero(3);
  s = solve(*p, w);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("w0"), std::string::npos) << s.message;

  SolverOptions l;
  l.lambda0 = Eigen::VectorXd::Zero(5);
  s = solve(*p, l);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("lambda0"), std::string::npos) << s.message;

  SolverOptions c;  // passes SolverOptions::IsValid, but Ipopt wants constr_viol_tol > 0
  c.constr_viol_tol = 0;
  s = solve(*p, c);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("constr_viol_tol"), std::string::npos) << s.message;
}

TEST(Ipopt, BadSparsityIsRejected) {
  struct BadJacobian : DenseNlp {
    Sparsity bad{{0, 7}, {0, 0}};
    const Sparsity& jacobian_sparsity() const override { return bad; }
  };
  BadJacobian p;
  static_cast<DenseNlp&>(p) = *testing::hs035();
  const SolveSummary s = solve(p);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("jacobian_sparsity"), std::string::npos) << s.message;
}

TEST(Ipopt, PrintLevelZeroIsSilent) {
  auto p = testing::hs035();
  ::testing::internal::CaptureStdout();
  const SolveSummary s = solve(*p);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_EQ(out, "");

  SolverOptions bad;  // an option Ipopt rejects is a status, silently
  bad.constr_viol_tol = 0;
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(solve(*p, bad).status, Termination::kInvalidInput);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");

  SolverOptions o;
  o.print_level = 5;
  ::testing::internal::CaptureStdout();
  solve(*p, o);
  const std::string log = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(log.find("EXIT: Optimal Solution Found"), std::string::npos) << log;
}

}  // namespace test_ipopt
}  // namespace tb
