// The solve wrapper every backend shares (backends/nlp/run_solve.hpp): option check, counts, clocks and
// the Hessian mode given and used.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "backends/factory/factory.hpp"
#include "backends/nlp/run_solve.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb {
namespace test_solve_wrapper {

using testing::DenseNlp;

/// hs071 without second derivatives (as an NLP over CVODES).
std::unique_ptr<DenseNlp> hs071_without_hessian() {
  auto p = testing::hs071();
  p->hess_lag = nullptr;
  return p;
}

SolverOptions quick() {
  SolverOptions o;
  o.time_limit_s = 60;
  return o;
}

TEST(SolveWrapper, CountsAndTimesTheBody) {
  auto p = testing::hs071();
  bool ran = false;
  const SolveSummary s = run_solve("test", *p, quick(), [&](CountingNlp& nlp, const Stopwatch&, SolveSummary& out) {
    ran = true;
    Eigen::VectorXd w(4), g(4), c(2);
    nlp.initial_point(w);
    for (int k = 0; k < 3; ++k) out.objective = nlp.objective(w);
    nlp.gradient(w, g);
    nlp.constraints(w, c);
    out.status = Termination::kSuccess;
  });
  EXPECT_TRUE(ran);
  EXPECT_EQ(s.backend, "test");
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_EQ(s.evals.f, 3);
  EXPECT_EQ(s.evals.grad, 1);
  EXPECT_EQ(s.evals.con, 1);
  EXPECT_EQ(s.evals.jac, 0);
  EXPECT_EQ(s.evals.hess, 0);
  EXPECT_NEAR(s.objective, p->f(p->w0), 1e-12);
  // The evaluations' time is measured inside the body's: nested intervals of one steady clock.
  EXPECT_GT(s.t_eval_s, 0.0);  // five evaluations took time (nanosecond clocks)
  EXPECT_LE(s.t_eval_s, s.wall_s);
  EXPECT_GT(s.cpu_s, 0.0);

  // Work outside the evaluations is not evaluation time: a body that evaluates nothing has none at all.
  const SolveSummary idle = run_solve("test", *p, quick(), [](CountingNlp&, const Stopwatch&, SolveSummary& out) {
    volatile double x = 0;
    for (int i = 0; i < 100000; ++i) x = x + 1;
    out.status = Termination::kSuccess;
  });
  EXPECT_EQ(idle.t_eval_s, 0.0);
  EXPECT_EQ(idle.evals.f + idle.evals.grad + idle.evals.con + idle.evals.jac + idle.evals.hess, 0);
}

TEST(SolveWrapper, InvalidOptionsAreRejectedByNameBeforeTheBody) {
  auto p = testing::hs071();
  struct Case {
    const char* option;
    SolverOptions o;
  };
  std::vector<Case> cases(3);
  cases[0] = {"tol", quick()}, cases[0].o.tol = -1;
  cases[1] = {"max_iter", quick()}, cases[1].o.max_iter = -1;
  cases[2] = {"time_limit_s", quick()}, cases[2].o.time_limit_s = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.option);
    bool ran = false;
    const SolveSummary s = run_solve("test", *p, c.o, [&](CountingNlp&, const Stopwatch&, SolveSummary&) { ran = true; });
    EXPECT_FALSE(ran);
    EXPECT_EQ(s.status, Termination::kInvalidInput);
    EXPECT_EQ(s.native_status, "invalid_options");
    EXPECT_NE(s.message.find(c.option), std::string::npos) << s.message;
    EXPECT_EQ(s.evals.f, 0);
    for (const char* backend : {"ipopt", "slsqp", "sqp"}) {
      const SolveSummary b = create_solver(backend)->solve(*p, c.o);
      EXPECT_EQ(b.status, Termination::kInvalidInput) << backend;
      EXPECT_EQ(b.backend, backend);
      EXPECT_EQ(b.message.rfind(std::string(backend) + ": invalid options: ", 0), 0u) << b.message;
      EXPECT_NE(b.message.find(c.option), std::string::npos) << b.message;
      EXPECT_EQ(b.evals.f + b.evals.grad + b.evals.con, 0) << backend;
    }
  }
}

