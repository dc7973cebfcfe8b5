// The sqp backend's infeasibility verdict on small NLPs: inconsistent constraints end in `infeasible` at
// the stationary point of their l1 violation, and a feasible problem whose linearization starts out
// inconsistent is solved, not called infeasible.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "backends/factory/factory.hpp"
#include "backends/sqp/sqp_qp.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "tests/backends/classic_problems.hpp"
#include "tests/backends/nlp_derivative_check.hpp"

namespace tb {
namespace test_sqp_infeasibility {

using testing::DenseNlp;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// The QP iterations the history holds (each record: those since the previous one) and those the summary's
// message counts over every QP the solve took ("qp iterations N"; -1 if it has none).
long history_qp_iterations(const SolveSummary& s) {
  long k = 0;
  for (const IterationRecord& r : s.history) k += r.qp_iterations;
  return k;
}
long message_count(const SolveSummary& s, const std::string& what) {
  const auto at = s.message.find(what + " ");
  return at == std::string::npos ? -1 : std::stol(s.message.substr(at + what.size() + 1));
}

SolveSummary run_sqp(Nlp& nlp) {
  SolverOptions o;
  o.time_limit_s = 30;
  return create_solver("sqp")->solve(nlp, o);
}

/// min x^2 s.t. x^2 + 1 = 0, x in [-10, 10], from x = 0.7 (Newton on x^2 + 1 alone is chaotic): the violation x^2 + 1 is smallest (1) at x = 0.
std::unique_ptr<DenseNlp> square_plus_one() {
  auto p = std::make_unique<DenseNlp>();
  p->label = "square_plus_one";
  p->n = 1;
  p->m = 1;
  p->w_l = Vec::Constant(1, -10);
  p->w_u = Vec::Constant(1, 10);
  p->g_l = Vec::Zero(1);
  p->g_u = Vec::Zero(1);
  p->w0 = Vec::Constant(1, 0.7);
  p->f = [](const Vec& x) { return x(0) * x(0); };
  p->grad_f = [](const Vec& x) { return Vec(2 * x); };
  p->c = [](const Vec& x) { return Vec::Constant(1, x(0) * x(0) + 1); };
  p->jac_c = [](const Vec& x) { return Mat::Constant(1, 1, 2 * x(0)); };
  p->hess_lag = [](const Vec&, double s, const Vec& l) { return Mat::Constant(1, 1, 2 * s + 2 * l(0)); };
  p->f_star = std::nan("");
  return p;
}

/// Two unit circles x^2 + y^2 = 1 and (x - a)^2 + y^2 = 1 as equalities, min x^2 + y^2 + (y - 1)^2 / 10,
/// from (x0, y0), (x, y) in [-10, 10]^2. a = 3: disjoint; the l1 violation 2 x^2 - 6 x + 7 + 4 y^2 (near the
/// segment between the circles) is smallest, 2.5, at (1.5, 0), each row violated by 1.25.
/// a = 1.9: they meet at (0.95, +-0.3122); from y0 = 1e-3 the first linearization asks dy = 49 (out of the
/// bounds: inconsistent), since y = 0 is a stationary point (a maximum along y) of the violation.
std::unique_ptr<DenseNlp> two_circles(double a, double x0, double y0) {
  auto p = std::make_unique<DenseNlp>();
  p->label = "two_circles";
  p->n = 2;
  p->m = 2;
  p->w_l = Vec::Constant(2, -10);
  p->w_u = Vec::Constant(2, 10);
  p->g_l = Vec::Zero(2);
  p->g_u = Vec::Zero(2);
  p->w0 = Vec(2);
  p->w0 << x0, y0;
  p->f = [](const Vec& x) { return x.squaredNorm() + 0.1 * (x(1) - 1) * (x(1) - 1); };
  p->grad_f = [](const Vec& x) {
    Vec g = 2 * x;
    g(1) += 0.2 * (x(1) - 1);
    return g;
  };
  p->c = [a](const Vec& x) {
    Vec c(2);
    c << x.squaredNorm() - 1, (x(0) - a) * (x(0) - a) + x(1) * x(1) - 1;
    return c;
  };
  p->jac_c = [a](const Vec& x) {
    Mat J(2, 2);
    J << 2 * x(0), 2 * x(1), 2 * (x(0) - a), 2 * x(1);
    return J;
  };
  p->hess_lag = [](const Vec&, double s, const Vec& l) {
    Mat H = (2 * s + 2 * l(0) + 2 * l(1)) * Mat::Identity(2, 2);
    H(1, 1) += 0.2 * s;
    return H;
  };
  p->f_star = std::nan("");
  return p;
}

// The fixtures' hand-written derivatives against finite differences of their values.
TEST(SqpInfeasibility, FixtureDerivativesMatchFiniteDifferences) {
  std::vector<std::unique_ptr<DenseNlp>> fixtures;
  fixtures.push_back(square_plus_one());
  fixtures.push_back(two_circles(3.0, 0.5, 0.5));
  fixtures.push_back(two_circles(1.9, 1.0, 1e-3));
  for (const auto& p : fixtures) {
    testing::expect_nlp_derivatives(*p, p->w0, 1);
    testing::expect_nlp_derivatives(*p, testing::near_start(*p, 2), 2);
  }
}

TEST(SqpInfeasibility, SquarePlusOneIsInfeasibleAtItsStationaryPoint) {
  auto p = square_plus_one();
  const SolveSummary s = run_sqp(*p);
  ASSERT_EQ(s.status, Termination::kInfeasible) << s.BriefReport() << "\n" << s.message;
  EXPECT_EQ(s.native_status, "infeasible_stationary");
  ASSERT_EQ(s.w.size(), 1);
  // the restoration's proximal steps approach x = 0 slowly (theta = 1 + x^2 is flat there); the stall
  // ends it within 0.1 % of the smallest violation
  EXPECT_LT(std::abs(s.w(0)), 0.05) << "the violation's minimizer x = 0";
  EXPECT_NEAR(s.primal_inf, 1.0, 2.5e-3);
  EXPECT_NE(s.message.find("restoration"), std::string::npos) << s.message;
  EXPECT_LT(s.iterations, 30);
  // the QPs of the iteration that ended the solve (no new iterate) are in the last record
  EXPECT_EQ(history_qp_iterations(s), message_count(s, "qp iterations")) << s.message;
  std::printf("%s: %s\n  %s\n", p->label.c_str(), s.BriefReport().c_str(), s.message.c_str());
}

TEST(SqpInfeasibility, DisjointCirclesAreInfeasibleBetweenThem) {
  auto p = two_circles(3.0, 0.3, 2.0);
  const SolveSummary s = run_sqp(*p);
  ASSERT_EQ(s.status, Termination::kInfeasible) << s.BriefReport() << "\n" << s.message;
  ASSERT_EQ(s.w.size(), 2);
  EXPECT_NEAR(s.w(0), 1.5, 1e-3) << s.message;
  EXPECT_NEAR(s.w(1), 0.0, 1e-3);
  EXPECT_NEAR(s.primal_inf, 1.25, 1e-3) << "each circle's row is violated by 1.25 at (1.5, 0)";
  EXPECT_NE(s.message.find("restoration"), std::string::npos) << s.message;
  EXPECT_LT(s.iterations, 30);
  // the QPs of the iteration that ended the solve (no new iterate) are in the last record
  EXPECT_EQ(history_qp_iterations(s), message_count(s, "qp iterations")) << s.message;
  std::printf("%s: %s\n  %s\n", p->label.c_str(), s.BriefReport().c_str(), s.message.c_str());
}

TEST(SqpInfeasibility, MeetingCirclesFromAnInconsistentStartAreSolved) {
  auto p = two_circles(1.9, 0.95, 1e-3);
  const SolveSummary s = run_sqp(*p);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.BriefReport() << "\n" << s.message;
  ASSERT_EQ(s.w.size(), 2);
  EXPECT_NEAR(s.w(0), 0.95, 1e-6);
  EXPECT_NEAR(s.w(1), std::sqrt(1 - 0.95 * 0.95), 1e-6) << "the upper intersection (the objective pulls to y = 1)";
  EXPECT_LE(s.primal_inf, 1e-8);
  // The first step was steered (a feasibility QP and re-solves at a higher weight beside the step's QP):
  // the history counts their iterations too, so that it sums to every QP iteration of the solve.
  EXPECT_GE(message_count(s, "steering"), 1) << s.message;
  EXPECT_EQ(history_qp_iterations(s), message_count(s, "qp iterations")) << s.message;
}

// SqpOptions::on_qp sees every QP the SQP solves (the steered step's feasibility QP and re-solves too), and each
// QP it saw, solved again from what it was given, takes the iterations the SQP's solve took: what the QP corpus
// of bench/micro (micro_qp_corpus.cpp) relies on.
TEST(SqpInfeasibility, EveryQpIsObservedAndSolvesAgainAsItDid) {
  struct Recorded {
    sqp::QpData qp;
    std::vector<double> h, a;
    double delta_last;
    bool alternate_start;
  };
  std::vector<Recorded> seen;
  SqpOptions o;
  o.on_qp = [&](const sqp::QpData& qp, double delta_last, bool alternate_start) {
    seen.push_back({qp, std::vector<double>(qp.h_values, qp.h_values + qp.h_pattern->nnz()),
                    std::vector<double>(qp.a_values, qp.a_values + qp.a_pattern->nnz()), delta_last, alternate_start});
  };
  auto p = two_circles(1.9, 0.95, 1e-3);
  SolverOptions so;
  so.time_limit_s = 30;
  const SolveSummary s = make_sqp_solver(o)->solve(*p, so);
  ASSERT_EQ(s.status, Termination::kSuccess) << s.message;
  ASSERT_GE(message_count(s, "steering"), 1) << s.message;
  EXPECT_EQ(static_cast<long>(seen.size()), message_count(s, "qps") + message_count(s, "qp retries")) << s.message;
  // QpData's pointers are valid during the call only: the patterns are the NLP's (exact Hessian), the values the copies
  sqp::InteriorPointQp qp_solver;
  const sqp::QpData& q0 = seen.front().qp;
  qp_solver.analyze(q0.n, q0.m, p->hessian_sparsity(), p->jacobian_sparsity(), q0.var_fixed, q0.row_free, o.ordering,
                    o.qp, o.qp_linear_solver, p->stage_layout());
  long iterations = 0;
  for (Recorded& r : seen) {
    r.qp.h_pattern = &p->hessian_sparsity();
    r.qp.a_pattern = &p->jacobian_sparsity();
    r.qp.h_values = r.h.data();
    r.qp.a_values = r.a.data();
    double delta_last = r.delta_last;
    iterations += qp_solver.solve(r.qp, &delta_last, std::chrono::steady_clock::now() + std::chrono::seconds(30),
                                  r.alternate_start).iterations;
  }
  EXPECT_EQ(iterations, message_count(s, "qp iterations")) << s.message;
}

}  // namespace test_sqp_infeasibility
}  // namespace tb
