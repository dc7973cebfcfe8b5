// throwbench-micro: the transcribed NLP of paper-a2 ((26), RK4, 816 variables): f, grad f, c, J and the
// Lagrangian Hessian, each at a point where every interval has to be integrated afresh. Each derivative twice:
// /tape (the default: RK4 and balance rows on the model's tapes) and /ad (the reference: forward AD), so one
// run's ratio is the speed-up.
#include <benchmark/benchmark.h>

#include <memory>

#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace {
using namespace tb;

// The NLP and a point away from the start guess (moving knots, non-zero inputs), built once.
struct PaperA2 {
  Rk4Integrator integrator;
  std::unique_ptr<MultipleShootingNlp> nlp;
  Eigen::VectorXd w, lambda, w_l, w_u;
  explicit PaperA2(bool reference) : integrator(1, reference ? Rk4Derivatives::forward_ad : Rk4Derivatives::tape) {
    const Scenario s = load_scenario("paper-a2");
    nlp = std::make_unique<MultipleShootingNlp>(make_ocp_26(s), integrator);
    nlp->set_reference_derivatives(reference);
    const int n = nlp->num_variables(), m = nlp->num_constraints();
    w.resize(n);
    nlp->initial_point(w);
    Eigen::VectorXd g_l(m), g_u(m);
    w_l.resize(n);
    w_u.resize(n);
    nlp->bounds(w_l, w_u, g_l, g_u);
    for (int i = 0; i < n; ++i) w(i) += 0.01 * std::sin(0.7 * i);  // a generic point
    w = w.cwiseMax(w_l).cwiseMin(w_u);
    lambda = Eigen::VectorXd::LinSpaced(m, -1.0, 1.0);
  }
};

PaperA2& problem(bool reference = false) {
  static PaperA2 tape(false), ad(true);
  return reference ? ad : tape;
}

void BM_Nlp_objective(benchmark::State& st) {
  PaperA2& p = problem();
  for (auto _ : st) benchmark::DoNotOptimize(p.nlp->objective(p.w));
  st.counters["n"] = p.nlp->num_variables();
}
BENCHMARK(BM_Nlp_objective);

void BM_Nlp_gradient(benchmark::State& st) {
  PaperA2& p = problem();
  Eigen::VectorXd g(p.nlp->num_variables());
  for (auto _ : st) {
    p.nlp->gradient(p.w, g);
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_Nlp_gradient);

// c(w): every interval integrated (the per-interval cache is cleared first).
void BM_Nlp_constraints(benchmark::State& st) {
  PaperA2& p = problem();
  Eigen::VectorXd c(p.nlp->num_constraints());
  for (auto _ : st) {
    p.nlp->invalidate_cache();
    p.nlp->constraints(p.w, c);
    benchmark::DoNotOptimize(c.data());
  }
  st.counters["m"] = p.nlp->num_constraints();
}
BENCHMARK(BM_Nlp_constraints)->Unit(benchmark::kMicrosecond);

// J(w) with the sensitivities of every interval (cache cleared first).
void BM_Nlp_jacobian(benchmark::State& st, bool reference) {
  PaperA2& p = problem(reference);
  Eigen::VectorXd v(p.nlp->jacobian_sparsity().nnz());
  for (auto _ : st) {
    p.nlp->invalidate_cache();
    p.nlp->jacobian_values(p.w, v);
    benchmark::DoNotOptimize(v.data());
  }
  st.counters["nnz"] = p.nlp->jacobian_sparsity().nnz();
}
BENCHMARK_CAPTURE(BM_Nlp_jacobian, tape, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Nlp_jacobian, ad, true)->Unit(benchmark::kMicrosecond);

// c and J at the same point, as a solver asks for them: the intervals are integrated once.
void BM_Nlp_constraints_and_jacobian(benchmark::State& st, bool reference) {
  PaperA2& p = problem(reference);
  Eigen::VectorXd c(p.nlp->num_constraints()), v(p.nlp->jacobian_sparsity().nnz());
  for (auto _ : st) {
    p.nlp->invalidate_cache();
    p.nlp->constraints(p.w, c);
    p.nlp->jacobian_values(p.w, v);
    benchmark::DoNotOptimize(v.data());
  }
}
BENCHMARK_CAPTURE(BM_Nlp_constraints_and_jacobian, tape, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Nlp_constraints_and_jacobian, ad, true)->Unit(benchmark::kMicrosecond);

// The Lagrangian Hessian (second derivatives of every interval's RK4 step and balance rows).
void BM_Nlp_hessian(benchmark::State& st, bool reference) {
  PaperA2& p = problem(reference);
  Eigen::VectorXd v(p.nlp->hessian_sparsity().nnz());
  for (auto _ : st) {
    p.nlp->invalidate_cache();
    p.nlp->hessian_values(p.w, 1.0, p.lambda, v);
    benchmark::DoNotOptimize(v.data());
  }
  st.counters["nnz"] = p.nlp->hessian_sparsity().nnz();
}
BENCHMARK_CAPTURE(BM_Nlp_hessian, tape, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Nlp_hessian, ad, true)->Unit(benchmark::kMicrosecond);

}  // namespace
