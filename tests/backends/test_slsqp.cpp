#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "backends/factory/factory.hpp"
#include "backends/nlp/kkt.hpp"
#include "backends/slsqp/slsqp_problem.hpp"
#include "backends/slsqp/slsqp_solver.hpp"
#include "backends/nlp/solver.hpp"
#include "tests/backends/classic_problems.hpp"
#include "tests/derivative_check.hpp"

namespace tb {
namespace test_slsqp {

using testing::DenseNlp;
using Vec = Eigen::VectorXd;

SolveSummary solve(Nlp& nlp, SolverOptions o = {}) {
  o.time_limit_s = std::min(o.time_limit_s, 60.0);
  return create_solver("slsqp")->solve(nlp, o);
}

double rel(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

void expect_history_consistent(const SolveSummary& s) {
  ASSERT_EQ(static_cast<int>(s.history.size()), s.iterations + 1);
  for (size_t k = 0; k < s.history.size(); ++k) {
    EXPECT_EQ(s.history[k].iter, static_cast<int>(k));
    EXPECT_TRUE(std::isnan(s.history[k].dual_inf));
    EXPECT_GE(s.history[k].primal_inf, 0.0);
    // The accepted iterate and its times (the verified measure per iteration is taken from it).
    ASSERT_EQ(s.history[k].w.size(), s.w.size());
    EXPECT_GE(s.history[k].cpu_s, 0.0);
    if (k > 0) {
      EXPECT_NEAR((s.history[k].w - s.history[k - 1].w).lpNorm<Eigen::Infinity>(), s.history[k].step_norm, 1e-15);
      EXPECT_GE(s.history[k].wall_s, s.history[k - 1].wall_s);
    }
  }
  EXPECT_EQ(s.history[0].step_norm, 0.0);
  EXPECT_TRUE(std::isnan(s.history[0].step_length));
  // the start plus, per iteration, the full step and, when the line search backtracked, the point accepted
  EXPECT_GE(s.evals.grad, s.iterations + 1);
  EXPECT_LE(s.evals.grad, 2 * s.iterations + 2);
  EXPECT_GE(s.evals.f, s.evals.grad);
  EXPECT_GT(s.t_eval_s, 0.0);
  EXPECT_GE(s.wall_s, s.t_eval_s);
}

void expect_solves(DenseNlp& p, double w_tol) {
  const SolveSummary s = solve(p);
  SCOPED_TRACE(s.FullReport());
  EXPECT_EQ(s.backend, "slsqp");
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_TRUE(s.solver_says_success());
  EXPECT_LT(rel(s.objective, p.f_star), 1e-6);
  EXPECT_LT((s.w - p.w_star).lpNorm<Eigen::Infinity>(), w_tol);
  EXPECT_LT(s.primal_inf, 1e-6);
  EXPECT_LT(s.dual_inf, 1e-5);
  EXPECT_TRUE(s.lambda.size() == 0);  // SLSQP gives no multipliers
  EXPECT_GT(s.iterations, 1);
  expect_history_consistent(s);
  // the summary's measures are measure_kkt's at the returned point
  const KktMeasure k = measure_kkt(p, s.w);
  EXPECT_DOUBLE_EQ(s.primal_inf, k.primal_inf);
  EXPECT_DOUBLE_EQ(s.dual_inf, k.dual_inf);
}

TEST(Slsqp, FactoryName) { EXPECT_EQ(create_solver("slsqp")->name(), "slsqp"); }

TEST(Slsqp, Hs071) {
  auto p = testing::hs071();
  expect_solves(*p, 1e-5);
}

TEST(Slsqp, Hs035) {
  auto p = testing::hs035();
  expect_solves(*p, 1e-5);
}

TEST(Slsqp, RosenbrockDisc) {
  auto p = testing::rosenbrock_disc();
  expect_solves(*p, 1e-5);
}

TEST(Slsqp, TighterToleranceGetsCloser) {
  auto p = testing::hs071();
  SolverOptions loose, tight;
  loose.tol = 1e-3;
  tight.tol = 1e-10;
  const SolveSummary a = solve(*p, loose), b = solve(*p, tight);
  EXPECT_EQ(b.status, Termination::kSuccess);
  EXPECT_LE(a.iterations, b.iterations);
  EXPECT_LT(rel(b.objective, p->f_star), 1e-8);
  EXPECT_LT(b.dual_inf, 1e-7);
}

TEST(Slsqp, IllConditionedQuadraticToTheTolerance) {
  // kappa = 1e6: the objective changes by ~1e-12 relative per step long before the point is stationary,
  // so an objective-change test at tol^2 stopped here at a scaled stationarity of 5e-6; the default
  // (ftol 1e-15, a roundoff guard) lets the step test decide.
  auto p = testing::ill_conditioned_quadratic(10, 1e6);
  const SolveSummary s = solve(*p);
  SCOPED_TRACE(s.FullReport());
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_LE(s.dual_inf, 1e-6);
  EXPECT_LT(rel(s.objective, p->f_star), 1e-10);
  EXPECT_LT((s.w - p->w_star).lpNorm<Eigen::Infinity>(), 1e-5);
}

TEST(Slsqp, RestartsReturnTheBestRunEnd) {
  // n = 80, kappa = 1e4: the first run ends at a scaled stationarity of ~2e-5 > tol; the fresh-BFGS
  // restarts end at worse points (up to ~8e-5) here, and the best run end is what comes back.
  auto p = testing::ill_conditioned_quadratic(80, 1e4);
  SlsqpOptions one_run;
  one_run.max_restarts = 0;
  const SolveSummary a = make_slsqp_solver(one_run)->solve(*p, SolverOptions{});
  const SolveSummary b = solve(*p);
  SCOPED_TRACE(a.FullReport() + "\n" + b.FullReport());
  ASSERT_EQ(a.status, Termination::kSuccess);
  ASSERT_EQ(b.status, Termination::kSuccess);
  ASSERT_GT(a.dual_inf, 1e-6) << "the first run already converged: no restart to test";
  EXPECT_NE(b.message.find("restarted"), std::string::npos) << b.message;
  EXPECT_GT(b.iterations, a.iterations);
  EXPECT_LE(b.dual_inf, a.dual_inf);
  EXPECT_LT(rel(b.objective, p->f_star), 1e-8);
  const KktMeasure k = measure_kkt(*p, b.w, nullptr, KktOptions{});
  EXPECT_DOUBLE_EQ(b.dual_inf, k.dual_inf);  // the summary measures the point it returns
  // the iteration limit spans the runs: no budget for a restart is a limit, not a success
  SolverOptions budget;
  budget.max_iter = a.iterations;
  const SolveSummary c = solve(*p, budget);
  EXPECT_EQ(c.status, Termination::kIterationLimit) << c.FullReport();
  EXPECT_EQ(c.iterations, a.iterations);
  EXPECT_DOUBLE_EQ(c.dual_inf, a.dual_inf);
}

TEST(Slsqp, RestartsScaleTheFreshBfgsMatrixByTheCurvatureOfTheLastStep) {
  // The same quadratic: each restart hands NLopt the objective divided by gamma = s^T H s / s^T s of the
  // run's last step (SlsqpOptions::RestartScaling::kRayleigh, the default); the objective and the
  // measures come back in the NLP's own units whatever the scale of the run that returned them.
  auto p = testing::ill_conditioned_quadratic(80, 1e4);
  SlsqpOptions off;
  off.restart_scaling = SlsqpOptions::RestartScaling::kOff;
  const SolveSummary a = make_slsqp_solver(off)->solve(*p, SolverOptions{});
  const SolveSummary b = solve(*p);
  SCOPED_TRACE(a.FullReport() + "\n" + b.FullReport());
  ASSERT_EQ(b.status, Termination::kSuccess);
  EXPECT_EQ(a.message.find("objective scale per run"), std::string::npos) << a.message;
  ASSERT_NE(b.message.find("objective scale per run"), std::string::npos) << b.message;
  EXPECT_DOUBLE_EQ(b.objective, p->f(b.w));
  EXPECT_LT(rel(b.objective, p->f_star), 1e-8);
  const KktMeasure k = measure_kkt(*p, b.w, nullptr, KktOptions{});
  EXPECT_DOUBLE_EQ(b.dual_inf, k.dual_inf);
  EXPECT_LE(b.dual_inf, a.dual_inf);
  std::printf("kOff: %d iterations, dual %.2e; kRayleigh: %d iterations, dual %.2e\n", a.iterations, a.dual_inf,
              b.iterations, b.dual_inf);
}

TEST(Slsqp, WithoutAHessianTheRestartScaleComesFromGradientDifferences) {
  // On a quadratic objective with a linear constraint the gradient difference along s is H s exactly
  // (to rounding), so an NLP without second derivatives gets the same scales, run for run.
  auto exact = testing::ill_conditioned_quadratic(80, 1e4);
  auto first_order = testing::ill_conditioned_quadratic(80, 1e4);
  first_order->hess_lag = nullptr;
  ASSERT_FALSE(first_order->has_exact_hessian());
  const SolveSummary a = solve(*exact);
  const SolveSummary b = solve(*first_order);
  SCOPED_TRACE(a.FullReport() + "\n" + b.FullReport());
  ASSERT_EQ(b.status, Termination::kSuccess);
  const auto scales = [](const std::string& msg) {  // the numbers after "objective scale per run:"
    std::vector<double> v;
    const auto at = msg.find("objective scale per run:");
    if (at == std::string::npos) return v;
    std::istringstream in(msg.substr(at + 24));
    for (double x; in >> x; in.ignore(1)) v.push_back(x);
    return v;
  };
  const std::vector<double> sa = scales(a.message), sb = scales(b.message);
  ASSERT_GE(sb.size(), 2u) << b.message;
  ASSERT_EQ(sa.size(), sb.size());
  // equal to the printed 3 digits while the steps are large; later, roundoff-sized steps leave ~1%
  for (std::size_t k = 0; k < sa.size(); ++k) EXPECT_NEAR(sb[k], sa[k], 0.02 * sa[k]) << "run " << k;
  EXPECT_EQ(b.evals.hess, 0);
  EXPECT_GT(a.evals.hess, 0);
  // the exact Hessian only scales the restarts: SLSQP iterates with its BFGS matrix either way
  EXPECT_EQ(a.hessian_given, HessianMode::kExact);
  EXPECT_EQ(a.hessian_used, HessianMode::kQuasiNewton);
  EXPECT_EQ(b.hessian_used, HessianMode::kQuasiNewton);
  EXPECT_LT(rel(b.objective, exact->f_star), 1e-8);
}

TEST(Slsqp, AnEmptyRescaleIntervalIsRejectedByName) {
  for (const double bad : {0.5, 0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    SlsqpOptions o;
    o.max_rescale = bad;
    try {
      make_slsqp_solver(o);
      ADD_FAILURE() << "max_rescale = " << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("max_rescale"), std::string::npos) << e.what();
    }
  }
  SlsqpOptions ok;
  ok.max_rescale = 1;
  EXPECT_NE(make_slsqp_solver(ok), nullptr);
}

TEST(Slsqp, FixedVariableAndWarmStart) {
  // HS71 with x_1 fixed at its optimal value 1 through equal bounds: same optimum
  auto p = testing::hs071();
  p->w_u(0) = 1.0;
  expect_solves(*p, 1e-5);
  // warm start at the optimum: converges at once
  SolverOptions o;
  o.w0 = p->w_star;
  const SolveSummary s = solve(*p, o);
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_LE(s.iterations, 3);
  EXPECT_LT(rel(s.objective, p->f_star), 1e-8);
}

TEST(Slsqp, InfeasibleToyIsNoSuccess) {
  auto p = testing::infeasible_toy();
  const SolveSummary s = solve(*p);
  SCOPED_TRACE(s.FullReport());
  EXPECT_NE(s.status, Termination::kSuccess);
  EXPECT_EQ(s.status, Termination::kNumericalTrouble);
  EXPECT_GT(measure_kkt(*p, s.w).primal_inf, 0.1);
  EXPECT_GT(s.primal_inf, 0.1);
}

TEST(Slsqp, IterationLimit) {
  auto p = testing::extended_rosenbrock();
  SolverOptions o;
  o.max_iter = 5;
  const SolveSummary s = solve(*p, o);
  SCOPED_TRACE(s.FullReport());
  EXPECT_EQ(s.status, Termination::kIterationLimit);
  EXPECT_EQ(s.iterations, 5);
  EXPECT_EQ(s.history.size(), 6u);
  EXPECT_GT(s.objective, 1.0);  // far from f* = 0
  // max_iter = 0: the start point back
  o.max_iter = 0;
  const SolveSummary z = solve(*p, o);
  EXPECT_EQ(z.status, Termination::kIterationLimit);
  EXPECT_EQ(z.iterations, 0);
  EXPECT_EQ(z.w, p->w0);
}

TEST(Slsqp, TimeLimitIsHonoured) {
  // NLopt checks its maxtime after each evaluation, on a clock of microsecond resolution: a limit of 1 ns
  // has passed by the first check after a tick, at the latest after the first QP (tens of microseconds
  // for n = 20), so the solve stops before its first full iteration (no clock read here; a positive limit
  // is required).
  auto p = testing::extended_rosenbrock();
  SolverOptions o;
  o.time_limit_s = 1e-9;
  const SolveSummary s = solve(*p, o);
  SCOPED_TRACE(s.FullReport());
  EXPECT_EQ(s.status, Termination::kTimeLimit);
  EXPECT_LE(s.iterations, 1);
  EXPECT_LE(s.evals.f, 3);
  ASSERT_EQ(s.w.size(), p->n);
  EXPECT_GT(s.objective, 1.0);  // far from f* = 0
  EXPECT_EQ(solve(*p).status, Termination::kSuccess);  // the default limit: solved, so the limit was the reason
}

TEST(Slsqp, ThrowingNlpIsNumericalTroubleNotACrash) {
  auto p = testing::hs071();
  int calls = 0;
  const auto f = p->f;
  p->f = [&calls, f](const Vec& x) {
    if (++calls == 4) throw std::runtime_error("model blew up");
    return f(x);
  };
  const SolveSummary s = solve(*p);
  EXPECT_EQ(s.status, Termination::kNumericalTrouble);
  EXPECT_EQ(s.native_status, "NLOPT_FORCED_STOP");
  EXPECT_NE(s.message.find("model blew up"), std::string::npos);
  EXPECT_EQ(s.w.size(), 4);

  auto q = testing::hs071();
  q->jac_c = [](const Vec&) -> Eigen::MatrixXd { throw std::runtime_error("no Jacobian"); };
  const SolveSummary t = solve(*q);
  EXPECT_EQ(t.status, Termination::kNumericalTrouble);
  EXPECT_NE(t.message.find("no Jacobian"), std::string::npos);
}

TEST(Slsqp, NonFiniteTrialPointsAreRejectedByTheLineSearch) {
  // f = NaN far from the start: SLSQP backtracks and still solves HS35
  auto p = testing::hs035();
  const auto f = p->f;
  int nans = 0;
  p->f = [f, &nans](const Vec& x) {
    if (x.norm() <= 1.65) return f(x);
    ++nans;
    return std::nan("");
  };
  p->w0 = Vec::Constant(3, 0.1);
  const SolveSummary s = solve(*p);
  SCOPED_TRACE(s.FullReport());
  EXPECT_GT(nans, 0);
  EXPECT_EQ(s.status, Termination::kSuccess);
  EXPECT_LT(rel(s.objective, p->f_star), 1e-6);
  for (const IterationRecord& r : s.history) EXPECT_TRUE(std::isfinite(r.objective));
}

TEST(Slsqp, BadInputIsAStatus) {
  auto p = testing::hs071();
  SolverOptions o;
  o.tol = -1;
  const SolveSummary t = solve(*p, o);
  EXPECT_EQ(t.status, Termination::kInvalidInput);
  EXPECT_NE(t.message.find("tol"), std::string::npos) << t.message;
  SolverOptions w;
  w.w0 = Vec::Zero(3);
  const SolveSummary s = solve(*p, w);
  EXPECT_EQ(s.status, Termination::kInvalidInput);
  EXPECT_NE(s.message.find("w0"), std::string::npos);
  p->w_l(2) = 6;  // above w_u = 5
  const SolveSummary b = solve(*p);
  EXPECT_EQ(b.status, Termination::kInvalidInput);
  EXPECT_NE(b.message.find("w[2]"), std::string::npos);
}

// NLopt's view of an NLP with every kind of row (an equality, a two-sided row, an upper-only and a lower-only
// row, a free row): the callbacks' values are the scaled rows with their signs, and their dense Jacobians and
// the scaled gradient match finite differences of those values.
TEST(SlsqpCallbacks, RowsSignsAndScaledDerivativesMatchFiniteDifferences) {
  namespace dc = derivative_check;
  const double inf = std::numeric_limits<double>::infinity();
  DenseNlp nlp;
  nlp.label = "every_row";
  nlp.n = 3;
  nlp.m = 5;
  nlp.w_l = Vec::Constant(3, -5);
  nlp.w_u = Vec::Constant(3, 5);
  nlp.g_l = Vec(5), nlp.g_u = Vec(5);
  nlp.g_l << 1.0, -1.0, -inf, 0.5, -inf;
  nlp.g_u << 1.0, 2.0, 3.0, inf, inf;
  nlp.w0 = Vec(3);
  nlp.w0 << 0.3, -0.7, 1.1;
  nlp.f = [](const Vec& x) { return 400 * x(0) * x(0) + std::exp(x(1)) * x(2); };
  nlp.grad_f = [](const Vec& x) {
    Vec g(3);
    g << 800 * x(0), std::exp(x(1)) * x(2), std::exp(x(1));
    return g;
  };
  nlp.c = [](const Vec& x) {
    Vec c(5);
    c << x(0) * x(1) + x(2), 300 * std::sin(x(0)) + x(2) * x(2), x(1) * x(1) * x(2), 0.1 * x(0) - 2 * x(2),
        x.squaredNorm();
    return c;
  };
  nlp.jac_c = [](const Vec& x) {
    Eigen::MatrixXd J(5, 3);
    J << x(1), x(0), 1, 300 * std::cos(x(0)), 0, 2 * x(2), 0, 2 * x(1) * x(2), x(1) * x(1), 0.1, 0, -2, 2 * x(0),
        2 * x(1), 2 * x(2);
    return J;
  };
  CountingNlp counting(nlp);
  slsqp_detail::Problem p;
  p.nlp = &counting;
  p.n = nlp.n, p.m = nlp.m;
  p.w_l = nlp.w_l, p.w_u = nlp.w_u, p.g_l = nlp.g_l, p.g_u = nlp.g_u;
  ASSERT_EQ(p.set_up_rows(), "");
  EXPECT_EQ(p.eq_rows, (std::vector<int>{0}));
  EXPECT_EQ(p.ineq_rows, (std::vector<int>{1, 1, 2, 3}));  // the two-sided row's upper side, then its lower
  EXPECT_EQ(p.ineq_sign, (std::vector<double>{1, -1, 1, -1}));
  p.scale_at(nlp.w0.data());
  // Ipopt's rule, min(1, 100 / max |gradient|): |grad f| = 240 and row 1's 287 at the start are scaled down
  EXPECT_NEAR(p.sf, 100.0 / 240.0, 1e-12);
  EXPECT_NEAR(p.sc(1), 100.0 / (300 * std::cos(0.3)), 1e-12);
  EXPECT_EQ(p.sc(0), 1.0);
  const Stopwatch clock;
  p.clock = &clock;
  p.max_iter = 100;

  const unsigned n = 3, meq = 1, mineq = 4;
  auto eq = [&](const Vec& x) {
    Vec r(meq);
    slsqp_detail::equality_cb(meq, r.data(), n, x.data(), nullptr, &p);
    return r;
  };
  auto ineq = [&](const Vec& x) {
    Vec r(mineq);
    slsqp_detail::inequality_cb(mineq, r.data(), n, x.data(), nullptr, &p);
    return r;
  };
  auto obj = [&](const Vec& x) { return Vec::Constant(1, slsqp_detail::objective_cb(n, x.data(), nullptr, &p)); };
  auto all = [](int, int) { return true; };
  for (const Vec& x : {Vec(nlp.w0), Vec(Vec::LinSpaced(3, -0.4, 0.9))}) {
    SCOPED_TRACE(x.transpose());
    // the values: scaled rows, upper sides c - g_u, lower sides g_l - c
    const Vec c = nlp.c(x);
    EXPECT_NEAR(eq(x)(0), p.sc(0) * (c(0) - 1.0), 1e-14);
    const Vec r = ineq(x);
    EXPECT_NEAR(r(0), p.sc(1) * (c(1) - 2.0), 1e-13);
    EXPECT_NEAR(r(1), p.sc(1) * (-1.0 - c(1)), 1e-13);
    EXPECT_NEAR(r(2), p.sc(2) * (c(2) - 3.0), 1e-13);
    EXPECT_NEAR(r(3), p.sc(3) * (0.5 - c(3)), 1e-13);
    EXPECT_NEAR(obj(x)(0), p.sf * nlp.f(x), 1e-13);
    // the derivatives, in NLopt's row-major layout
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Je(meq, n), Ji(mineq, n);
    Vec re(meq), ri(mineq), g(n);
    slsqp_detail::equality_cb(meq, re.data(), n, x.data(), Je.data(), &p);
    slsqp_detail::inequality_cb(mineq, ri.data(), n, x.data(), Ji.data(), &p);
    slsqp_detail::objective_cb(n, x.data(), g.data(), &p);
    const dc::Report rep = dc::check_dense(eq, x, Je, all), rin = dc::check_dense(ineq, x, Ji, all),
                     rg = dc::check_dense(obj, x, g.transpose(), all);
    EXPECT_LT(rep.worst, 1e-8) << rep.describe();
    EXPECT_LT(rin.worst, 1e-8) << rin.describe();
    EXPECT_LT(rg.worst, 1e-8) << rg.describe();
    EXPECT_EQ(rin.checked, 12);
  }
  EXPECT_EQ(p.forced, slsqp_detail::ForcedReason::kNone) << p.error;
}

// The settings report names what the backend sets against NLopt's defaults, with the values it passes.
TEST(SlsqpSettings, NameWhatTheBackendSetsAgainstNloptsDefaults) {
  SolverOptions o;
  o.tol = 1e-6;
  const std::vector<OptionSetting> s = create_solver("slsqp")->non_default_settings(o);
  auto value = [&](const std::string& name) {
    for (const OptionSetting& x : s)
      if (x.name == name) return x.value + " | " + x.default_value + " | " + x.set_by;
    return std::string("missing");
  };
  EXPECT_EQ(value("xtol_rel = xtol_abs"), "1e-07 | 0 (off) | throwbench");  // xtol_factor 0.1 x tol
  EXPECT_EQ(value("ftol_rel = ftol_abs"), "1e-15 | 0 (off) | throwbench");
  EXPECT_EQ(value("constraint tolerance (unscaled; each row's is it times the row's scale)"), "1e-06 | 0 | throwbench");
  EXPECT_EQ(value("restarts (fresh BFGS) short of the KKT tolerance"), "5 | none | throwbench");
  o.backend = {{"max_restarts", "2"}};
  const std::vector<OptionSetting> u = create_solver("slsqp")->non_default_settings(o);
  EXPECT_TRUE(std::any_of(u.begin(), u.end(), [](const OptionSetting& x) {
    return x.name == "max_restarts" && x.value == "2" && x.set_by == "user";
  }));
}

}  // namespace test_slsqp
}  // namespace tb
