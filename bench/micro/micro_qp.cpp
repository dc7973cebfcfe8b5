// throwbench-micro: one QP of the custom SQP (backends/sqp/sqp_qp.hpp): the elastic QP of its first iteration
// on paper-a2 ((26), RK4, exact Hessian at the start point), solved by the primal-dual interior-point
// method; the symbolic analysis is done once, outside the timing, as the SQP does once per NLP.
// Argument: 0 the sparse LDL^T of the Newton matrix, 1 the Riccati recursion over the stage view.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "backends/sqp/sqp_qp.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace {
using namespace tb;

void BM_SqpQp_paper_a2(benchmark::State& st) {
  Rk4Integrator integrator;
  MultipleShootingNlp nlp(make_ocp_26(load_scenario("paper-a2")), integrator);
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  Eigen::VectorXd w(n), w_l(n), w_u(n), g_l(m), g_u(m);
  nlp.bounds(w_l, w_u, g_l, g_u);
  nlp.initial_point(w);
  std::vector<char> fixed(n), free_row(m);
  for (int i = 0; i < n; ++i) fixed[i] = w_l(i) == w_u(i);
  for (int j = 0; j < m; ++j) free_row[j] = !std::isfinite(g_l(j)) && !std::isfinite(g_u(j));
  const Sparsity& hp = nlp.hessian_sparsity();
  const Sparsity& jp = nlp.jacobian_sparsity();
  Eigen::VectorXd hv(hp.nnz()), jv(jp.nnz()), lambda = Eigen::VectorXd::Zero(m);
  sqp::QpData qp;
  qp.n = n;
  qp.m = m;
  qp.h_pattern = &hp;
  qp.a_pattern = &jp;
  qp.var_fixed = fixed;
  qp.row_free = free_row;
  qp.g.resize(n);
  qp.c.resize(m);
  nlp.gradient(w, qp.g);
  nlp.constraints(w, qp.c);
  nlp.jacobian_values(w, jv);
  nlp.hessian_values(w, 1.0, lambda, hv);
  qp.h_values = hv.data();
  qp.a_values = jv.data();
  qp.r_l = g_l;
  qp.r_u = g_u;
  qp.d_l = w_l - w;
  qp.d_u = w_u - w;

  sqp::InteriorPointQp solver;
  sqp::QpOptions options;
  const bool riccati = st.range(0) == 1;
  solver.analyze(n, m, hp, jp, fixed, free_row, sqp::KktOrdering::kDualFirst, options,
                 riccati ? sqp::QpLinearSolver::kRiccati : sqp::QpLinearSolver::kLdl, nlp.stage_layout());
  sqp::QpResult r;
  for (auto _ : st) {
    double delta_last = 0;
    r = solver.solve(qp, &delta_last, std::chrono::steady_clock::now() + std::chrono::seconds(60));
    benchmark::DoNotOptimize(r.d.data());
  }
  st.counters["ip_iterations"] = r.iterations;
  st.counters["n"] = n;
  st.counters["m"] = m;
  st.counters["factorizations"] = benchmark::Counter(static_cast<double>(solver.kkt().factorizations()),
                                                      benchmark::Counter::kAvgIterations);
  st.SetLabel(sqp::to_string(r.status) + ", " + solver.kkt().describe());
}
BENCHMARK(BM_SqpQp_paper_a2)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
