// Physical validation of a plan (issue: landing, balance, bounds, final rest), in two parts:
// - plan consistency: from EACH planned knot x_i with its input u_i, the exact flow of its interval only
//   (a tight integrator, checked by a second tolerance) on a fine grid that includes the interval's end, the
//   margin's, lambda_z's and the bound violation's extrema searched between its points where they may decide
//   a figure; the verdict plan_consistent (PlanTolerances) is decided on these figures alone;
// - open-loop replay: the inputs (zero-order hold) replayed from x_0 without ever resetting to the knots,
//   what an open-loop execution would do. These figures describe execution; they decide no verdict.
#pragma once

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "integrators/integrator.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb {

/// The tolerances of plan_consistent, each written once here. Units: states mixed (m, rad, m/s, rad/s),
/// the max norm; margins N m; lengths m.
struct PlanTolerances {
  /// Max over intervals of ||flow_i(x_i, u_i) - x_{i+1}||_inf: the transcription's own error per interval
  /// (values met and missed: docs/decisions.md "Verdicts").
  double defect = 1e-3;
  /// Largest violation of the state bounds along each interval's flow and of the input bounds at the knots, relative to
  /// the bound (max_rel_bound_violation_interval): 1% of a limit. Relative, because a zero-order-hold plan
  /// overshoots between knots the bounds it meets at the knots, by an amount that scales with the limit.
  double bound = 1e-2;
  /// min(mu_r, mu_f) >= -margin along every interval's flow (eqs. 10-11); lambda_z > 0 too. The model
  /// (a base standing on its supports) holds only there, so this is required whether or not the scenario
  /// constrains balance. A balance-constrained knot meets b >= 0 to the solver's tolerance only.
  double margin = 1e-2;
  /// |x_land(flow of the last throwing interval from its knot) - goal| (eq. 2): no accumulated drift.
  double landing = 0.02;
  /// ||qd|| of the flow of the last interval from its knot (the plan ends at rest, Euclidean).
  double rest = 1e-2;
  /// The re-simulation's own accuracy: its difference to a second run at another tolerance must stay
  /// below accuracy_fraction times each check tolerance (states vs defect, margins vs margin, landing vs
  /// landing).
  double accuracy_fraction = 1e-2;
};

/// Fine-grid points per interval: t_i + j delta_i / kFinePerInterval, j = 0..kFinePerInterval (the last one
/// is the interval's end under its own input and model). Where a figure that decides plan_consistent has a
/// sampled local extremum that may set it (or cross its tolerance), the flow between the sample's neighbours
/// is searched for the true extremum (golden section, 24 evaluations: to ~1e-5 of the span); the grid alone
/// under-read aggressive-c3-s2's margin dip by 30 % (docs/decisions.md, "Extrema between the grid points").
inline constexpr int kFinePerInterval = 10;

/// What a plan promises, measured. "Knots" are the planned knots i = 0..N-1 (they carry an input), with
/// the planned state and input. Margins and ZMP use the model of the interval (stages(traj, k): loaded iff
/// i < k, spec section 7). Every figure is NaN when there is nothing to measure.
struct Validation {
  // --- plan consistency: each interval's exact flow from its own knot (decides plan_consistent) ---
  double max_defect = 0;             ///< max_i ||flow_i(x_i, u_i) - x_{i+1}||_inf
  int max_defect_interval = -1;      ///< the interval i of max_defect
  double min_margin_interval = 0;    ///< min(mu_r, mu_f) along every interval's flow, ends included [N m]
  double min_lambda_z_interval = 0;  ///< min lambda_z along the same flows [N] (eq. 6)
  double zmp_min_interval = 0, zmp_max_interval = 0;  ///< ZMP range on the fine grids' points [m] (eq. 13)
  /// Largest bound violation, state bounds along the same flows and input bounds at the knots, each divided by
  /// max(1, |the violated bound|) (0 when none).
  double max_rel_bound_violation_interval = 0;
  /// Where max_rel_bound_violation_interval is: the interval and the variable (0..5 the state x_b .. q2_dot,
  /// 6..8 the input u_w, u1, u2); -1 when no bound is violated.
  int bound_violation_interval = -1, bound_violation_variable = -1;
  double landing_error_exact_m = 0;  ///< |x_land(flow_{k-1}(x_{k-1}, u_{k-1})) - goal| (x_0 when k = 0) [m]
  double final_speed_exact = 0;      ///< ||qd|| of flow_{N-1}(x_{N-1}, u_{N-1})
  /// Max difference between the re-simulation and the second-tolerance one: states on the fine grid
  /// (max norm), margins [N m], landing [m]. NaN when no second integrator was given.
  double resim_state_diff = 0, resim_margin_diff = 0, resim_landing_diff = 0;
  /// Intervals i whose flow leaves the support: min(mu_r, mu_f) < -PlanTolerances::margin or lambda_z <= 0.
  std::vector<int> intervals_outside_support;
  /// The first knot i whose state x_i (or input u_i, i < N) is not finite; -1 when every one is. Such a plan is
  /// not measured (every figure NaN) and is not consistent.
  int nonfinite_knot = -1;

