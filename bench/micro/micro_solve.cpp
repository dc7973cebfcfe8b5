// throwbench-micro: paper-a2 ((26), RK4, tol 1e-6) solved by one backend, the solve alone: the NLP, its start
// point and the warm start are set up as run_pipeline sets them up (prepare_first_solve), outside the timing,
// and the returned point is verified (the verified rule) after it; only Solver::solve is timed, the call
// whose time `throwbench solve` reports as cpu_s. Process CPU time; one solve per repetition
// (--benchmark_repetitions=K, --benchmark_enable_random_interleaving=true). README "Micro benchmarks".
//   BM_Solve_paper_a2/<row>/<cold|warm>: the rows of issue 13's table (sqp_riccati, sqp_ldl: the SQP with
//     qp_linear_solver riccati / ldl; ipopt: exact Hessian; ipopt_lm: hessian_approximation limited-memory),
//     cold from the transcription's start point, warm from the same backend's solution at goal 12.9 m (primal
//     and multipliers, warm_start_from with the suite's warm_goal_offset -0.1), untimed and computed once;
//     BM_Solve_paper_a2/slsqp/cold (dense, about a minute or more).
//   BM_SolveScaling_paper_a2/<sqp_riccati|sqp_ldl>/N: cold, delta = 0.05, 0.025, 0.0125, 0.00625 s
//     (N = 45, 90, 180, 360 intervals); scripts/solve_table.sh runs both and fits the slope of the time per
//     SQP iteration in N (scripts/solve_table.py).
// Counters: iterations (NLP), qp_iterations (summed over the SQP's history, every QP since the previous record;
// 0 for the others), qp_iterations_all (the SQP's: every QP it solved, from its summary's message), solve_cpu_s
// (the summary's cpu_s), eval_frac / linalg_frac / rest_frac (t_eval_s, t_linalg_s and the rest as
// fractions of the solve's wall_s: both clocks are the steady clock's), cpu_wall (cpu_s / wall_s: the split
// holds where it is near 1, the CPU not shared), cpu_per_iter_s, N, objective,
// verified (1 when nlp_solved's rule holds at the returned point) and minor_faults (the process's minor page
// faults during the solve: first touches of memory, which cost about 8 µs each on the development machine and
// make a fresh process's solve slower than a later one; docs/decisions.md, "A page fault costs 8 µs here").
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_pipeline.hpp"
#include "problem/ocp/scenario.hpp"

