// throwbench-micro: full paper-a2 solves ((26), RK4, tol 1e-6, cold start) per backend. Seconds each:
// one iteration per repetition (use --benchmark_repetitions=K); exclude with --benchmark_filter=-Solve.
#include <benchmark/benchmark.h>

#include "bench/lib/pipeline.hpp"
#include "problem/ocp/scenario.hpp"

namespace {
using namespace tb;

void BM_Solve_paper_a2(benchmark::State& st, const char* backend) {
  const Scenario s = load_scenario("paper-a2");
  RunConfig cfg;
  cfg.backend = backend;
  cfg.integrator = "rk4";
  cfg.solver.tol = 1e-6;
  cfg.solver.time_limit_s = 300;  // dense SLSQP is slow on 816 variables: bounded
  PipelineResult r;
  for (auto _ : st) {
    r = run_pipeline(s, cfg);
    benchmark::DoNotOptimize(r.status);
  }
  if (!r.nlps.empty()) {
    st.counters["iterations"] = r.nlps.front().summary.iterations;
    st.counters["objective"] = r.nlps.front().summary.objective;
    st.counters["verified_dual_inf"] = r.nlps.front().verified.dual_inf;
  }
  st.SetLabel(to_string(r.status));
}
BENCHMARK_CAPTURE(BM_Solve_paper_a2, ipopt, "ipopt")->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Solve_paper_a2, sqp, "sqp")->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Solve_paper_a2, slsqp, "slsqp")->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
