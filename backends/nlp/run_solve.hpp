// The solve wrapper every backend shares: option check, counting wrapper, clocks, evaluation counts and
// the Hessian mode given and used, written once so that all backends are measured by the same code.
#pragma once

#include <functional>
#include <string>

#include "backends/nlp/counting_nlp.hpp"
#include "backends/nlp/solver.hpp"
#include "problem/common/clock.hpp"

namespace tb {

/// The Hessian a backend able to use second derivatives iterates with: exact when it is asked for and the NLP
/// has it (CVODES gives none), else quasi-Newton.
HessianMode effective_hessian(const Nlp& nlp, const SolverOptions& options);

/// One backend's own part of a solve: iterates on `nlp` (the counting wrapper of the caller's NLP) and fills
/// `s` (status, point, multipliers, history, t_linalg_s, ...). `clock` was started before the body, for the
/// backend's wall-clock limit.
using SolveBody = std::function<void(CountingNlp& nlp, const Stopwatch& clock, SolveSummary& s)>;

/// What every backend's solve shares. Sets s.backend, hessian_given = options.hessian and
/// hessian_used = effective_hessian() (a quasi-Newton-only body overrides it), NaN objective and
/// infeasibilities until the body fills them. Invalid options (SolverOptions::IsValid) end the solve before
/// the body with kInvalidInput, native status "invalid_options" and the message "<backend>: invalid options:
/// <what names the option>" (hessian_used then as given: nothing ran). Otherwise runs `body` on a CountingNlp over `nlp`; an exception escaping it
/// becomes kNumericalTrouble. Always fills wall_s and cpu_s (one Stopwatch: steady wall clock and process CPU
/// time), evals and t_eval_s, measured around the body only.
SolveSummary run_solve(const std::string& backend, Nlp& nlp, const SolverOptions& options, const SolveBody& body);
/// The same for `solver`, whose name is the backend's, after solver.check_options(options.backend): options it
/// refuses end the solve before the body as invalid options do, the message naming the option.
SolveSummary run_solve(const Solver& solver, Nlp& nlp, const SolverOptions& options, const SolveBody& body);

}  // namespace tb
