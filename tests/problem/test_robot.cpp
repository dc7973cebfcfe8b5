#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "problem/model/robot.hpp"

namespace tb::test_robot {
namespace {

std::string paper_text() {
  std::string s;
  for (const auto& k : robot_param_names()) s += k + " = " + std::to_string(robot_param(paper_robot(), k)) + "\n";
  return s;
}

// The paper robot's text with one key's value replaced.
std::string with_value(const std::string& key, const std::string& value) {
  std::string s;
  for (const auto& k : robot_param_names())
    s += k + " = " + (k == key ? value : std::to_string(robot_param(paper_robot(), k))) + "\n";
  return s;
}

std::string error_of(const std::string& text) {
  try {
    parse_robot(text, "bad.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Robot, PaperRobotHasTheSpecValues) {
  const RobotParams p = paper_robot();
  EXPECT_EQ(p.name, "paper-mm");
  EXPECT_DOUBLE_EQ(p.r_w, 0.10);
  EXPECT_DOUBLE_EQ(p.m_b, 50.0);
  EXPECT_DOUBLE_EQ(p.c_bz, 0.35);
  EXPECT_DOUBLE_EQ(p.psi, 1.4062);
  EXPECT_DOUBLE_EQ(p.I1, 3.0 * 0.25 / 12.0);
  EXPECT_NEAR(p.I2, 1.0 / 24.0, 1e-15);
  EXPECT_DOUBLE_EQ(p.m_p, 3.0);
  EXPECT_DOUBLE_EQ(p.total_mass(true), 58.0);
  EXPECT_DOUBLE_EQ(p.total_mass(false), 55.0);
}

TEST(Robot, RejectsMissingUnknownAndInvalidKeys) {
  const std::string good = paper_text();
  EXPECT_EQ(error_of(good), "");
  std::string missing = good;
  missing.replace(missing.find("m_b = "), 4, "#m_b");
  EXPECT_EQ(error_of(missing), "bad.toml: m_b: missing");
  EXPECT_EQ(error_of(good + "foo = 1\n"), "bad.toml: foo: unknown key (expected one of the spec's symbols: r_w, m_b, ..., m_p, g)");
  EXPECT_EQ(error_of(with_value("m1", "-3.0")), "bad.toml: m1: must be > 0 (got -3)");
  EXPECT_EQ(error_of(with_value("h2", "0")), "bad.toml: h2: must be > 0 (got 0)");
  EXPECT_EQ(error_of(with_value("I_b", "-1")), "bad.toml: I_b: must be >= 0 (got -1)");
  EXPECT_EQ(error_of(with_value("p_r", "0.3")), "bad.toml: p_r: rear caster must lie behind the front one (p_r < p_f)");
  EXPECT_EQ(error_of(with_value("r_w", "\"big\"")), "bad.toml: r_w: must be a number");
  EXPECT_EQ(error_of(with_value("m2", "nan")), "bad.toml: m2: must be finite");
  EXPECT_NE(error_of("r_w = [1"), "");
  EXPECT_NE(error_of(good + "name = 3\n"), "");
}

TEST(Robot, LoadNamesTheFile) {
  EXPECT_THROW(load_robot("/nonexistent/robot.toml"), std::invalid_argument);
  EXPECT_THROW(resolve_robot_path("no-such-robot"), std::invalid_argument);
}

}  // namespace
}  // namespace tb::test_robot
