// The interior-point QP of the sqp backend with either linear solver (backends/sqp/sqp_qp.hpp): the Riccati
// recursion over the stage view and the sparse LDL factor the same Newton matrices, so the QP's solution is
// the same up to the QP's tolerance: on paper-a2's first QP (whose linearization the QP meets only with its
// elastic variables) and on a long horizon.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "backends/sqp/sqp_qp.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace {
using namespace tb;
using Eigen::VectorXd;

// The first QP of the SQP on a transcription: exact Hessian at the start point, zero multipliers.
struct FirstQp {
  explicit FirstQp(const Scenario& sc) : nlp(make_ocp_26(sc), rk4) {
    const int n = nlp.num_variables(), m = nlp.num_constraints();
    w.resize(n);
    VectorXd w_l(n), w_u(n), g_l(m), g_u(m);
    nlp.bounds(w_l, w_u, g_l, g_u);
    nlp.initial_point(w);
    std::vector<char> fixed(n), free_row(m);
    for (int i = 0; i < n; ++i) fixed[i] = w_l(i) == w_u(i);
    for (int j = 0; j < m; ++j) free_row[j] = !std::isfinite(g_l(j)) && !std::isfinite(g_u(j));
    hv.resize(nlp.hessian_sparsity().nnz());
    jv.resize(nlp.jacobian_sparsity().nnz());
    qp.n = n;
    qp.m = m;
    qp.h_pattern = &nlp.hessian_sparsity();
    qp.a_pattern = &nlp.jacobian_sparsity();
    qp.var_fixed = fixed;
    qp.row_free = free_row;
    qp.g.resize(n);
    qp.c.resize(m);
    nlp.gradient(w, qp.g);
    nlp.constraints(w, qp.c);
    nlp.jacobian_values(w, jv);
    nlp.hessian_values(w, 1.0, VectorXd::Zero(m), hv);
    qp.h_values = hv.data();
    qp.a_values = jv.data();
    qp.r_l = g_l;
    qp.r_u = g_u;
    qp.d_l = w_l - w;
    qp.d_u = w_u - w;
  }
  sqp::QpResult solve(sqp::QpLinearSolver ls, std::string* which = nullptr) {
    sqp::InteriorPointQp solver;
    sqp::QpOptions options;
    solver.analyze(qp.n, qp.m, *qp.h_pattern, *qp.a_pattern, qp.var_fixed, qp.row_free, sqp::KktOrdering::kDualFirst,
                   options, ls, nlp.stage_layout());
    double delta_last = 0;
    sqp::QpResult r = solver.solve(qp, &delta_last, std::chrono::steady_clock::now() + std::chrono::seconds(60));
    if (which) *which = solver.kkt().describe();
    return r;
  }
  Rk4Integrator rk4;
  MultipleShootingNlp nlp;
  VectorXd w, hv, jv;
  sqp::QpData qp;
};

double rel_diff(const VectorXd& a, const VectorXd& b) { return (a - b).lpNorm<Eigen::Infinity>() / std::max(1.0, b.lpNorm<Eigen::Infinity>()); }

// Both QPs converge, with the linear solver each was asked for, to the same step and multipliers.
void expect_same_qp_solution(FirstQp& f, double tol_d, double tol_y, double tol_f) {
  std::string wr, wl;
  const sqp::QpResult r = f.solve(sqp::QpLinearSolver::kRiccati, &wr);
  const sqp::QpResult l = f.solve(sqp::QpLinearSolver::kLdl, &wl);
  ASSERT_EQ(r.status, sqp::QpStatus::kOptimal) << r.message;
  ASSERT_EQ(l.status, sqp::QpStatus::kOptimal) << l.message;
  EXPECT_NE(wr.find("Riccati"), std::string::npos) << wr;
  EXPECT_NE(wl.find("LDL"), std::string::npos) << wl;
  EXPECT_EQ(r.delta, l.delta);
  EXPECT_LE(rel_diff(r.d, l.d), tol_d);
  EXPECT_LE(rel_diff(r.y, l.y), tol_y);
  EXPECT_EQ(r.iterations, l.iterations);
  EXPECT_LE(std::abs(r.qp_objective - l.qp_objective), tol_f * std::max(1.0, std::abs(l.qp_objective)));
  EXPECT_NEAR(r.elastic_l1, l.elastic_l1, 1e-9 * std::max(1.0, l.elastic_l1));
}

// paper-a2's first QP: its linearization at the start point cannot be met (the elastic variables carry an l1
// violation of 2.4), so this covers the elastic QP too. Measured: 19 iterations each way, the steps equal to
// 2e-13 of their largest entry, the multipliers to 8e-12.
TEST(SqpRiccatiQp, PaperA2FirstQpElasticAndTheSameEitherWay) {
  FirstQp f(load_scenario("paper-a2"));
  const sqp::QpResult l = f.solve(sqp::QpLinearSolver::kLdl);
  EXPECT_GT(l.elastic_l1, 1.0);
  expect_same_qp_solution(f, 1e-9, 1e-7, 1e-9);
}

// A horizon of 720 intervals (delta = 3.125 ms on paper-a2's 2.25 s), 8 times the stages. Both take 27
// iterations to the QP's tolerance; the objective agrees to 2e-10 relative, the step to 2e-6 and the
// multipliers to 3e-4 of their largest: at this horizon the QP's solution is ill-conditioned (neighbouring
// knots' rows nearly dependent), so iterates that meet the same tolerance differ by more than at N = 90.
TEST(SqpRiccatiQp, LongHorizonSameSolutionEitherWay) {
  Scenario sc = load_scenario("paper-a2");
  sc.delta = 0.003125;
  FirstQp f(sc);
  ASSERT_EQ(f.qp.n, 9 * 720 + 6);
  expect_same_qp_solution(f, 1e-5, 1e-3, 1e-9);
}

}  // namespace