TEST(SolveWrapper, AnExceptionLeavingTheBodyIsNumericalTrouble) {
  auto p = testing::hs071();
  const SolveSummary s = run_solve("test", *p, quick(), [](CountingNlp& nlp, const Stopwatch&, SolveSummary&) {
    Eigen::VectorXd w(4);
    nlp.initial_point(w);
    nlp.objective(w);
    throw std::runtime_error("body failed");
  });
  EXPECT_EQ(s.status, Termination::kNumericalTrouble);
  EXPECT_NE(s.message.find("test: body failed"), std::string::npos) << s.message;
  EXPECT_EQ(s.evals.f, 1);  // counted up to the exception
}

TEST(SolveWrapper, HessianGivenAndUsed) {
  auto with = testing::hs071();
  auto without = hs071_without_hessian();
  SolverOptions exact = quick(), qn = quick();
  qn.hessian = HessianMode::kQuasiNewton;
  EXPECT_EQ(effective_hessian(*with, exact), HessianMode::kExact);
  EXPECT_EQ(effective_hessian(*with, qn), HessianMode::kQuasiNewton);
  EXPECT_EQ(effective_hessian(*without, exact), HessianMode::kQuasiNewton);

  const SolveSummary w = run_solve("test", *without, exact, [](CountingNlp&, const Stopwatch&, SolveSummary&) {});
  EXPECT_EQ(w.hessian_given, HessianMode::kExact);
  EXPECT_EQ(w.hessian_used, HessianMode::kQuasiNewton);

  for (const char* backend : {"ipopt", "sqp"}) {
    SCOPED_TRACE(backend);
    const SolveSummary a = create_solver(backend)->solve(*with, exact);
    EXPECT_EQ(a.status, Termination::kSuccess);
    EXPECT_EQ(a.hessian_given, HessianMode::kExact);
    EXPECT_EQ(a.hessian_used, HessianMode::kExact);
    EXPECT_GT(a.evals.hess, 0);
    const SolveSummary b = create_solver(backend)->solve(*without, exact);  // asked for exact, none there
    EXPECT_EQ(b.status, Termination::kSuccess);
    EXPECT_EQ(b.hessian_given, HessianMode::kExact);
    EXPECT_EQ(b.hessian_used, HessianMode::kQuasiNewton);
    EXPECT_EQ(b.evals.hess, 0);
    const SolveSummary c = create_solver(backend)->solve(*with, qn);
    EXPECT_EQ(c.hessian_given, HessianMode::kQuasiNewton);
    EXPECT_EQ(c.hessian_used, HessianMode::kQuasiNewton);
    EXPECT_EQ(c.evals.hess, 0);
  }
  // SLSQP iterates with its own BFGS matrix whatever is asked
  const SolveSummary s = create_solver("slsqp")->solve(*with, exact);
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_EQ(s.hessian_given, HessianMode::kExact);
  EXPECT_EQ(s.hessian_used, HessianMode::kQuasiNewton);
  EXPECT_NE(s.FullReport().find("hessian            exact given, quasi-newton used"), std::string::npos)
      << s.FullReport();
}

TEST(SolveWrapper, EveryBackendIsMeasuredTheSameWay) {
  auto p = testing::hs071();
  for (const char* backend : {"ipopt", "slsqp", "sqp"}) {
    SCOPED_TRACE(backend);
    const SolveSummary s = create_solver(backend)->solve(*p, quick());
    EXPECT_EQ(s.status, Termination::kSuccess);
    EXPECT_EQ(s.backend, backend);
    EXPECT_GT(s.evals.f, 0);
    EXPECT_GT(s.evals.grad, 0);
    EXPECT_GT(s.evals.jac, 0);
    EXPECT_GT(s.wall_s, 0.0);
    EXPECT_GT(s.cpu_s, 0.0);
    EXPECT_GT(s.t_eval_s, 0.0);
    EXPECT_LE(s.t_eval_s, s.wall_s);
  }
}

}  // namespace test_solve_wrapper
}  // namespace tb
