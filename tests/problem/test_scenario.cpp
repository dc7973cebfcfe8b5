#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "integrators/rk4.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb::test_scenario {
namespace {

// A valid scenario text (paper-a2's content) to break one key at a time.
const char* kGood = R"(robot = "paper-mm"
approach = 2
goal = 13.0
balance = true
T_t = 1.0
T_s = 1.25
delta = 0.025
rho = 5.0
[bounds]
name = "28"
q_min = [0.0, -0.7853981633974483, -0.7853981633974483]
q_max = [inf, 2.827433388230814, 1.5707963267948966]
qd_max = [0.9998, 5.0, 5.0]
u_max = [6.0, 39.0, 39.0]
[initial]
q = [9.3647, 1.4062, 1.5707963267948966]
qd = [0.0, 0.0, 0.0]
)";

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "bad.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

TEST(Scenario, BuiltInNamesAreTheSpecExperiments) {
  const std::vector<std::string> expected = {
      "aggressive-c1-s1", "aggressive-c1-s2", "aggressive-c2-s1", "aggressive-c2-s2",
      "aggressive-c3-s1", "aggressive-c3-s2", "paper-a0",         "paper-a1",
      "paper-a2",         "paper-a2-torque70", "paper-a2-torque70-nobalance"};
  EXPECT_EQ(scenario_names(), expected);
  for (const auto& n : expected) {
    SCOPED_TRACE(n);
    const Scenario s = load_scenario(n);
    EXPECT_EQ(s.name, n);
    EXPECT_EQ(s.robot.name, "paper-mm");
    EXPECT_DOUBLE_EQ(s.delta, 0.025);
    EXPECT_DOUBLE_EQ(s.T_s, 1.25);
    EXPECT_EQ(s.N_s(), 50);
    EXPECT_TRUE(s.x_init.tail<3>().isZero()) << "every experiment starts at rest";
    EXPECT_DOUBLE_EQ(s.x_init(0), 9.3647);
    EXPECT_GT(s.goal, initial_ee_x(s));
    // (28a, b) in every experiment.
    EXPECT_DOUBLE_EQ(s.bounds.x_min(0), 0.0);
    EXPECT_TRUE(std::isinf(s.bounds.x_max(0)));
    EXPECT_DOUBLE_EQ(s.bounds.x_min(1), -M_PI / 4);
    EXPECT_DOUBLE_EQ(s.bounds.x_max(1), 0.9 * M_PI);
    EXPECT_DOUBLE_EQ(s.bounds.x_min(2), -M_PI / 4);
    EXPECT_DOUBLE_EQ(s.bounds.x_max(2), M_PI / 2);
    EXPECT_DOUBLE_EQ(s.bounds.x_max(3), 0.9998);
    EXPECT_DOUBLE_EQ(s.bounds.x_min(3), -0.9998);
    EXPECT_DOUBLE_EQ(s.bounds.x_max(4), 5.0);
    EXPECT_DOUBLE_EQ(s.bounds.x_min(5), -5.0);
    EXPECT_DOUBLE_EQ(s.bounds.u_max(0), 6.0);
    EXPECT_DOUBLE_EQ(s.bounds.u_min(0), -6.0);
    const bool torque70 = n.find("torque70") != std::string::npos || n.find("aggressive") == 0;
    EXPECT_EQ(s.bounds_name, torque70 ? "29" : "28");
    EXPECT_DOUBLE_EQ(s.bounds.u_max(1), torque70 ? 70.0 : 39.0);
    EXPECT_DOUBLE_EQ(s.bounds.u_min(2), torque70 ? -70.0 : -39.0);
    EXPECT_EQ(s.balance, n != "paper-a2-torque70-nobalance");
  }
}

