#include "backends/nlp/run_solve.hpp"

#include <exception>
#include <limits>
#include <utility>

namespace tb {

HessianMode effective_hessian(const Nlp& nlp, const SolverOptions& options) {
  return options.hessian == HessianMode::kExact && nlp.has_exact_hessian() ? HessianMode::kExact
                                                                           : HessianMode::kQuasiNewton;
}

SolveSummary run_solve(const Solver& solver, Nlp& nlp, const SolverOptions& options, const SolveBody& body) {
  std::string refused;
  try {
    (void)solver.check_options(options.backend);
  } catch (const std::exception& e) {
    refused = e.what();
  }
  return run_solve(solver.name(), nlp, options, [&](CountingNlp& counted, const Stopwatch& clock, SolveSummary& s) {
    if (refused.empty()) return body(counted, clock, s);
    s.hessian_used = options.hessian;
    s.status = Termination::kInvalidInput;
    s.native_status = "invalid_options";
    s.message = solver.name() + ": invalid options: " + refused;
  });
}

SolveSummary run_solve(const std::string& backend, Nlp& nlp, const SolverOptions& options, const SolveBody& body) {
  const Stopwatch clock;
  SolveSummary s;
  s.backend = backend;
  s.objective = s.primal_inf = s.dual_inf = std::numeric_limits<double>::quiet_NaN();
  s.hessian_given = options.hessian;
  CountingNlp counted(nlp);
  auto finish = [&]() -> SolveSummary {
    s.wall_s = clock.wall_s();
    s.cpu_s = clock.cpu_s();
    s.evals = counted.counts();
    s.t_eval_s = counted.eval_seconds();
    return std::move(s);
  };
  std::string error;
  if (!options.IsValid(&error)) {
    s.hessian_used = options.hessian;
    s.status = Termination::kInvalidInput;
    s.native_status = "invalid_options";
    s.message = backend + ": invalid options: " + error;
    return finish();
  }
  try {
    s.hessian_used = effective_hessian(nlp, options);
    body(counted, clock, s);
  } catch (const std::exception& e) {
    s.status = Termination::kNumericalTrouble;
    s.native_status = "exception";
    s.message = backend + ": " + e.what();
  } catch (...) {
    s.status = Termination::kNumericalTrouble;
    s.native_status = "exception";
    s.message = backend + ": unknown exception";
  }
  return finish();
}

}  // namespace tb
