// Scenarios (problem/scenarios/*.toml): one per experiment of spec section 7, and the OCPs of each
// approach's pipeline built from them (paper section 4).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "integrators/integrator.hpp"
#include "problem/ocp/ocp.hpp"
#include "problem/model/robot.hpp"

namespace tb {

/// One experiment, as a scenario file states it.
struct Scenario {
  std::string name;      ///< e.g. "paper-a2"
  std::string source;    ///< file it was read from
  RobotParams robot;
  int approach = 2;      ///< 0: (14)->(18)->(20), 1: (22)->(24), 2: (26)
  std::string bounds_name;  ///< "28" or "29" (documentation only; the numbers are in `bounds`)
  OcpBounds bounds;      ///< (28a-c) or (28a, b) with (29)
  double T_t = 1.0;      ///< throwing time [s]
  double T_s = 1.25;     ///< stopping time [s]
  double delta = 0.025;  ///< interval length [s]
  double rho = 5.0;      ///< base-position weight of (22), (24), (26)
  Vec6 x_init;           ///< initial state (at rest)
  double goal = 0;       ///< x_goal [m]
  bool balance = true;   ///< balance constraint b >= 0 on/off
  /// Balance also at each interval's end under its own input (OcpSpec::constraints_at_interval_end).
  bool constraints_at_interval_end = false;
  /// Sub-points per interval with the velocity-bound and balance rows (OcpSpec::constraints_at_subpoints).
  int constraints_at_subpoints = 0;
  /// The discretization's integrator settings: rk4_substeps, CVODES rtol and atol (max_steps is not a
  /// scenario key). Defaults: IntegratorOptions'.
  IntegratorOptions integrator_options;