TEST(Scenario, PaperScenariosHaveThePaperParameters) {
  const Scenario a0 = load_scenario("paper-a0"), a1 = load_scenario("paper-a1"), a2 = load_scenario("paper-a2");
  EXPECT_EQ(a0.approach, 0);
  EXPECT_EQ(a1.approach, 1);
  EXPECT_EQ(a2.approach, 2);
  for (const Scenario* s : {&a0, &a1, &a2}) {
    EXPECT_DOUBLE_EQ(s->T_t, 1.0);
    EXPECT_EQ(s->N_t(), 40);
    EXPECT_DOUBLE_EQ(s->rho, 5.0);
    EXPECT_DOUBLE_EQ(s->x_init(1), 1.4062);
    EXPECT_DOUBLE_EQ(s->x_init(2), M_PI / 2);
  }
  const Scenario c1 = load_scenario("aggressive-c1-s2"), c2 = load_scenario("aggressive-c2-s1"),
                 c3 = load_scenario("aggressive-c3-s1");
  EXPECT_DOUBLE_EQ(c1.T_t, 2.0);
  EXPECT_EQ(c1.N_t(), 80);
  EXPECT_DOUBLE_EQ(c1.rho, 1000.0);
  EXPECT_DOUBLE_EQ(c2.rho, 5.0);
  EXPECT_DOUBLE_EQ(c1.x_init(1), -M_PI / 4);
  EXPECT_DOUBLE_EQ(c1.x_init(2), 0.0);
  EXPECT_DOUBLE_EQ(c2.x_init(1), 0.0);
  EXPECT_DOUBLE_EQ(c3.x_init(1), M_PI / 2);
  EXPECT_EQ(c3.approach, 2);
}

TEST(Scenario, ParsesTheGoodText) {
  const Scenario s = parse_scenario(kGood, "dir/good.toml");
  EXPECT_EQ(s.name, "good");
  EXPECT_EQ(s.source, "dir/good.toml");
  EXPECT_DOUBLE_EQ(s.goal, 13.0);
  // Integers are accepted where numbers are expected.
  EXPECT_NO_THROW(parse_scenario(replace(kGood, "rho = 5.0", "rho = 5"), "x.toml"));
}

TEST(Scenario, RejectsUnknownAndMissingKeys) {
  EXPECT_TRUE(starts_with(error_of("foo = 1\n" + std::string(kGood)), "bad.toml: foo: unknown key (expected one of:"));
  EXPECT_TRUE(starts_with(error_of(replace(kGood, "qd_max =", "qdmax =")), "bad.toml: bounds.qdmax: unknown key"));
  EXPECT_TRUE(starts_with(error_of(replace(kGood, "qd = [", "v = [")), "bad.toml: initial.v: unknown key"));
  EXPECT_EQ(error_of(replace(kGood, "rho = 5.0", "")), "bad.toml: rho: missing");
  EXPECT_EQ(error_of(replace(kGood, "goal = 13.0", "")), "bad.toml: goal: missing");
  EXPECT_EQ(error_of(replace(kGood, "balance = true", "")), "bad.toml: balance: missing");
  EXPECT_EQ(error_of(replace(kGood, "u_max = [6.0, 39.0, 39.0]", "")), "bad.toml: bounds.u_max: missing");
  EXPECT_EQ(error_of(replace(kGood, "qd = [0.0, 0.0, 0.0]", "")), "bad.toml: initial.qd: missing");
  EXPECT_EQ(error_of(replace(kGood, "[initial]", "[initial_]")), "bad.toml: initial_: unknown key (expected one of: "
                                                                  "T_s, T_t, approach, atol, balance, bounds, "
                                                                  "constraints_at_interval_end, constraints_at_subpoints, "
                                                                  "delta, description, "
                                                                  "goal, initial, rho, rk4_substeps, robot, rtol)");
}

