// Options of the slsqp backend (NLopt's SLSQP) beyond SolverOptions; how they map onto NLopt is
// explained at the top of backends/slsqp/slsqp_solver.cpp.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/nlp/solver.hpp"

namespace tb {

struct SlsqpOptions {
  /// NLopt's step test: xtol_rel = xtol_abs = xtol_factor * tol (the last BFGS step underestimates the
  /// distance to the solution, hence a factor below 1).
  double xtol_factor = 0.1;
  /// NLopt's objective-change test, ftol_rel = ftol_abs: only a roundoff guard. A looser value stops
  /// ill-conditioned problems early: the objective changes by ~ step^2 * curvature, which is tiny along
  /// flat directions long before the point is stationary.
  double ftol = 1e-15;
  /// Fresh-BFGS restarts of SLSQP from a run's end point when measure_kkt finds it short of the
  /// tolerance; 0 = one run only.
  int max_restarts = 5;
  /// How a restart scales the objective handed to NLopt, whose BFGS matrix always starts at I: by 1 / gamma,
  /// for B0 = gamma I, with gamma the Lagrangian's curvature along the last accepted step s of the run before
  /// (y = Hess L s at the least-squares multipliers of its end). kRayleigh: s^T y / s^T s, the mean
  /// curvature along s (Barzilai-Borwein's first step length, inverted). kShannoPhua: y^T y / s^T y
  /// (Nocedal & Wright eq. 6.20); it weights the stiffest curvature along s and failed on paper-a2 (see
  /// docs/decisions.md). kOff keeps the gradient-based scale.
  enum class RestartScaling { kOff, kRayleigh, kShannoPhua };
  RestartScaling restart_scaling = RestartScaling::kRayleigh;
  /// Bound on gamma and 1 / gamma, the change of the objective scale at one restart: one step's curvature
  /// sets the whole B0, and a run's last step can be roundoff-sized.
  double max_rescale = 1e4;
};

/// The slsqp backend with explicit options (create_solver("slsqp") uses the defaults). Throws
/// std::invalid_argument, naming the option, for max_rescale < 1 or not finite.
std::unique_ptr<Solver> make_slsqp_solver(const SlsqpOptions& options);
/// The slsqp backend with the default SlsqpOptions.
std::unique_ptr<Solver> make_slsqp_solver();

/// Every NLopt result by name (SolveSummary::native_status, "NLOPT_..."), each with its unified status: the
/// backend's one mapping (docs/statuses.md). Overrides: NLOPT_FORCED_STOP by this backend's max_iter is
/// iteration_limit; a best run end short of the tolerance with no time (iterations) left for a restart is
/// time_limit (iteration_limit); "not_started" (the problem's set-up rejected) is invalid_input.
const std::vector<std::pair<std::string, Termination>>& slsqp_statuses();

}  // namespace tb
