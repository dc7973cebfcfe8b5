// Physical validation of a plan: re-simulate its inputs (zero-order hold) from x_0 with a tight
// integrator, each phase with its model, and measure what the plan promises (issue: landing, balance,
// bounds, final rest).
#pragma once

#include <vector>

#include "integrators/integrator.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb {

/// What a plan promises, measured. "Knots" are the planned knots i = 0..N-1 (they carry an input), with
/// the planned state and input; "fine" is the re-simulated trajectory sampled 10 times per interval
/// (t_i + j delta/10, j = 0..9, the interval's input and model). Margins and ZMP use the model of the
/// interval (stages(traj, k): loaded iff i < k, spec section 7). Every figure is NaN when there is
/// nothing to measure.
struct Validation {
  double landing_error_m = 0;      ///< |x_land(re-simulated state at the release knot k) - goal| [m] (eq. 2)
  double min_margin_knots = 0;     ///< min over knots i < N of min(mu_r, mu_f) [N m], planned states (eqs. 10-11)
  double min_margin_fine = 0;      ///< same on the re-simulated trajectory, grid 10x finer than delta
  double zmp_min_knots = 0, zmp_max_knots = 0;   ///< ZMP range at the knots [m], relative to the wheel contact (eq. 13)
  double zmp_min_fine = 0, zmp_max_fine = 0;     ///< ZMP range on the fine grid [m]
  double max_bound_violation = 0;  ///< largest violation of state and input bounds (planned knots; 0 if none)
  double final_speed = 0;          ///< ||qd_N|| of the re-simulated final state (Euclidean, mixed m/s and rad/s)
  double max_resim_deviation = 0;  ///< max over knots of ||x_resim - x_planned||_inf
  /// Planned knots i < N whose ZMP leaves [p_r, p_f] by more than 1e-6 m, or with lambda_z <= 0
  /// (the robot tips over or lifts off).
  std::vector<int> knots_outside_support;
};

/// Validates the whole motion `traj` (knots 0..N, release knot k, model loaded for intervals i < k)
/// of scenario `s` (its robot, bounds and goal) with the integrator `resim` (the caller creates CVODES
/// with rtol = 1e-10). The re-simulation starts at traj.x[0] and never resets to the planned knots.
/// Throws std::invalid_argument for inconsistent sizes or k outside [0, N]; lets the integrator's
/// std::runtime_error through when the re-simulation fails.
Validation validate_plan(const Scenario& s, const Trajectory& traj, int release_knot, Integrator& resim);

}  // namespace tb