TEST(Scenario, RejectsWrongTypesAndValues) {
  EXPECT_EQ(error_of(replace(kGood, "approach = 2", "approach = 2.0")), "bad.toml: approach: must be an integer");
  EXPECT_EQ(error_of(replace(kGood, "approach = 2", "approach = 3")), "bad.toml: approach: must be 0, 1 or 2 (got 3)");
  EXPECT_EQ(error_of(replace(kGood, "balance = true", "balance = 1")), "bad.toml: balance: must be true or false");
  EXPECT_EQ(error_of(replace(kGood, "u_max = [6.0, 39.0, 39.0]", "u_max = [6.0, 39.0]")),
            "bad.toml: bounds.u_max: must be an array of 3 numbers");
  EXPECT_EQ(error_of(replace(kGood, "u_max = [6.0, 39.0, 39.0]", "u_max = [6.0, 0.0, 39.0]")),
            "bad.toml: bounds.u_max: u1: must be > 0");
  EXPECT_EQ(error_of(replace(kGood, "rho = 5.0", "rho = -1.0")), "bad.toml: rho: must be >= 0 (got -1)");
  EXPECT_EQ(error_of(replace(kGood, "T_t = 1.0", "T_t = nan")), "bad.toml: T_t: must not be nan");
  EXPECT_EQ(error_of(replace(kGood, "goal = 13.0", "goal = inf")), "bad.toml: goal: must be finite");
  EXPECT_EQ(error_of(replace(kGood, "q_max = [inf,", "q_max = [-1.0,")),
            "bad.toml: bounds.q_min: x_b: need q_min <= q_max (0 > -1)");
  EXPECT_TRUE(starts_with(error_of(replace(kGood, "robot = \"paper-mm\"", "robot = \"no-such-robot\"")),
                          "bad.toml: robot: no-such-robot: no such robot file"));
  EXPECT_TRUE(starts_with(error_of("robot = [1"), "bad.toml:1: TOML syntax error"));
}

TEST(Scenario, RejectsDeltaNotDividingTheHorizons) {
  EXPECT_EQ(error_of(replace(kGood, "delta = 0.025", "delta = 0.03")),
            "bad.toml: delta: 0.03 does not divide T_t = 1 (within 1e-9 s)");
  EXPECT_EQ(error_of(replace(kGood, "T_s = 1.25", "T_s = 1.26")),
            "bad.toml: delta: 0.025 does not divide T_s = 1.26 (within 1e-9 s)");
  // Within 1e-9 s it divides (floating-point spellings of the same horizon).
  EXPECT_EQ(error_of(replace(kGood, "T_s = 1.25", "T_s = 1.2500000001")), "");
  EXPECT_EQ(error_of(replace(kGood, "delta = 0.025", "delta = 0.0")), "bad.toml: delta: must be > 0 (got 0)");
}

