// Physical parameters of the planar mobile manipulator (spec section 6).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace tb {

/// Robot parameters, named as in the spec (section 6) and the paper. Units SI.
/// Loaded from a TOML file (problem/robots/*.toml): there is no second copy of the numbers in code.
struct RobotParams {
  std::string name;  ///< robot name (the file's `name` key, or its stem)
  double r_w = 0;    ///< driving-wheel radius [m]
  double m_b = 0;    ///< base mass [kg]
  double c_bx = 0;   ///< base CoM x in the base frame, from the driving-wheel contact [m]
  double c_bz = 0;   ///< base CoM z in the base frame [m]
  double I_b = 0;    ///< base inertia about its CoM [kg m^2]
  double d_b = 0;    ///< base width (footprint) [m]
  double p_r = 0;    ///< rear caster contact x (< 0) [m]
  double p_f = 0;    ///< front caster contact x (> 0) [m]
  double a3 = 0;     ///< shoulder distance from the contact point [m]
  double psi = 0;    ///< shoulder direction from the contact point [rad]
  double h1 = 0;     ///< link 1 length [m]
  double m1 = 0;     ///< link 1 mass [kg]
  double c1 = 0;     ///< link 1 CoM distance from the shoulder [m]
  double I1 = 0;     ///< link 1 inertia about its CoM [kg m^2]
  double h2 = 0;     ///< link 2 length [m]
  double m2 = 0;     ///< link 2 mass [kg]
  double c2 = 0;     ///< link 2 CoM distance from the elbow [m]
  double I2 = 0;     ///< link 2 inertia about its CoM [kg m^2]
  double m_p = 0;    ///< payload (ball) mass [kg], a point mass at the end effector while loaded
  double g = 9.81;   ///< gravity [m/s^2]

  /// Total mass of the robot, with or without the payload.
  double total_mass(bool loaded) const { return m_b + m1 + m2 + (loaded ? m_p : 0.0); }
};

/// The spec's symbol names, in the spec's order (the keys of a robot file).
const std::vector<std::string>& robot_param_names();

/// Value of a parameter by its spec name; throws std::invalid_argument for an unknown name.
double robot_param(const RobotParams& p, std::string_view name);
double& robot_param(RobotParams& p, std::string_view name);

/// Parses a robot TOML text. Every spec key must be present (except `g`, default 9.81, and `name`),
/// no unknown key, all finite; masses, lengths, r_w, d_b > 0, inertias >= 0, p_r < 0 < p_f... more
/// precisely p_r < p_f. Throws std::invalid_argument("<source>: <key>: <reason>").
RobotParams parse_robot(std::string_view toml_text, const std::string& source);

/// Loads and validates a robot file. Throws std::invalid_argument naming the file, the key and the reason.
RobotParams load_robot(const std::string& path);

/// Path of a built-in robot by name (e.g. "paper-mm" -> <source>/problem/robots/paper-mm.toml),
/// or the argument itself when it names an existing file.
std::string resolve_robot_path(const std::string& name_or_path);

/// The built-in robot names (problem/robots/*.toml stems), sorted.
std::vector<std::string> robot_names();

/// The spec's default robot, loaded from problem/robots/paper-mm.toml.
RobotParams paper_robot();

/// Root of the source tree (compiled in), for built-in robot, scenario and matrix files.
std::string source_dir();

}  // namespace tb
