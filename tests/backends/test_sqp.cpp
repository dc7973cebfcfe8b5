// The sqp backend on small classic NLPs with known optima, and its statuses (limits, infeasibility,
// failing evaluations, warm start).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "backends/factory/factory.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb {
namespace test_sqp {

using testing::DenseNlp;

SolveSummary run_sqp(Nlp& nlp, SolverOptions o = {}) {
  auto solver = create_solver("sqp");
  return solver->solve(nlp, o);
}

void expect_solved(const DenseNlp& p, const SolveSummary& s, double rel = 1e-6) {
  ASSERT_EQ(s.status, Termination::kSuccess) << p.label << ": " << s.BriefReport() << "\n" << s.message;
  EXPECT_NEAR(s.objective, p.f_star, rel * std::max(1.0, std::abs(p.f_star))) << p.label;
  if (p.w_star.size() == p.n) {
    EXPECT_LT((s.w - p.w_star).lpNorm<Eigen::Infinity>(), 1e-4) << p.label;
  }
  EXPECT_LE(s.primal_inf, 1e-6);
  EXPECT_EQ(s.w.size(), p.n);
  EXPECT_EQ(s.lambda.size(), p.m);
  EXPECT_EQ(s.z_l.size(), p.n);
  EXPECT_EQ(s.z_u.size(), p.n);
  EXPECT_EQ(static_cast<int>(s.history.size()), s.iterations + 1);
  EXPECT_GT(s.evals.f, 0);
  EXPECT_GT(s.evals.hess + s.evals.grad, 0);
}

// Stationarity in Ipopt's sign convention: grad f + J^T lambda - z_l + z_u = 0, z >= 0.
void expect_ipopt_signs(DenseNlp& p, const SolveSummary& s) {
  Eigen::VectorXd g = p.grad_f(s.w);
  const Eigen::MatrixXd J = p.jac_c(s.w);
  const Eigen::VectorXd r = g + J.transpose() * s.lambda - s.z_l + s.z_u;
  EXPECT_LT(r.lpNorm<Eigen::Infinity>(), 1e-5) << p.label;
  EXPECT_GE(s.z_l.minCoeff(), 0.0);
  EXPECT_GE(s.z_u.minCoeff(), 0.0);
}

TEST(Sqp, Hs071) {
  auto p = testing::hs071();
  const SolveSummary s = run_sqp(*p);
  expect_solved(*p, s);
  expect_ipopt_signs(*p, s);
  // x1 * x2 * x3 * x4 >= 25 is active at the optimum with a lower-bound multiplier: lambda_1 <= 0.
  EXPECT_LT(s.lambda(0), 0.0);
  EXPECT_GT(s.z_l(0), 0.1);  // x1 = 1 is at its lower bound
  std::printf("hs071: %s\n  %s\n", s.BriefReport().c_str(), s.message.c_str());
}

TEST(Sqp, Hs035) {
  auto p = testing::hs035();
  const SolveSummary s = run_sqp(*p);
  expect_solved(*p, s);
  expect_ipopt_signs(*p, s);
  EXPECT_GT(s.lambda(0), 0.0);  // x1 + x2 + 2 x3 <= 3 is active: upper-bound multiplier
  std::printf("hs035: %s\n", s.BriefReport().c_str());
}

TEST(Sqp, RosenbrockDisc) {
  auto p = testing::rosenbrock_disc();
  const SolveSummary s = run_sqp(*p);
  expect_solved(*p, s);
  expect_ipopt_signs(*p, s);
  std::printf("rosenbrock_disc: %s\n", s.BriefReport().c_str());
}

TEST(Sqp, HistoryIsRecorded) {
  auto p = testing::hs071();
  const SolveSummary s = run_sqp(*p);
  ASSERT_EQ(s.status, Termination::kSuccess);
  ASSERT_GE(s.history.size(), 2u);
  EXPECT_EQ(s.history.front().iter, 0);
  EXPECT_DOUBLE_EQ(s.history.front().objective, p->f(p->w0));
  for (std::size_t k = 1; k < s.history.size(); ++k) {
    const auto& r = s.history[k];
    EXPECT_EQ(r.iter, static_cast<int>(k));
    EXPECT_GT(r.step_length, 0.0);
    EXPECT_LE(r.step_length, 1.0);
    EXPECT_GT(r.step_norm, 0.0);  // alpha > 0 along a nonzero direction moves the iterate
    EXPECT_GT(r.qp_iterations, 0);
    EXPECT_GE(r.penalty, 0.0);
    EXPECT_TRUE(std::isfinite(r.dual_inf));
    // The iterate and its times, for the verified measure per iteration (bench/lib measure_history).
    ASSERT_EQ(r.w.size(), s.w.size());
    EXPECT_NEAR((r.w - s.history[k - 1].w).lpNorm<Eigen::Infinity>(), r.step_norm, 1e-15);
    EXPECT_GE(r.wall_s, s.history[k - 1].wall_s);
    EXPECT_GE(r.cpu_s, 0.0);
  }
  EXPECT_EQ((s.history.back().w - s.w).lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_NEAR(s.history.back().objective, s.objective, 1e-12);
  EXPECT_GT(s.t_linalg_s, 0.0);
  EXPECT_LE(s.t_linalg_s, s.wall_s);
  EXPECT_LE(s.t_eval_s, s.wall_s);
}

TEST(Sqp, QuasiNewtonHs071) {
  auto p = testing::hs071();
  SolverOptions o;
  o.hessian = HessianMode::kQuasiNewton;
  const SolveSummary s = run_sqp(*p, o);
  expect_solved(*p, s);
  EXPECT_EQ(s.evals.hess, 0);
  std::printf("hs071 quasi-newton: %s\n", s.BriefReport().c_str());
}

TEST(Sqp, QuasiNewtonRosenbrockDisc) {
  auto p = testing::rosenbrock_disc();
  SolverOptions o;
  o.hessian = HessianMode::kQuasiNewton;
  o.max_iter = 500;
  const SolveSummary s = run_sqp(*p, o);
  expect_solved(*p, s);
  EXPECT_EQ(s.evals.hess, 0);
}

TEST(Sqp, InfeasibleToy) {
  auto p = testing::infeasible_toy();
  SolverOptions o;
  o.time_limit_s = 30;
  const SolveSummary s = run_sqp(*p, o);
  EXPECT_EQ(s.status, Termination::kInfeasible) << s.BriefReport() << "\n" << s.message;
  // The closest the constraints get: x = y = 1/sqrt(2) minimizes the l1 violation (sum 3 - sqrt 2 - ... > 0).
  EXPECT_GT(s.primal_inf, 0.1);
  std::printf("infeasible_toy: %s\n  %s\n", s.BriefReport().c_str(), s.message.c_str());
}

TEST(Sqp, IterationLimit) {
  auto p = testing::extended_rosenbrock(20);
  SolverOptions o;
  o.max_iter = 5;
  const SolveSummary s = run_sqp(*p, o);
  EXPECT_EQ(s.status, Termination::kIterationLimit) << s.BriefReport();
  EXPECT_EQ(s.iterations, 5);
  EXPECT_EQ(s.history.size(), 6u);
  EXPECT_EQ(s.w.size(), 20);
}

TEST(Sqp, ExtendedRosenbrockSolves) {
  auto p = testing::extended_rosenbrock(20);
  const SolveSummary s = run_sqp(*p);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.BriefReport();
  // From (-1.2, ..., -1.2) the iteration may end in the global minimum (f = 0) or in the local
  // minimum near x_1 = -1 (f ~ 3.98) of the extended Rosenbrock function; both are stationary.
  EXPECT_TRUE(std::abs(s.objective) < 1e-8 || std::abs(s.objective - 3.9866) < 1e-3) << s.objective;
}

TEST(Sqp, TimeLimitIsHonoured) {
  // A limit of 1 ns has passed by the first check, after the start point's evaluation: the solve stops
  // before its first iteration with the start point (no clock read here; a positive limit is required).
  auto p = testing::extended_rosenbrock(20);
  SolverOptions o;
  o.time_limit_s = 1e-9;
  const SolveSummary s = run_sqp(*p, o);
  EXPECT_EQ(s.status, Termination::kTimeLimit) << s.BriefReport();
  EXPECT_EQ(s.native_status, "time_limit");
  EXPECT_NE(s.message.find("wall-clock limit"), std::string::npos) << s.message;
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(s.history.size(), 1u);
  EXPECT_EQ(s.w, p->w0);
  EXPECT_EQ(s.evals.hess, 0);  // no step was computed
  // The same problem under the default limit converges, so the limit was the reason.
  EXPECT_EQ(run_sqp(*p).status, Termination::kSuccess);
}

TEST(Sqp, ThrowingNlpIsAStatus) {
  auto p = testing::hs071();
  int calls = 0;
  auto c = p->c;
  p->c = [c, &calls](const Eigen::VectorXd& x) {
    if (++calls > 3) throw std::runtime_error("model evaluation failed");
    return c(x);
  };
  const SolveSummary s = run_sqp(*p);
  EXPECT_EQ(s.status, Termination::kNumericalTrouble);
  EXPECT_NE(s.message.find("model evaluation failed"), std::string::npos) << s.message;
  EXPECT_EQ(s.w.size(), 4);
}

TEST(Sqp, NanObjectiveIsAStatus) {
  auto p = testing::hs071();
  p->f = [](const Eigen::VectorXd&) { return std::nan(""); };
  const SolveSummary s = run_sqp(*p);
  EXPECT_EQ(s.status, Termination::kNumericalTrouble);
}

TEST(Sqp, WarmStartFromTheSolution) {
  auto p = testing::hs071();
  const SolveSummary cold = run_sqp(*p);
  ASSERT_EQ(cold.status, Termination::kSuccess);
  SolverOptions o;
  o.w0 = cold.w;
  o.lambda0 = cold.lambda;
  o.z_l0 = cold.z_l;
  o.z_u0 = cold.z_u;
  const SolveSummary warm = run_sqp(*p, o);
  ASSERT_EQ(warm.status, Termination::kSuccess);
  EXPECT_LE(warm.iterations, 2);
  EXPECT_NEAR(warm.objective, p->f_star, 1e-6 * p->f_star);
  // primal point only: the multipliers come from the first QP
  SolverOptions o2;
  o2.w0 = cold.w;
  const SolveSummary warm2 = run_sqp(*p, o2);
  ASSERT_EQ(warm2.status, Termination::kSuccess);
  EXPECT_LE(warm2.iterations, 2);
  EXPECT_LT(warm2.iterations, cold.iterations);
}

TEST(Sqp, BadWarmStartIsRejected) {
  auto p = testing::hs071();
  SolverOptions o;
  o.w0 = Eigen::VectorXd::Ones(3);
  const SolveSummary s = run_sqp(*p, o);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("w0"), std::string::npos);
}

// The KKT matrix's two orderings factor the same matrix: the same iterates up to rounding, so the same
// iteration count and point.
TEST(Sqp, BothOrderingsAgree) {
  std::vector<SolveSummary> s;
  for (auto ord : {sqp::KktOrdering::kDualFirst, sqp::KktOrdering::kAmd}) {
    auto p = testing::hs071();
    SqpOptions so;
    so.ordering = ord;
    s.push_back(make_sqp_solver(so)->solve(*p, SolverOptions{}));
    expect_solved(*p, s.back());
  }
  EXPECT_EQ(s[0].iterations, s[1].iterations);
  EXPECT_LT((s[0].w - s[1].w).lpNorm<Eigen::Infinity>(), 1e-10);
}

}  // namespace test_sqp
}  // namespace tb