// The discretization as data: rk4_substeps, rtol, atol and constraints_at_interval_end, optional keys.
TEST(Scenario, DiscretizationKeys) {
  const Scenario plain = parse_scenario(kGood, "good.toml");
  EXPECT_EQ(plain.integrator_options.rk4_substeps, 1);
  EXPECT_EQ(plain.integrator_options.rtol, 1e-8);
  EXPECT_EQ(plain.integrator_options.atol, 1e-10);
  EXPECT_FALSE(plain.constraints_at_interval_end);
  EXPECT_FALSE(make_ocp_26(plain).constraints_at_interval_end);
  const Scenario s = parse_scenario(
      replace(kGood, "rho = 5.0",
              "rho = 5.0\nrk4_substeps = 3\nrtol = 1e-9\natol = 1e-11\nconstraints_at_interval_end = true"),
      "good.toml");
  EXPECT_EQ(s.integrator_options.rk4_substeps, 3);
  EXPECT_EQ(s.integrator_options.rtol, 1e-9);
  EXPECT_EQ(s.integrator_options.atol, 1e-11);
  EXPECT_TRUE(s.constraints_at_interval_end);
  // Every NLP of the approaches carries it.
  EXPECT_TRUE(make_ocp_26(s).constraints_at_interval_end);
  EXPECT_TRUE(make_ocp_18(s, s.x_init).constraints_at_interval_end);
  EXPECT_TRUE(make_ocp_24(s, s.x_init).constraints_at_interval_end);
  Rk4Integrator rk4;
  EXPECT_EQ(MultipleShootingNlp(make_ocp_26(s), rk4).num_constraints(), 90 * 10 + 1 + 3);
  EXPECT_EQ(MultipleShootingNlp(make_ocp_26(plain), rk4).num_constraints(), 90 * 8 + 1 + 3);

  auto with = [](const std::string& line) { return replace(kGood, "rho = 5.0", "rho = 5.0\n" + line); };
  EXPECT_EQ(error_of(with("rk4_substeps = 0")), "bad.toml: rk4_substeps: must be an integer in [1, 1e6] (got 0)");
  EXPECT_EQ(error_of(with("rk4_substeps = 2.5")), "bad.toml: rk4_substeps: must be an integer >= 1");
  EXPECT_EQ(error_of(with("rk4_substeps = \"2\"")), "bad.toml: rk4_substeps: must be an integer >= 1");
  EXPECT_EQ(error_of(with("rtol = 0.0")), "bad.toml: rtol: must be > 0 (got 0)");
  EXPECT_EQ(error_of(with("atol = -1e-9")), "bad.toml: atol: must be > 0 (got -1e-09)");
  EXPECT_EQ(error_of(with("rtol = \"tight\"")), "bad.toml: rtol: must be a number");
  EXPECT_EQ(error_of(with("atol = inf")), "bad.toml: atol: must be finite");
  EXPECT_EQ(error_of(with("constraints_at_interval_end = 1")),
            "bad.toml: constraints_at_interval_end: must be true or false");
  EXPECT_EQ(error_of(replace(with("constraints_at_interval_end = true"), "balance = true", "balance = false")),
            "bad.toml: constraints_at_interval_end: needs balance = true (it adds balance rows at the interval ends)");
}