  // --- planned knots ---
  double min_margin_knots = 0;     ///< min over knots i < N of min(mu_r, mu_f) [N m], planned states (eqs. 10-11)
  double zmp_min_knots = 0, zmp_max_knots = 0;   ///< ZMP range at the knots [m], relative to the wheel contact (eq. 13)
  double max_bound_violation = 0;  ///< largest violation of state and input bounds (planned knots; 0 if none)
  /// Planned knots i < N whose ZMP leaves [p_r, p_f] by more than 1e-6 m, or with lambda_z <= 0
  /// (the robot tips over or lifts off).
  std::vector<int> knots_outside_support;

  // --- open-loop replay from x_0 (describes open-loop execution; decides nothing) ---
  double landing_error_m = 0;      ///< |x_land(replayed state at the release knot k) - goal| [m] (eq. 2)
  double min_margin_fine = 0;      ///< min(mu_r, mu_f) on the replay, 10 points per interval (interval ends excluded)
  double zmp_min_fine = 0, zmp_max_fine = 0;     ///< ZMP range on the replay [m]
  double final_speed = 0;          ///< ||qd_N|| of the replayed final state (Euclidean, mixed m/s and rad/s)
  double max_resim_deviation = 0;  ///< max over knots of ||x_replay - x_planned||_inf
};

/// A Validation with every figure NaN and no knots or intervals listed (nothing measured).
Validation nan_validation();

/// Validates the whole motion `traj` (knots 0..N, release knot k, model loaded for intervals i < k)
/// of scenario `s` (its robot, bounds and goal). `resim` integrates both parts (the pipeline uses CVODES
/// with rtol 1e-10, atol 1e-12); `check`, when given, re-integrates each interval's flow at another
/// tolerance for the resim_*_diff figures (the pipeline: CVODES rtol 1e-8, atol 1e-10). `margin_tol`
/// decides which intervals are outside the support (PlanTolerances::margin).
/// Throws std::invalid_argument for inconsistent sizes or k outside [0, N]; lets the integrator's
/// std::runtime_error through when the re-simulation fails.
/// `deadline`: checked before each interval's integration; past it, ValidationTimeLimit is thrown (a run's
/// budget bounds its checks too).
Validation validate_plan(const Scenario& s, const Trajectory& traj, int release_knot, Integrator& resim,
                         Integrator* check = nullptr, double margin_tol = PlanTolerances{}.margin,
                         std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());

/// What validate_plan throws when its deadline has passed; what() names the interval reached.
struct ValidationTimeLimit : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The verdict plan_consistent and why not: empty when every figure of the plan-consistency part is within
/// `tol` (NaN figures fail), else the first failed check, e.g. "max defect 3.1e-02 > 1e-03 (interval 12)".
std::string plan_inconsistency(const Validation& v, const PlanTolerances& tol = {});
inline bool plan_consistent(const Validation& v, const PlanTolerances& tol = {}) {
  return plan_inconsistency(v, tol).empty();
}

}  // namespace tb
