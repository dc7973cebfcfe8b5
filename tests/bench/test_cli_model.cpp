// `throwbench model` (bench/cli/cmd_model.cpp): the JSON it prints carries the model's values, and
// bad input gives exit status 2 with one line on stderr naming the option.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"
#include "problem/model/model.hpp"

namespace tb {
namespace test_cli_model {

// A temporary file name of this process (test binaries of several builds may run at once).
std::string temp_path(const std::string& stem) {
  return (std::filesystem::temp_directory_path() / (stem + "_" + std::to_string(::getpid()) + ".toml")).string();
}

struct CliRun {
  int status;
  std::string out, err;
};

CliRun run(const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int status = cli::run_model(args);
  CliRun r{status, "", ""};
  r.out = testing::internal::GetCapturedStdout();
  r.err = testing::internal::GetCapturedStderr();
  return r;
}

nlohmann::json parse_one_object(const std::string& out) {
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;  // one JSON object, one line
  return nlohmann::json::parse(out);
}

const std::string kPaperX = "9.3647,1.4062,1.5707963267948966,0,0,0";

/// Statics of the loaded robot at rest on the ground (theta_y = 0), from masses and lever arms alone: the
/// horizontal positions of the bodies' centres of mass relative to the driving-wheel contact (spec section
/// 2), the joint torques that hold the arm (u_i = dV/dq_i: each weight times its horizontal lever arm from
/// the joint), the ground's normal force (the weight) and its moment about the contact (the weights'
/// moments, spec section 3).
struct HandStatics {
  double u1, u2, lambda_z, lambda_theta;
};
HandStatics hand_statics(const RobotParams& p, double q1, double q2) {
  const double c1 = std::cos(q1), c12 = std::cos(q1 + q2);
  const double x_shoulder = p.a3 * std::cos(p.psi);
  const double x_link1 = x_shoulder + p.c1 * c1;
  const double x_elbow = x_shoulder + p.h1 * c1;
  const double x_link2 = x_elbow + p.c2 * c12;
  const double x_ball = x_elbow + p.h2 * c12;
  HandStatics s{};
  s.u2 = p.g * (p.m2 * p.c2 + p.m_p * p.h2) * c12;
  s.u1 = p.g * (p.m1 * p.c1 * c1 + (p.m2 + p.m_p) * p.h1 * c1) + s.u2;
  s.lambda_z = p.g * (p.m_b + p.m1 + p.m2 + p.m_p);
  s.lambda_theta = p.g * (p.m_b * p.c_bx + p.m1 * x_link1 + p.m2 * x_link2 + p.m_p * x_ball);
  return s;
}

TEST(CliModel, PaperInitialStateHeldAgainstGravity) {
  const CliRun r = run({"--x", kPaperX, "--u", "hold", "--loaded", "1", "--goal", "12"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const auto j = parse_one_object(r.out);
  for (const char* key : {"B", "n", "M", "qdd_r", "lambda", "mu_r", "mu_f", "zmp", "p_e", "v_e", "ballistic", "params"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["robot"], "paper-mm");
  // Statics at the paper's start (spec sections 3-4), derived by hand: the weight of 58 kg on the ground,
  // the ZMP at the centre of mass, the holding torques of the weights' lever arms.
  const RobotParams p = paper_robot();
  const HandStatics h = hand_statics(p, 1.4062, M_PI / 2);
  EXPECT_NEAR(h.lambda_z, 58.0 * 9.81, 1e-12);
  EXPECT_NEAR(j["lambda"][0].get<double>(), h.lambda_z, 1e-10);
  EXPECT_NEAR(j["lambda"][1].get<double>(), h.lambda_theta, 1e-10);
  EXPECT_NEAR(j["zmp"].get<double>(), h.lambda_theta / h.lambda_z, 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["qdd_r"][i].get<double>(), 0.0, 1e-12);
  EXPECT_EQ(j["u"][0].get<double>(), 0.0);  // nothing pulls the base along at rest
  EXPECT_NEAR(j["u"][1].get<double>(), h.u1, 1e-10);
  EXPECT_NEAR(j["u"][2].get<double>(), h.u2, 1e-10);
  EXPECT_NEAR(j["mu_r"].get<double>(), h.lambda_theta - p.p_r * h.lambda_z, 1e-10);
  EXPECT_NEAR(j["mu_f"].get<double>(), p.p_f * h.lambda_z - h.lambda_theta, 1e-10);
  // Orders of magnitude as a reader checks them: the ball's arm (-0.25 m) nearly cancels link 1's
  // (+0.20 m), so the ZMP sits 2 mm behind the wheel; the elbow holds m2 c2 + m_p h2 = 2 kg m on a
  // link 2 pointing back, 9 degrees above the horizontal.
  EXPECT_NEAR(j["zmp"].get<double>(), -0.0022, 1e-4);
  EXPECT_NEAR(j["u"][2].get<double>(), -19.35, 0.01);
  // Nested 5x5 rows equal to the model's B.
  const Vec3 q_r(9.3647, 1.4062, M_PI / 2);
  const Mat5 B = mass_matrix<double>(p, full_q<double>(q_r), true);
  ASSERT_EQ(j["B"].size(), 5u);
  for (int r = 0; r < 5; ++r) {
    ASSERT_EQ(j["B"][r].size(), 5u);
    for (int c = 0; c < 5; ++c) EXPECT_EQ(j["B"][r][c].get<double>(), B(r, c));
  }
  EXPECT_EQ(j["B"][0][0].get<double>(), 58.0);
  // At rest the ball would drop from p_e: x_land = x0, t_f = sqrt(2 z0 / g).
  const Vec2 pe = ee_position<double>(p, q_r);
  EXPECT_EQ(j["p_e"][0].get<double>(), pe(0));
  EXPECT_EQ(j["p_e"][1].get<double>(), pe(1));
  EXPECT_NEAR(j["ballistic"]["t_f"].get<double>(), std::sqrt(2 * pe(1) / 9.81), 1e-14);
  EXPECT_NEAR(j["ballistic"]["x_land"].get<double>(), pe(0), 1e-14);
  EXPECT_NEAR(j["ballistic"]["residual"].get<double>(), pe(0) - 12.0, 1e-14);
  // Every spec symbol, by name.
  ASSERT_EQ(j["params"].size(), robot_param_names().size());
  for (const std::string& name : robot_param_names()) EXPECT_EQ(j["params"][name].get<double>(), robot_param(p, name));
}

TEST(CliModel, HoldingTorquesOfTheAggressiveStartsFromLeverArms) {
  // C1 stretched down, C2 stretched forward, C3 stretched up (spec section 7), loaded, at rest.
  const RobotParams p = paper_robot();
  for (const double q1 : {-M_PI / 4, 0.0, M_PI / 2}) {
    SCOPED_TRACE(q1);
    char x[96];
    std::snprintf(x, sizeof x, "9.3647,%.17g,0,0,0,0", q1);
    const CliRun r = run({"--x", x, "--u", "hold", "--loaded", "1"});
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = parse_one_object(r.out);
    const HandStatics h = hand_statics(p, q1, 0.0);
    EXPECT_NEAR(j["u"][1].get<double>(), h.u1, 1e-10);
    EXPECT_NEAR(j["u"][2].get<double>(), h.u2, 1e-10);
    EXPECT_NEAR(j["lambda"][0].get<double>(), h.lambda_z, 1e-10);
    EXPECT_NEAR(j["lambda"][1].get<double>(), h.lambda_theta, 1e-10);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["qdd_r"][i].get<double>(), 0.0, 1e-12);
  }
  // Stretched up, the arm's weights lie on the vertical through both joints: no holding torque.
  EXPECT_NEAR(hand_statics(p, M_PI / 2, 0.0).u1, 0.0, 1e-12);
  EXPECT_NEAR(hand_statics(p, M_PI / 2, 0.0).u2, 0.0, 1e-12);
}

TEST(CliModel, MovingUnloadedStateMatchesTheModel) {
  const RobotParams p = paper_robot();
  Vec6 x;
  x << 9.5, 0.3, 0.4, 0.5, 2.0, -1.5;
  const Vec3 u(2.0, 10.0, -5.0);
  const CliRun r = run({"--x", "9.5,0.3,0.4,0.5,2,-1.5", "--u", "2,10,-5", "--loaded", "0"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = parse_one_object(r.out);
  EXPECT_EQ(j["loaded"], false);
  const auto gd = ground_dynamics<double>(p, x, u, false);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(j["qdd_r"][i].get<double>(), gd.qdd_r(i));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(j["M"][i][k].get<double>(), gd.M(i, k));
  }
  EXPECT_EQ(j["lambda"][0].get<double>(), gd.lambda(0));
  EXPECT_EQ(j["lambda"][1].get<double>(), gd.lambda(1));
  EXPECT_NE(gd.lambda(0), p.total_mass(false) * p.g);  // moving: not the weight
  const Vec2 mu = balance_margins<double>(p, x, u, false);
  EXPECT_EQ(j["mu_r"].get<double>(), mu(0));
  EXPECT_EQ(j["mu_f"].get<double>(), mu(1));
  const Vec5 n = bias_forces<double>(p, full_q<double>(x.head<3>().eval()), full_q<double>(x.tail<3>().eval()), false);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(j["n"][i].get<double>(), n(i));
  const auto b = ballistic<double>(p, x);
  EXPECT_EQ(j["v_e"][0].get<double>(), b.v0(0));
  EXPECT_EQ(j["v_e"][1].get<double>(), b.v0(1));
  EXPECT_EQ(j["ballistic"]["t_f"].get<double>(), b.t_f);
  EXPECT_EQ(j["ballistic"]["x_land"].get<double>(), b.x_land);
  EXPECT_FALSE(j["ballistic"].contains("residual"));  // no --goal
}

TEST(CliModel, RobotFromAFileAndPretty) {
  const std::string path = temp_path("throwbench_cli_model_robot");
  {
    std::ifstream in(resolve_robot_path("paper-mm"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("m_p  = 3.0"), 10, "m_p  = 5.0");
    text.replace(text.find("name = \"paper-mm\""), 17, "name = \"heavy-ball\"");
    std::ofstream(path) << text;
  }
  const CliRun r = run({"--robot", path, "--x", kPaperX, "--u", "0,0,0", "--pretty"});
  std::filesystem::remove(path);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["robot"], "heavy-ball");
  EXPECT_EQ(j["params"]["m_p"].get<double>(), 5.0);
  EXPECT_EQ(j["loaded"], true);  // the default
  EXPECT_EQ(j["B"][0][0].get<double>(), 60.0);
  EXPECT_GT(std::count(r.out.begin(), r.out.end(), '\n'), 10);
}

TEST(CliModel, UndefinedValuesPrintAsNull) {
  // Arm hanging down, at rest: the end effector is below the ground (z0 < 0), no flight time.
  const CliRun r = run({"--x", "9,-1.5707963267948966,0,0,0,0", "--u", "0,0,0"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = parse_one_object(r.out);
  EXPECT_LT(j["p_e"][1].get<double>(), 0.0);
  EXPECT_TRUE(j["ballistic"]["t_f"].is_null());
}

TEST(CliModel, HelpDocumentsEveryOption) {
  const CliRun r = run({"--help"});
  EXPECT_EQ(r.status, 0);
  for (const char* s : {"--robot", "--x", "--u", "--loaded", "--goal", "--pretty", "hold", "lambda", "ballistic", "params"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

struct BadCase {
  std::vector<std::string> args;
  std::string message;  // exact stderr line
};

TEST(CliModel, BadInputExitsWithStatus2AndOneLineNamingTheOption) {
  const std::vector<BadCase> cases = {
      {{"--x", "1,2,3", "--u", "0,0,0"},
       "throwbench model: --x: expected 6 comma-separated numbers (xb,q1,q2,xbd,q1d,q2d), got 3 ('1,2,3')"},
      {{"--x", "1,2,3,4,5,6,7", "--u", "0,0,0"},
       "throwbench model: --x: expected 6 comma-separated numbers (xb,q1,q2,xbd,q1d,q2d), got 7 ('1,2,3,4,5,6,7')"},
      {{"--x", "1,2,3,4,5,abc", "--u", "0,0,0"}, "throwbench model: --x: q2d: 'abc' is not a number"},
      {{"--x", "1,,3,4,5,6", "--u", "0,0,0"}, "throwbench model: --x: q1: '' is not a number"},
      {{"--x", "1,2,3,4,5,nan", "--u", "0,0,0"}, "throwbench model: --x: q2d: must be finite (got 'nan')"},
      {{"--x", "1,2,3,4,5,6", "--u", "0,0"},
       "throwbench model: --u: expected 3 comma-separated numbers (uw,u1,u2), got 2 ('0,0')"},
      {{"--x", "1,2,3,4,5,6", "--u", "0,1e,0"}, "throwbench model: --u: u1: '1e' is not a number"},
      {{"--x", "1,2,3,4,5,6", "--u", "0,0,0", "--loaded", "yes"}, "throwbench model: --loaded: expected 0 or 1, got 'yes'"},
      {{"--x", "1,2,3,4,5,6", "--u", "0,0,0", "--goal", "far"}, "throwbench model: --goal: 'far' is not a number"},
      {{"--x", "1,2,3,4,5,6"}, "throwbench model: --u is required (see --help)"},
      {{"--x", "1,2,3,4,5,6", "--u", "0,0,0", "--robot", "no-such-robot"},
       "throwbench model: --robot: no-such-robot: no such robot file or built-in robot (built-in: paper-mm)"},
  };
  for (const BadCase& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.status, 2) << c.message;
    EXPECT_EQ(r.out, "") << c.message;
    EXPECT_EQ(r.err, c.message + "\n");
  }
  // CLI11's own errors (unknown option, stray argument) also: status 2, one line naming it.
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--x", "1,2,3,4,5,6", "--u", "0,0,0", "--frobnicate"}, {"--x", "1,2,3,4,5,6", "--u", "0,0,0", "extra"}}) {
    const CliRun r = run(args);
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(args.back()), std::string::npos) << r.err;
  }
}

TEST(CliModel, BadRobotFileExitsWithStatus2NamingFileAndKey) {
  const std::string path = temp_path("throwbench_cli_model_bad");
  {
    std::ifstream in(resolve_robot_path("paper-mm"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("m1   = 3.0"), 10, "m1   = -3.0");
    std::ofstream(path) << text;
  }
  const CliRun r = run({"--robot", path, "--x", kPaperX, "--u", "0,0,0"});
  std::filesystem::remove(path);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "throwbench model: --robot: " + path + ": m1: must be > 0 (got -3)\n");
}

}  // namespace test_cli_model
}  // namespace tb