namespace {
using namespace tb;

constexpr double kWarmGoalOffset = -0.1;  // the suite's default warm_goal_offset: 13.0 m from 12.9 m

// A row of the table: backend, Hessian and the SQP's linear solver; the scenario's discretization, as `solve`
// and the suite take it.
RunConfig row_config(const std::string& row, const Scenario& s) {
  RunConfig c;
  c.integrator = "rk4";
  c.integrator_options = s.integrator_options;
  c.solver.tol = 1e-6;
  c.solver.time_limit_s = 300;  // dense SLSQP is slow on 816 variables: bounded
  if (row == "sqp_riccati" || row == "sqp_ldl") {
    c.backend = "sqp";
    c.solver.backend["qp_linear_solver"] = row == "sqp_riccati" ? "riccati" : "ldl";
  } else if (row == "ipopt" || row == "ipopt_lm") {
    c.backend = "ipopt";
    if (row == "ipopt_lm") c.solver.hessian = HessianMode::kQuasiNewton;
  } else if (row == "slsqp") {
    c.backend = "slsqp";
  } else {
    throw std::invalid_argument("micro_solve: unknown row " + row);
  }
  return c;
}

// The warm source of a row: solved once per process (repetitions and interleaving call the benchmark again).
const suite::WarmStart& warm_source(const std::string& row, const Scenario& s, const RunConfig& c) {
  static std::map<std::string, suite::WarmStart> sources;
  auto it = sources.find(row);
  if (it == sources.end()) it = sources.emplace(row, suite::warm_start_from(s, c, kWarmGoalOffset)).first;
  return it->second;
}

long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Times the solves of `s` with `c` and sets the counters.
void time_solves(benchmark::State& st, const Scenario& s, const RunConfig& c) {
  FirstSolve f;
  SolveSummary sum;
  long faults = 0;
  for (auto _ : st) {
    st.PauseTiming();
    f.nlp.reset();  // before the integrator it refers to
    f = prepare_first_solve(s, c);
    const long faults0 = minor_faults();
    st.ResumeTiming();
    sum = f.solver->solve(*f.nlp, f.options);  // a virtual call with effects: nothing to keep from the optimizer
    faults = minor_faults() - faults0;
  }
  const KktMeasure k = measure_kkt(*f.nlp, sum.w, nullptr, verification_options(c.solver.tol));
  const bool verified = verified_success(k.primal_inf, k.dual_inf, sum.objective, c.solver.tol);
  long qp_iterations = 0;
  for (const IterationRecord& h : sum.history) qp_iterations += h.qp_iterations;
  const double wall = sum.wall_s > 0 ? sum.wall_s : 1;
  st.counters["iterations"] = sum.iterations;
  st.counters["qp_iterations"] = static_cast<double>(qp_iterations);
  // The SQP's own total over every QP it solved, from its summary's "qp iterations N": the history's sum,
  // counted apart (a check of it).
  const std::size_t at = sum.message.find("qp iterations ");
  if (at != std::string::npos) st.counters["qp_iterations_all"] = std::atof(sum.message.c_str() + at + 14);
  st.counters["solve_cpu_s"] = sum.cpu_s;
  st.counters["cpu_per_iter_s"] = sum.iterations > 0 ? sum.cpu_s / sum.iterations : 0;
  st.counters["eval_frac"] = sum.t_eval_s / wall;
  st.counters["linalg_frac"] = sum.t_linalg_s / wall;
  st.counters["rest_frac"] = 1 - (sum.t_eval_s + sum.t_linalg_s) / wall;
  st.counters["cpu_wall"] = sum.cpu_s / wall;  // well below 1: the process waited, and the split is blurred
  st.counters["N"] = f.scenario.N_t() + f.scenario.N_s();
  st.counters["objective"] = sum.objective;
  st.counters["verified"] = verified ? 1 : 0;
  st.counters["minor_faults"] = static_cast<double>(faults);
  // the solver's own status, then the project's verdict on the returned point (README "Verdicts")
  std::string label = "solver says " + to_string(sum.status) + (verified ? ", nlp_solved" : ", NOT nlp_solved");
  if (c.backend == "sqp")  // which Newton solver the QP used (the LDL where the NLP offers no stage view)
    label += sum.message.find("Riccati") != std::string::npos ? ", riccati" : ", ldl";
  st.SetLabel(label);
}

void BM_Solve_paper_a2(benchmark::State& st, const char* row, bool warm) {
  const Scenario s = load_scenario("paper-a2");
  RunConfig c = row_config(row, s);
  if (warm) {
    const suite::WarmStart& w = warm_source(row, s, c);
    if (!w.nlp_solved) {
      st.SkipWithError("the warm source (goal 12.9 m) is not nlp_solved");
      return;
    }
    c.warm_start = w.solutions;
  }
  time_solves(st, s, c);
}

void BM_SolveScaling_paper_a2(benchmark::State& st, const char* row) {
  Scenario s = load_scenario("paper-a2");
  // N = (T_t + T_s) / delta: the sweep of bench/matrices/scaling.toml.
  const std::map<long, double> delta_of_n = {{45, 0.05}, {90, 0.025}, {180, 0.0125}, {360, 0.00625}};
  set_discretization(s, "delta", delta_of_n.at(st.range(0)), "BM_SolveScaling_paper_a2");
  const RunConfig c = row_config(row, s);
  time_solves(st, s, c);
}

#define TB_SOLVE(row, warm, name)                                         \
  BENCHMARK_CAPTURE(BM_Solve_paper_a2, name, row, warm)                   \
      ->Unit(benchmark::kMillisecond)                                     \
      ->Iterations(1)                                                     \
      ->MeasureProcessCPUTime()
TB_SOLVE("sqp_riccati", false, sqp_riccati/cold);
TB_SOLVE("sqp_riccati", true, sqp_riccati/warm);
TB_SOLVE("sqp_ldl", false, sqp_ldl/cold);
TB_SOLVE("sqp_ldl", true, sqp_ldl/warm);
TB_SOLVE("ipopt", false, ipopt/cold);
TB_SOLVE("ipopt", true, ipopt/warm);
TB_SOLVE("ipopt_lm", false, ipopt_lm/cold);
TB_SOLVE("ipopt_lm", true, ipopt_lm/warm);
TB_SOLVE("slsqp", false, slsqp/cold);
#undef TB_SOLVE

BENCHMARK_CAPTURE(BM_SolveScaling_paper_a2, sqp_riccati, "sqp_riccati")
    ->Arg(45)->Arg(90)->Arg(180)->Arg(360)->ArgName("N")
    ->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(BM_SolveScaling_paper_a2, sqp_ldl, "sqp_ldl")
    ->Arg(45)->Arg(90)->Arg(180)->Arg(360)->ArgName("N")
    ->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

}  // namespace
