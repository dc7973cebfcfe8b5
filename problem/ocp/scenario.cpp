#include "problem/ocp/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "problem/common/text.hpp"
#include "problem/common/toml_reader.hpp"
#include "problem/model/model.hpp"

namespace tb {

namespace {

namespace fs = std::filesystem;

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

Vec3 vec3(const TomlReader& r, const std::string& key) {
  const std::vector<double> v = r.numbers(key, 3);
  return Vec3(v[0], v[1], v[2]);
}

const char* kQNames[3] = {"x_b", "q1", "q2"};
const char* kQdNames[3] = {"x_b_dot", "q1_dot", "q2_dot"};
const char* kUNames[3] = {"u_w", "u1", "u2"};

// Number of intervals of length delta in T, or -1 when delta does not divide T (within 1e-9 s), or -2
// when there would be more than kMaxIntervals (checked before the conversion to int: a huge count is no int).
int divide(double T, double delta) {
  const double n = std::round(T / delta);
  if (n > kMaxIntervals) return -2;
  if (!(n >= 1) || std::abs(n * delta - T) > 1e-9) return -1;
  return static_cast<int>(n);
}

// The interval count of one phase; a scenario that passed its checks never throws here.
int checked_count(double T, double delta, const char* what) {
  const double n = std::round(T / delta);
  if (!(n >= 0 && n <= kMaxIntervals))
    throw std::invalid_argument(std::string(what) + " / delta = " + num(T / delta) +
                                " intervals: not a count in [0, " + std::to_string(kMaxIntervals) + "]");
  return static_cast<int>(n);
}

std::string scenarios_dir() { return source_dir() + "/problem/scenarios"; }

}  // namespace

const std::vector<std::string>& discretization_keys() {
  static const std::vector<std::string> keys{"delta", "rk4_substeps", "rtol", "atol", "constraints_at_subpoints"};
  return keys;
}

void set_discretization(Scenario& s, const std::string& key, double value, const std::string& where) {
  auto fail = [&where](const std::string& reason) { throw std::invalid_argument(where + ": " + reason); };
  if (!std::isfinite(value)) fail("must be finite (got " + num(value) + ")");
  if (key == "delta") {
    if (!(value > 0)) fail("must be > 0 (got " + num(value) + ")");
    // The horizon is T_t + T_s in whole intervals of one delta (throwing, then stopping, spec section 7).
    for (const auto& [T, what] : {std::pair{s.T_t, "T_t"}, std::pair{s.T_s, "T_s"}}) {
      const int n = divide(T, value);
      if (n == -2)
        fail(num(value) + " gives " + num(std::round(T / value)) + " intervals in " + what + " = " + num(T) +
             ", more than the limit of " + std::to_string(kMaxIntervals));
      if (n < 0) fail(num(value) + " does not divide " + what + " = " + num(T) + " (within 1e-9 s)");
    }
    s.delta = value;
  } else if (key == "rk4_substeps") {
    if (value != std::round(value) || value < 1 || value > 1e6)
      fail("must be an integer in [1, 1e6] (got " + num(value) + ")");
    s.integrator_options.rk4_substeps = static_cast<int>(value);
  } else if (key == "rtol" || key == "atol") {
    if (!(value > 0)) fail("must be > 0 (got " + num(value) + ")");
    (key == "rtol" ? s.integrator_options.rtol : s.integrator_options.atol) = value;
  } else if (key == "constraints_at_subpoints") {
    if (value != std::round(value) || value < 0 || value > 64)
      fail("must be an integer in [0, 64] (got " + num(value) + ")");
    s.constraints_at_subpoints = static_cast<int>(value);
  } else {
    fail("unknown discretization key (known: delta, rk4_substeps, rtol, atol, constraints_at_subpoints)");
  }
  check_size(s, where);
}

int Scenario::N_t() const { return checked_count(T_t, delta, "T_t"); }
int Scenario::N_s() const { return checked_count(T_s, delta, "T_s"); }

double estimated_nlp_bytes(const Scenario& s) {
  const double intervals = std::round(s.T_t / s.delta) + std::round(s.T_s / s.delta);
  const double balance = s.balance ? 2 : 0;
  const double rows_on_9 =
      balance * (1 + (s.constraints_at_interval_end ? 1 : 0)) + s.constraints_at_subpoints * (3 + balance);
  const double nonzeros = 6 * 15 + rows_on_9 * 9 + 45;
  return 240.0 * nonzeros * intervals;
}

void check_size(const Scenario& s, const std::string& where) {
  const double intervals = std::round(s.T_t / s.delta) + std::round(s.T_s / s.delta);
  if (!(intervals <= kMaxIntervals))
    throw std::invalid_argument(where + ": (T_t + T_s) / delta = " + num(intervals) + " intervals, more than the limit of " +
                                std::to_string(kMaxIntervals));
  const double bytes = estimated_nlp_bytes(s);
  if (!(bytes <= kMaxNlpBytes))
    throw std::invalid_argument(where + ": the NLP would need about " + num(std::round(bytes / (1 << 20))) +
                                " MiB (" + num(intervals) + " intervals, " + std::to_string(s.constraints_at_subpoints) +
                                " sub-points each), more than the limit of " +
                                num(kMaxNlpBytes / (1 << 20)) + " MiB");
}

double initial_ee_x(const Scenario& s) {
  return ee_position<double>(s.robot, s.x_init.head<3>().eval())(0);
}

void check_goal(const Scenario& s, double goal, const std::string& where) {
  if (!std::isfinite(goal)) throw std::invalid_argument(where + ": must be finite (got " + num(goal) + ")");
  const double x_ee = initial_ee_x(s);
  if (!(goal > x_ee))
    throw std::invalid_argument(where + ": " + num(goal) + " m is behind the robot (the goal must lie ahead of the " +
                                "end effector's initial x = " + num(x_ee) + " m)");
}

std::vector<std::string> scenario_names() { return toml_stems(scenarios_dir()); }

std::string resolve_scenario_path(const std::string& name_or_path) {
  if (fs::is_regular_file(name_or_path)) return name_or_path;
  const std::string builtin = scenarios_dir() + "/" + name_or_path + ".toml";
  if (name_or_path.find('/') == std::string::npos && fs::is_regular_file(builtin)) return builtin;
  std::string known;
  for (const auto& n : scenario_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument(name_or_path + ": no such scenario file or built-in scenario (built-in: " + known + ")");
}

Scenario parse_scenario(std::string_view toml_text, const std::string& source) {
  const toml::table tbl = parse_toml(toml_text, source);
  Scenario s;
  s.source = source;
  s.name = fs::path(source).stem().string();

  const TomlReader top(tbl, source);
  top.only({"description", "robot", "approach", "goal", "balance", "T_t", "T_s", "delta", "rho", "bounds", "initial",
            "constraints_at_interval_end", "constraints_at_subpoints", "rk4_substeps", "rtol", "atol"});
  if (top.has("description")) (void)top.string("description");

  // Robot: a built-in name or a file, relative paths first against the scenario's folder.
  const std::string robot = top.string("robot");
  try {
    const fs::path beside = fs::path(source).parent_path() / robot;
    s.robot = load_robot(fs::path(robot).is_relative() && fs::is_regular_file(beside) ? beside.string()
                                                                                       : resolve_robot_path(robot));
  } catch (const std::invalid_argument& e) {
    top.fail("robot", e.what());
  }

  const long approach = top.integer("approach");
  if (approach < 0 || approach > 2) top.fail("approach", "must be 0, 1 or 2 (got " + std::to_string(approach) + ")");
  s.approach = static_cast<int>(approach);

  s.T_t = top.finite("T_t");
  if (!(s.T_t > 0)) top.fail("T_t", "must be > 0 (got " + num(s.T_t) + ")");
  s.T_s = top.finite("T_s");
  if (!(s.T_s > 0)) top.fail("T_s", "must be > 0 (got " + num(s.T_s) + ")");
  // The discretization: delta (required), the integrator settings (optional), one rule with the CLI's.
  for (const std::string& key : discretization_keys()) {
    if (key != "delta" && !top.has(key)) continue;
    const double v = key == "rk4_substeps"               ? static_cast<double>(top.integer(key, "must be an integer >= 1"))
                     : key == "constraints_at_subpoints" ? static_cast<double>(top.integer(key, "must be an integer in [0, 64]"))
                                                         : top.finite(key);
    try {
      set_discretization(s, key, v, key);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(source + ": " + e.what());
    }
  }
  s.rho = top.finite("rho");
  if (!(s.rho >= 0)) top.fail("rho", "must be >= 0 (got " + num(s.rho) + ")");
  s.balance = top.boolean("balance");
  if (top.has("constraints_at_interval_end")) {
    s.constraints_at_interval_end = top.boolean("constraints_at_interval_end");
    if (s.constraints_at_interval_end && !s.balance)
      top.fail("constraints_at_interval_end", "needs balance = true (it adds balance rows at the interval ends)");
  }

  // [bounds]: q_min/q_max on (x_b, q1, q2), symmetric |qd| <= qd_max, |u| <= u_max (paper (28), (29)).
  const TomlReader b = top.table("bounds");
  b.only({"name", "q_min", "q_max", "qd_max", "u_max"});
  s.bounds_name = b.string("name");
  const Vec3 q_min = vec3(b, "q_min"), q_max = vec3(b, "q_max"), qd_max = vec3(b, "qd_max"), u_max = vec3(b, "u_max");
  for (int j = 0; j < 3; ++j) {
    if (!(q_min(j) <= q_max(j)))
      b.fail("q_min",
             std::string(kQNames[j]) + ": need q_min <= q_max (" + num(q_min(j)) + " > " + num(q_max(j)) + ")");
    if (!(qd_max(j) > 0)) b.fail("qd_max", std::string(kQdNames[j]) + ": must be > 0");
    if (!(u_max(j) > 0)) b.fail("u_max", std::string(kUNames[j]) + ": must be > 0");
  }
  // fixed-size halves rather than the comma initializer, whose run-time-sized blocks GCC 12 reports as
  // reading past a Vec3 when it compiles them for AVX (-Warray-bounds on a branch never taken)
  s.bounds.x_min.head<3>() = q_min, s.bounds.x_min.tail<3>() = -qd_max;
  s.bounds.x_max.head<3>() = q_max, s.bounds.x_max.tail<3>() = qd_max;
  s.bounds.u_min = -u_max;
  s.bounds.u_max = u_max;

  // [initial]: x_init = (q, qd), inside the bounds.
  const TomlReader in = top.table("initial");
  in.only({"q", "qd"});
  const Vec3 q0 = vec3(in, "q"), qd0 = vec3(in, "qd");
  s.x_init.head<3>() = q0, s.x_init.tail<3>() = qd0;
  for (int j = 0; j < 6; ++j) {
    const std::string key = j < 3 ? "q" : "qd";
    const std::string comp = j < 3 ? kQNames[j] : kQdNames[j - 3];
    if (!std::isfinite(s.x_init(j))) in.fail(key, comp + " must be finite");
    if (s.x_init(j) < s.bounds.x_min(j) || s.x_init(j) > s.bounds.x_max(j))
      in.fail(key, comp + " = " + num(s.x_init(j)) + " lies outside its bounds [" + num(s.bounds.x_min(j)) + ", " +
                       num(s.bounds.x_max(j)) + "]");
  }

  check_size(s, source);
  // The goal must lie ahead of the end effector's initial x (the throw is forward, spec section 5).
  s.goal = top.finite("goal");
  try {
    check_goal(s, s.goal, "goal");
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
  return s;
}

Scenario load_scenario(const std::string& name_or_path) {
  const std::string path = resolve_scenario_path(name_or_path);
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path);
}

// ---- the NLPs of the approaches (spec section 7) ----

namespace {

// What every NLP of a scenario shares: robot, W and R of (27b), the bounds, balance on/off, the goal.
OcpSpec base_spec(const Scenario& s, const std::string& name) {
  OcpSpec o;
  o.name = name;
  o.robot = s.robot;
  o.W = paper_W(s.robot);
  o.R = Mat3::Identity();
  o.rho = 0;
  o.bounds = s.bounds;
  o.balance = s.balance;
  o.constraints_at_interval_end = s.constraints_at_interval_end;
  o.constraints_at_subpoints = s.constraints_at_subpoints;
  o.x_goal = s.goal;
  return o;
}

OcpPhase throwing(const Scenario& s) { return {"throwing", s.N_t(), s.delta, true}; }
OcpPhase stopping(const Scenario& s) { return {"stopping", s.N_s(), s.delta, false}; }

}  // namespace

OcpSpec make_ocp_14(const Scenario& s) {
  OcpSpec o = base_spec(s, "(14)");
  // One knot, w = x; cost qd^T W qd (14a) as the terminal term. With x_b unbounded above the optimum
  // is to drop the ball at the goal, so (14) alone caps x_b at 10 - d_b/2 (paper section 5.1).
  o.bounds.x_max(0) = std::min(o.bounds.x_max(0), 10.0 - s.robot.d_b / 2);
  o.release_knot = 0;
  return o;
}

OcpSpec make_ocp_18(const Scenario& s, const Vec6& x_rel) {
  OcpSpec o = base_spec(s, "(18)");
  o.phases = {throwing(s)};
  o.x_init = s.x_init;  // (18c)
  o.x_final = x_rel;    // (18d)
  return o;
}

OcpSpec make_ocp_20(const Scenario& s, const Vec6& x_rel) {
  OcpSpec o = base_spec(s, "(20)");
  o.phases = {stopping(s)};
  o.x_init = x_rel;  // (20c)
  o.zero_final_velocity = true;  // (20d)
  return o;
}

OcpSpec make_ocp_22(const Scenario& s) {
  OcpSpec o = base_spec(s, "(22)");
  o.phases = {throwing(s)};
  o.rho = s.rho;
  o.x_init = s.x_init;          // (22c)
  o.release_knot = s.N_t();     // (22d)
  return o;
}

OcpSpec make_ocp_24(const Scenario& s, const Vec6& x_rel) {
  OcpSpec o = base_spec(s, "(24)");
  o.phases = {stopping(s)};
  o.rho = s.rho;
  o.x_init = x_rel;              // (24c)
  o.zero_final_velocity = true;  // (24d)
  return o;
}

OcpSpec make_ocp_26(const Scenario& s) {
  OcpSpec o = base_spec(s, "(26)");
  o.phases = {throwing(s), stopping(s)};  // loaded for i < k = N_t (26b, i), unloaded after (26c, j)
  o.rho = s.rho;
  o.x_init = s.x_init;           // (26e)
  o.release_knot = s.N_t();      // (26d)
  o.zero_final_velocity = true;  // (26f)
  return o;
}

}  // namespace tb
