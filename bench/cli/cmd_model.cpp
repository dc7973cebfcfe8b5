// `throwbench model`: parses a state and an input, prints bench/lib/model_report.hpp's JSON object.
#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/model_report.hpp"

namespace tb::cli {
namespace {

using json = nlohmann::ordered_json;

// Bad input: the message names the option and is printed as one line.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// One finite number; `what` ("q1: ") says which entry of a list it is.
double parse_number(const std::string& option, std::string text, const std::string& what = "") {
  const auto b = text.find_first_not_of(" \t"), e = text.find_last_not_of(" \t");
  text = b == std::string::npos ? "" : text.substr(b, e - b + 1);
  if (!text.empty() && text[0] == '+') text.erase(0, 1);  // from_chars does not take a leading '+'
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    throw UsageError(option + ": " + what + "'" + text + "' is not a number");
  if (!std::isfinite(v)) throw UsageError(option + ": " + what + "must be finite (got '" + text + "')");
  return v;
}

// "a,b,c" -> exactly names.size() finite numbers.
std::vector<double> parse_list(const std::string& option, const std::string& text,
                               const std::vector<std::string>& names) {
  std::vector<std::string> items;
  std::string::size_type start = 0;
  for (;;) {
    const auto comma = text.find(',', start);
    items.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::string expected;
  for (const auto& n : names) expected += (expected.empty() ? "" : ",") + n;
  if (items.size() != names.size())
    throw UsageError(option + ": expected " + std::to_string(names.size()) + " comma-separated numbers (" +
                     expected + "), got " + std::to_string(items.size()) + " ('" + text + "')");
  std::vector<double> v;
  for (std::size_t i = 0; i < items.size(); ++i) v.push_back(parse_number(option, items[i], names[i] + ": "));
  return v;
}

const char* kModelFooter = R"(
Evaluates the robot model (model specification sections 2-5) at the state x and input u on the
ground (z_b = theta_y = 0) and prints ONE JSON object (one line; --pretty: one key per line):
  robot, loaded, x, u  the inputs (robot name; u with 'hold' resolved)
  B        inertia matrix B(q), 5x5 nested rows, q = (x_b, z_b, theta_y, q1, q2) (paper eq. 3)
  n        n(q, qd) = C(q, qd) qd + dV/dq, 5 entries (eq. 3)
  M        reduced inertia Q_r B Q_r^T, 3x3 (eq. 5)
  qdd_r    reduced accelerations (xdd_b, q1dd, q2dd) = M^-1 (E u - m) (eq. 5)
  lambda   contact reaction (lambda_z [N], lambda_theta [N m]) (eq. 6)
  mu_r, mu_f  balance margins, both >= 0 when balanced (eq. 10)
  zmp      ZMP x relative to the driving-wheel contact, lambda_theta / lambda_z (eq. 13)
  p_e, v_e end-effector position and velocity (eq. 15)
  ballistic  {t_f, x_land[, residual = x_land - goal]} of a ball released at x (eqs. 1-2, 16)
  params   the robot's parameters by the spec's symbol names
Quantities that are undefined at x (e.g. t_f with the end effector below the ground) print as null.
Exit status: 0 success; 2 bad input (one-line error on stderr naming the option or the robot file's key).
Example (the paper's initial state, arm held against gravity):
  throwbench model --x 9.3647,1.4062,1.5707963267948966,0,0,0 --u hold --loaded 1)";

}  // namespace

int run_model(const std::vector<std::string>& args) {
  CLI::App app{"throwbench model: evaluate the robot model at one state and input, print JSON", "throwbench model"};
  std::string robot_arg = "paper-mm", x_arg, u_arg, loaded_arg = "1", goal_arg;
  bool pretty = false;
  app.add_option("--robot", robot_arg, "robot file (TOML) or built-in robot name (problem/robots/<name>.toml)")
      ->type_name("FILE|NAME")
      ->capture_default_str();
  app.add_option("--x", x_arg, "state xb,q1,q2,xbd,q1d,q2d [m, rad, rad, m/s, rad/s, rad/s]")
      ->type_name("LIST")
      ->required();
  app.add_option("--u", u_arg,
                 "input uw,u1,u2 [N m], or 'hold': u_w = 0 and the arm torques that cancel gravity at q")
      ->type_name("LIST|hold")
      ->required();
  app.add_option("--loaded", loaded_arg, "1: with the payload m_p at the end effector; 0: without")
      ->type_name("0|1")
      ->capture_default_str();
  app.add_option("--goal", goal_arg, "goal x [m]: also print the ballistic residual x_land - goal")->type_name("X");
  app.add_flag("--pretty", pretty, "one key per line");
  app.footer(kModelFooter);

  if (const std::optional<int> rc = parse_args(app, args, "throwbench model")) return *rc;

  try {
    bool loaded;
    if (loaded_arg == "1")
      loaded = true;
    else if (loaded_arg == "0")
      loaded = false;
    else
      throw UsageError("--loaded: expected 0 or 1, got '" + loaded_arg + "'");
    const std::vector<double> xv = parse_list("--x", x_arg, {"xb", "q1", "q2", "xbd", "q1d", "q2d"});
    std::optional<double> goal;
    if (app.count("--goal")) goal = parse_number("--goal", goal_arg);
    RobotParams p;
    try {
      p = load_robot(resolve_robot_path(robot_arg));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--robot: ") + e.what());
    }

    Vec6 x;
    for (int i = 0; i < 6; ++i) x(i) = xv[i];
    Vec3 u;
    if (u_arg == "hold") {
      u = holding_input(p, x, loaded);
    } else {
      const std::vector<double> uv = parse_list("--u", u_arg, {"uw", "u1", "u2"});
      u << uv[0], uv[1], uv[2];
    }
    const json out = model_report(p, x, u, loaded, goal);
    if (pretty) {
      std::string text = "{\n";
      for (auto it = out.begin(); it != out.end(); ++it)
        text += "  " + json(it.key()).dump() + ": " + it.value().dump() + (std::next(it) == out.end() ? "\n" : ",\n");
      std::cout << text << "}" << std::endl;
    } else {
      std::cout << out.dump() << std::endl;
    }
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench model: " << one_line(e.what()) << "\n";
    return 2;
  }
}

}  // namespace tb::cli