// One rule for the discretization wherever it is set (file, matrix sweep, command line).
TEST(Scenario, SetDiscretizationChecksLikeTheFile) {
  Scenario s = parse_scenario(kGood, "good.toml");
  set_discretization(s, "delta", 0.0125, "--delta");
  EXPECT_EQ(s.delta, 0.0125);
  EXPECT_EQ(s.N_t(), 80);
  EXPECT_EQ(s.N_s(), 100);
  set_discretization(s, "rk4_substeps", 4, "--rk4-substeps");
  EXPECT_EQ(s.integrator_options.rk4_substeps, 4);
  auto error = [&s](const std::string& key, double v, const std::string& where) {
    Scenario t = s;
    try {
      set_discretization(t, key, v, where);
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(t.delta, s.delta);  // unchanged on error
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("delta", 0.03, "--delta"), "--delta: 0.03 does not divide T_t = 1 (within 1e-9 s)");
  EXPECT_EQ(error("delta", -0.025, "--delta"), "--delta: must be > 0 (got -0.025)");
  EXPECT_EQ(error("delta", std::nan(""), "--delta"), "--delta: must be finite (got nan)");
  EXPECT_EQ(error("rk4_substeps", 1.5, "--rk4-substeps"), "--rk4-substeps: must be an integer in [1, 1e6] (got 1.5)");
  EXPECT_EQ(error("rtol", 0, "--rtol"), "--rtol: must be > 0 (got 0)");
  EXPECT_EQ(error("max_steps", 1, "x"),
            "x: unknown discretization key (known: delta, rk4_substeps, rtol, atol, constraints_at_subpoints)");
  EXPECT_EQ(discretization_keys().size(), 5u);
}

// constraints_at_subpoints: an optional integer in [0, 64], carried into every NLP of the approaches.
TEST(ScenarioSubpoints, KeyReachesEveryNlp) {
  const Scenario plain = parse_scenario(kGood, "good.toml");
  EXPECT_EQ(plain.constraints_at_subpoints, 0);
  const Scenario s = parse_scenario(replace(kGood, "rho = 5.0", "rho = 5.0\nconstraints_at_subpoints = 2"), "good.toml");
  EXPECT_EQ(s.constraints_at_subpoints, 2);
  EXPECT_EQ(make_ocp_26(s).constraints_at_subpoints, 2);
  EXPECT_EQ(make_ocp_18(s, s.x_init).constraints_at_subpoints, 2);
  EXPECT_EQ(make_ocp_24(s, s.x_init).constraints_at_subpoints, 2);
  Rk4Integrator rk4;
  // per interval 6 defect + 2 balance rows and 2 sub-points of 3 velocity + 2 balance rows
  EXPECT_EQ(MultipleShootingNlp(make_ocp_26(s), rk4).num_constraints(), 90 * (8 + 2 * 5) + 1 + 3);
  Scenario t = plain;
  set_discretization(t, "constraints_at_subpoints", 3, "--constraints-at-subpoints");
  EXPECT_EQ(t.constraints_at_subpoints, 3);
  auto with = [](const std::string& line) { return replace(kGood, "rho = 5.0", "rho = 5.0\n" + line); };
  EXPECT_EQ(error_of(with("constraints_at_subpoints = -1")),
            "bad.toml: constraints_at_subpoints: must be an integer in [0, 64] (got -1)");
  EXPECT_EQ(error_of(with("constraints_at_subpoints = 65")),
            "bad.toml: constraints_at_subpoints: must be an integer in [0, 64] (got 65)");
  EXPECT_EQ(error_of(with("constraints_at_subpoints = 1.5")),
            "bad.toml: constraints_at_subpoints: must be an integer in [0, 64]");
  EXPECT_EQ(error_of(with("constraints_at_subpoints = true")),
            "bad.toml: constraints_at_subpoints: must be an integer in [0, 64]");
  try {
    set_discretization(t, "constraints_at_subpoints", 0.5, "--constraints-at-subpoints");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--constraints-at-subpoints: must be an integer in [0, 64] (got 0.5)");
  }
}

TEST(Scenario, RejectsAGoalBehindTheRobot) {
  const Scenario s = parse_scenario(kGood, "good.toml");
  // End effector at x_init: x_b + a3 cos(psi) + h1 cos(q1) + h2 cos(q1 + q2) (spec section 2).
  const double x_ee = 9.3647 + 1.0 * std::cos(1.4062) + 0.5 * std::cos(1.4062) + 0.5 * std::cos(1.4062 + M_PI / 2);
  EXPECT_NEAR(initial_ee_x(s), x_ee, 1e-12);
  EXPECT_TRUE(starts_with(error_of(replace(kGood, "goal = 13.0", "goal = 9.0")),
                          "bad.toml: goal: 9 m is behind the robot (the goal must lie ahead of the end effector's "
                          "initial x = 9.117238901 m)"));
  char exact[64];
  std::snprintf(exact, sizeof exact, "goal = %.17g", x_ee);
  EXPECT_NE(error_of(replace(kGood, "goal = 13.0", exact)), "");
  EXPECT_EQ(error_of(replace(kGood, "goal = 13.0", "goal = 9.2")), "");
  EXPECT_THROW(check_goal(s, 5.0, "--goal"), std::invalid_argument);
  EXPECT_NO_THROW(check_goal(s, 14.0, "--goal"));
}

TEST(Scenario, RejectsAnInitialStateOutsideItsBounds) {
  EXPECT_EQ(error_of(replace(kGood, "q = [9.3647, 1.4062,", "q = [9.3647, 3.0,")),
            "bad.toml: initial.q: q1 = 3 lies outside its bounds [-0.7853981634, 2.827433388]");
  EXPECT_EQ(error_of(replace(kGood, "q = [9.3647,", "q = [-0.5,")),
            "bad.toml: initial.q: x_b = -0.5 lies outside its bounds [0, inf]");
  EXPECT_EQ(error_of(replace(kGood, "qd = [0.0, 0.0, 0.0]", "qd = [0.0, 0.0, 6.0]")),
            "bad.toml: initial.qd: q2_dot = 6 lies outside its bounds [-5, 5]");
}

TEST(Scenario, LoadNamesTheFileAndResolvesNames) {
  const std::string dir = std::filesystem::temp_directory_path() / ("tb_test_scenario_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/broken.toml";
  {
    std::ofstream f(path);
    f << replace(kGood, "delta = 0.025", "delta = 0.3");
  }
  try {
    load_scenario(path);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), path + ": delta: 0.3 does not divide T_t = 1 (within 1e-9 s)");
  }
  // A robot file next to the scenario is found by its relative path.
  std::filesystem::copy_file(source_dir() + "/problem/robots/paper-mm.toml", dir + "/my-robot.toml",
                             std::filesystem::copy_options::overwrite_existing);
  {
    std::ofstream f(path);
    f << replace(kGood, "robot = \"paper-mm\"", "robot = \"my-robot.toml\"");
  }
  EXPECT_EQ(load_scenario(path).robot.name, "paper-mm");
  std::filesystem::remove_all(dir);

  EXPECT_TRUE(starts_with(resolve_scenario_path("paper-a2"), source_dir()));
  try {
    load_scenario("no-such-scenario");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(starts_with(e.what(), "no-such-scenario: no such scenario file or built-in scenario (built-in: "
                                      "aggressive-c1-s1, "));
  }
}