  int N_t() const;       ///< T_t / delta (throws std::invalid_argument beyond kMaxIntervals)
  int N_s() const;       ///< T_s / delta (throws std::invalid_argument beyond kMaxIntervals)
};

/// Size limits of a scenario's NLPs, checked before any work starts (check_size): the intervals of the
/// whole horizon, N_t + N_s, and the NLP's estimated memory (estimated_nlp_bytes). paper-a2 at the smallest
/// delta of bench/matrices/scaling.toml has 360 intervals.
inline constexpr int kMaxIntervals = 20000;
inline constexpr double kMaxNlpBytes = 4.0 * (1 << 30);  ///< 4 GiB
/// A coarse estimate of the memory a backend needs for the scenario's largest NLP (26): 240 bytes per
/// nonzero of the constraint Jacobian and the Lagrangian Hessian (Ipopt on paper-a2 peaked at 14.8 MB with
/// 45 intervals and 23.1 MB with 360: 26 kB per interval of about 110 nonzeros), per interval the 6 defect
/// rows on 15 variables, every balance, interval-end and sub-point row on 9, and the 45 Hessian entries.
double estimated_nlp_bytes(const Scenario& s);
/// Throws std::invalid_argument("<where>: ...") when N_t + N_s exceeds kMaxIntervals or the estimate exceeds
/// kMaxNlpBytes, naming the numbers.
void check_size(const Scenario& s, const std::string& where);

/// Scenario file layout (TOML; every key required unless marked optional, no other key allowed):
///
///     description = "..."          # optional, free text
///     robot    = "paper-mm"        # built-in robot name, or a robot file (relative: to the scenario's folder)
///     approach = 2                 # 0: (14)->(18)->(20), 1: (22)->(24), 2: (26)
///     goal     = 13.0              # x_goal [m], world x
///     balance  = true              # b(x_i, u_i) >= 0 on/off in every NLP
///     T_t = 1.0                    # throwing time [s]
///     T_s = 1.25                   # stopping time [s]
///     delta = 0.025                # interval length [s]; must divide T_t and T_s (within 1e-9 s)
///     rho = 5.0                    # base-position weight of (22), (24), (26) (>= 0)
///     constraints_at_interval_end = false  # optional: with balance on, b(Phi_i(x_i, u_i), u_i) >= 0 too
///                                  #   (at each interval's integrated end state; default false)
///     constraints_at_subpoints = 0 # optional: P interior sub-points per interval with the velocity bounds and
///                                  #   (with balance) b >= 0, integer in [0, 64] (default 0)
///     rk4_substeps = 1             # optional: RK4 substeps per interval, integer >= 1 (default 1)
///     rtol = 1e-8                  # optional: CVODES relative tolerance, > 0 (default 1e-8)
///     atol = 1e-10                 # optional: CVODES absolute tolerance, > 0 (default 1e-10)
///     [bounds]
///     name   = "28"                # label: "28" or "29"
///     q_min  = [0.0, -0.785398, -0.785398]   # (x_b, q1, q2) lower bounds [m, rad, rad]
///     q_max  = [inf, 2.827433, 1.570796]     # upper bounds (TOML inf allowed)
///     qd_max = [0.9998, 5.0, 5.0]            # |qd| <= qd_max [m/s, rad/s, rad/s]
///     u_max  = [6.0, 39.0, 39.0]             # |u| <= u_max [N m]
///     [initial]
///     q  = [9.3647, 1.4062, 1.570796]        # q_r,0
///     qd = [0.0, 0.0, 0.0]                   # qd_r,0 (at rest in every built-in scenario)
///
/// The scenario's name is the file's stem.
///
/// "Behind the robot": the goal must lie strictly ahead of the end effector's initial x, x_e(x_init)
/// (the throw is forward, spec section 5); nothing nearer is checked, as the base may drive.
///
/// Parses and validates a scenario file; throws std::invalid_argument("<file>: <key>: <reason>") for an unknown or
/// missing key (nested keys as "bounds.u_max"), a wrong type, delta not dividing T_t or T_s, a goal behind the
/// robot, or an initial state outside its bounds.
Scenario load_scenario(const std::string& name_or_path);
/// Same, from TOML text; `source` names the file in errors (and is the base of a relative robot path).
Scenario parse_scenario(std::string_view toml_text, const std::string& source);
/// Path of a scenario: the argument itself when it names an existing file, else the built-in
/// <source>/problem/scenarios/<name>.toml; throws std::invalid_argument listing the built-in names.
std::string resolve_scenario_path(const std::string& name_or_path);
/// The built-in scenario names (problem/scenarios/*.toml stems), sorted.
std::vector<std::string> scenario_names();

/// The discretization keys that a scenario file, a suite matrix's sweep and the command line can set:
/// "delta", "rk4_substeps", "rtol", "atol", "constraints_at_subpoints".
const std::vector<std::string>& discretization_keys();
/// Sets one of discretization_keys() on s, checked as the scenario file's key is: delta finite, > 0 and
/// dividing T_t and T_s (within 1e-9 s); rk4_substeps an integer >= 1; rtol, atol finite and > 0;
/// constraints_at_subpoints an integer in [0, 64]; the scenario's size within its limits (check_size).
/// Throws std::invalid_argument("<where>: <reason>") otherwise (where: e.g. "--delta", "m.toml: sweep.rtol").
void set_discretization(Scenario& s, const std::string& key, double value, const std::string& where);

/// x of the end effector at the scenario's initial state [m].
double initial_ee_x(const Scenario& s);
/// Throws std::invalid_argument("<where>: <reason>") unless `goal` is finite and lies ahead of
/// initial_ee_x(s) (used for the file's `goal` and for a goal given on the command line).
void check_goal(const Scenario& s, double goal, const std::string& where);

/// The NLPs of the approaches (spec section 7). Each has its own objective; all share the scenario's
/// robot, W = paper_W(robot), R = I_3 (27b), bounds, balance switch, constraints_at_interval_end,
/// constraints_at_subpoints and goal.
OcpSpec make_ocp_14(const Scenario& s);                      ///< kinematic throwing state, x_b <= 10 - d_b/2
OcpSpec make_ocp_18(const Scenario& s, const Vec6& x_rel);   ///< throwing phase to the fixed x_rel
OcpSpec make_ocp_20(const Scenario& s, const Vec6& x_rel);   ///< stopping phase from x_rel, no rho term
OcpSpec make_ocp_22(const Scenario& s);                      ///< throwing phase with g(x_{N_t}) = 0
OcpSpec make_ocp_24(const Scenario& s, const Vec6& x_rel);   ///< stopping phase from x_rel, rho term
OcpSpec make_ocp_26(const Scenario& s);                      ///< both phases, g(x_k) = 0, qd_N = 0

}  // namespace tb
