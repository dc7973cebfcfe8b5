// Scenarios (problem/scenarios/*.toml): one per experiment of spec section 7, and the OCPs of each
// approach's pipeline built from them (paper section 4).
#pragma once

#include <string>
#include <vector>

#include "problem/ocp.hpp"
#include "problem/robot.hpp"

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

  int N_t() const;       ///< T_t / delta
  int N_s() const;       ///< T_s / delta
};

/// Parses and validates a scenario file; throws std::invalid_argument("<file>: <key>: <reason>") for an unknown or
/// missing key, delta not dividing T_t or T_s, a goal behind the robot, or an initial state outside its bounds.
Scenario load_scenario(const std::string& name_or_path);
/// The built-in scenario names (problem/scenarios/*.toml stems), sorted.
std::vector<std::string> scenario_names();

/// The NLPs of the approaches (spec section 7). Each has its own objective.
OcpSpec make_ocp_14(const Scenario& s);                      ///< kinematic throwing state, x_b <= 10 - d_b/2
OcpSpec make_ocp_18(const Scenario& s, const Vec6& x_rel);   ///< throwing phase to the fixed x_rel
OcpSpec make_ocp_20(const Scenario& s, const Vec6& x_rel);   ///< stopping phase from x_rel, no rho term
OcpSpec make_ocp_22(const Scenario& s);                      ///< throwing phase with g(x_{N_t}) = 0
OcpSpec make_ocp_24(const Scenario& s, const Vec6& x_rel);   ///< stopping phase from x_rel, rho term
OcpSpec make_ocp_26(const Scenario& s);                      ///< both phases, g(x_k) = 0, qd_N = 0

}  // namespace tb