// ---- the NLPs of the approaches (spec section 7) ----

struct Dims {
  int n, m;
};
Dims dims(const OcpSpec& spec) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(spec, rk4);
  return {nlp.num_variables(), nlp.num_constraints()};
}

TEST(Ocp, PaperDimensions) {
  const Scenario s = load_scenario("paper-a2");
  const Vec6 x_rel = (Vec6() << 9.9, 1.0, 0.5, 0.5, 2.0, 2.0).finished();
  // The paper's section 5: w_t in R^366, w_s in R^456, w in R^816.
  // Constraints: 6 defects + 2 balance rows per interval, + 1 ballistic row, + 3 rows qd_N = 0.
  EXPECT_EQ(dims(make_ocp_26(s)).n, 816);
  EXPECT_EQ(dims(make_ocp_26(s)).m, 90 * 8 + 1 + 3);
  EXPECT_EQ(dims(make_ocp_22(s)).n, 366);
  EXPECT_EQ(dims(make_ocp_22(s)).m, 40 * 8 + 1);
  EXPECT_EQ(dims(make_ocp_24(s, x_rel)).n, 456);
  EXPECT_EQ(dims(make_ocp_24(s, x_rel)).m, 50 * 8 + 3);
  EXPECT_EQ(dims(make_ocp_18(s, x_rel)).n, 366);
  EXPECT_EQ(dims(make_ocp_18(s, x_rel)).m, 40 * 8);
  EXPECT_EQ(dims(make_ocp_20(s, x_rel)).n, 456);
  EXPECT_EQ(dims(make_ocp_20(s, x_rel)).m, 50 * 8 + 3);
  EXPECT_EQ(dims(make_ocp_14(s)).n, 6);
  EXPECT_EQ(dims(make_ocp_14(s)).m, 1);
  // Without the balance constraint the 2 rows per interval go.
  EXPECT_EQ(dims(make_ocp_26(load_scenario("paper-a2-torque70-nobalance"))).m, 90 * 6 + 1 + 3);
  // T_t = 2 s: w in R^1176 (paper section 5.5).
  EXPECT_EQ(dims(make_ocp_26(load_scenario("aggressive-c1-s1"))).n, 1176);
}

