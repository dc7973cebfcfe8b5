// Physical validation of a plan: re-simulate its inputs (zero-order hold) from x_0 with a tight
// integrator, each phase with its model, and measure what the plan promises (issue: landing, balance,
// bounds, final rest).
#pragma once

#include <vector>

#include "integrators/integrator.hpp"
#include "problem/scenario.hpp"
#include "problem/transcription.hpp"

namespace tb {

struct Validation {
  double landing_error_m = 0;      ///< |x_land(re-simulated release state) - goal|
  double min_margin_knots = 0;     ///< min over knots i < N of min(mu_r, mu_f) [N m], planned states
  double min_margin_fine = 0;      ///< same on the re-simulated trajectory, grid 10x finer than delta
  double zmp_min_knots = 0, zmp_max_knots = 0;   ///< ZMP range at the knots [m]
  double zmp_min_fine = 0, zmp_max_fine = 0;     ///< ZMP range on the fine grid [m]
  double max_bound_violation = 0;  ///< largest violation of state and input bounds (planned knots)
  double final_speed = 0;          ///< ||qd_N|| of the re-simulated final state
  double max_resim_deviation = 0;  ///< max |x_resim - x_planned| over knots
  std::vector<int> knots_outside_support;  ///< knots whose ZMP leaves [p_r, p_f]
};

/// Validates the whole motion `traj` (knots 0..N, release knot k, model loaded for intervals i < k)
/// of scenario `s` with the integrator `resim` (the caller creates CVODES with rtol = 1e-10).
Validation validate_plan(const Scenario& s, const Trajectory& traj, int release_knot, Integrator& resim);

}  // namespace tb
