// Shared fixtures of the model tests: a second robot with every parameter distinct and non-zero
// (the paper robot's c_bx = 0 would hide a wrong sign on that term), and random states.
#pragma once

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "problem/model/ad.hpp"
#include "problem/model/robot.hpp"

namespace tb::test {

/// A made-up robot: all parameters distinct, c_bx != 0, psi far from the paper's.
inline RobotParams generic_robot() {
  const std::vector<std::pair<const char*, double>> values = {
      {"r_w", 0.13}, {"m_b", 41.0}, {"c_bx", 0.07}, {"c_bz", 0.29}, {"I_b", 1.9},  {"d_b", 0.5},  {"p_r", -0.3},
      {"p_f", 0.2},  {"a3", 0.8},   {"psi", 1.2},   {"h1", 0.6},    {"m1", 3.5},   {"c1", 0.27}, {"I1", 0.09},
      {"h2", 0.45},  {"m2", 1.7},   {"c2", 0.21},   {"I2", 0.03},   {"m_p", 2.2},  {"g", 9.81}};
  std::string text = "name = \"generic\"\n";
  char line[96];
  for (const auto& [k, v] : values) {
    std::snprintf(line, sizeof line, "%s = %.17g\n", k, v);
    text += line;
  }
  return parse_robot(text, "generic.toml");
}

/// Scientific notation for recorded test properties (std::to_string would print 1e-15 as 0.000000).
inline std::string sci(double v) {
  std::ostringstream s;
  s << std::scientific << v;
  return s.str();
}

/// The robots every model test runs on.
inline std::vector<RobotParams> test_robots() { return {paper_robot(), generic_robot()}; }

/// Deterministic random numbers for the tests.
class Rng {
 public:
  explicit Rng(unsigned seed = 20230607u) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }

  /// Full coordinates q = (x_b, z_b, theta_y, q1, q2), off the ground too.
  Vec5 full_q() {
    Vec5 q;
    q << uniform(-2.0, 12.0), uniform(-0.3, 0.3), uniform(-0.6, 0.6), uniform(-M_PI, M_PI), uniform(-M_PI, M_PI);
    return q;
  }
  Vec5 full_qd() {
    Vec5 qd;
    for (int i = 0; i < 5; ++i) qd(i) = uniform(-3.0, 3.0);
    return qd;
  }
  /// A ground state x = (x_b, q1, q2, xd_b, q1d, q2d) inside the paper's bounds (28), where the
  /// end effector is above the ground (the ballistic formulas need z0 > 0).
  Vec6 state() {
    Vec6 x;
    x << uniform(0.0, 10.0), uniform(-M_PI / 4, 0.9 * M_PI), uniform(-M_PI / 4, M_PI / 2), uniform(-1.0, 1.0),
        uniform(-5.0, 5.0), uniform(-5.0, 5.0);
    return x;
  }
  Vec3 input() {
    Vec3 u;
    u << uniform(-6.0, 6.0), uniform(-39.0, 39.0), uniform(-39.0, 39.0);
    return u;
  }

 private:
  std::mt19937 gen_;
};

}  // namespace tb::test