TEST(Ocp, FlagsOfEachNlp) {
  const Scenario s = load_scenario("paper-a2");
  const Vec6 x_rel = (Vec6() << 9.9, 1.0, 0.5, 0.5, 2.0, 2.0).finished();
  const Mat3 W = Eigen::Vector3d(1.0 / (0.5 * 0.5), 1.0, 1.0).asDiagonal();

  const OcpSpec o14 = make_ocp_14(s);
  EXPECT_EQ(o14.name, "(14)");
  EXPECT_TRUE(o14.phases.empty());
  EXPECT_EQ(o14.release_knot, 0);
  EXPECT_FALSE(o14.x_init.has_value());
  EXPECT_FALSE(o14.x_final.has_value());
  EXPECT_FALSE(o14.zero_final_velocity);
  EXPECT_EQ(o14.rho, 0.0);
  EXPECT_DOUBLE_EQ(o14.bounds.x_max(0), 10.0 - 0.6 / 2);  // x_b <= 10 - d_b/2, only in (14)
  EXPECT_DOUBLE_EQ(o14.x_goal, 13.0);

  const OcpSpec o18 = make_ocp_18(s, x_rel);
  EXPECT_EQ(o18.phases.size(), 1u);
  EXPECT_EQ(o18.phases[0].intervals, 40);
  EXPECT_TRUE(o18.phases[0].loaded);
  EXPECT_EQ(*o18.x_init, s.x_init);
  EXPECT_EQ(*o18.x_final, x_rel);
  EXPECT_FALSE(o18.release_knot.has_value());
  EXPECT_FALSE(o18.zero_final_velocity);
  EXPECT_EQ(o18.rho, 0.0);
  EXPECT_TRUE(std::isinf(o18.bounds.x_max(0)));

  const OcpSpec o20 = make_ocp_20(s, x_rel);
  EXPECT_EQ(o20.phases[0].intervals, 50);
  EXPECT_FALSE(o20.phases[0].loaded);
  EXPECT_EQ(*o20.x_init, x_rel);
  EXPECT_TRUE(o20.zero_final_velocity);
  EXPECT_FALSE(o20.release_knot.has_value());
  EXPECT_EQ(o20.rho, 0.0);

  const OcpSpec o22 = make_ocp_22(s);
  EXPECT_TRUE(o22.phases[0].loaded);
  EXPECT_EQ(o22.release_knot, 40);
  EXPECT_EQ(*o22.x_init, s.x_init);
  EXPECT_FALSE(o22.zero_final_velocity);
  EXPECT_EQ(o22.rho, 5.0);

  const OcpSpec o24 = make_ocp_24(s, x_rel);
  EXPECT_FALSE(o24.phases[0].loaded);
  EXPECT_EQ(*o24.x_init, x_rel);
  EXPECT_TRUE(o24.zero_final_velocity);
  EXPECT_EQ(o24.rho, 5.0);

  const OcpSpec o26 = make_ocp_26(s);
  EXPECT_EQ(o26.num_intervals(), 90);
  EXPECT_EQ(o26.release_knot, 40);
  EXPECT_TRUE(o26.zero_final_velocity);
  EXPECT_EQ(o26.rho, 5.0);
  EXPECT_TRUE(o26.loaded_at(39));   // loaded for i < k
  EXPECT_FALSE(o26.loaded_at(40));  // unloaded from the release knot on
  EXPECT_DOUBLE_EQ(o26.time_at(40), 1.0);

  for (const OcpSpec* o : {&o14, &o18, &o20, &o22, &o24, &o26}) {
    SCOPED_TRACE(o->name);
    EXPECT_TRUE(o->W.isApprox(W));
    EXPECT_TRUE(o->R.isIdentity());
    EXPECT_TRUE(o->balance);
    EXPECT_DOUBLE_EQ(o->bounds.u_max(1), 39.0);
  }
  EXPECT_FALSE(make_ocp_26(load_scenario("paper-a2-torque70-nobalance")).balance);
  EXPECT_EQ(make_ocp_26(load_scenario("aggressive-c1-s2")).rho, 1000.0);

  // (26): x_0 fixed to x_init through equal variable bounds.
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(o26, rk4);
  Eigen::VectorXd wl(nlp.num_variables()), wu(nlp.num_variables()), gl(nlp.num_constraints()),
      gu(nlp.num_constraints());
  nlp.bounds(wl, wu, gl, gu);
  EXPECT_EQ(wl.head<6>(), s.x_init);
  EXPECT_EQ(wu.head<6>(), s.x_init);
}

}  // namespace
}  // namespace tb::test_scenario
