// `throwbench execute RUN_DIR`: reads a run folder (trajectory.csv, summary.json), executes the plan in
// MuJoCo with contacts (bench/execute), writes execution.json and execution.csv into it and prints the
// figures.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/execute/execute.hpp"
#include "bench/lib/csv.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::cli {
namespace {

// A number of the run's files: a missing or non-numeric field is an error naming the file and the key.
double field(const CsvTable& t, std::size_t row, const std::string& col, const std::string& file) {
  const int c = t.column(col);
  if (c < 0) throw std::invalid_argument(file + ": no column '" + col + "'");
  const double v = row < t.rows.size() && c < static_cast<int>(t.rows[row].size()) ? read_number(t.rows[row][c]) : NAN;
  if (!std::isfinite(v))
    throw std::invalid_argument(file + ": row " + std::to_string(row + 1) + ", column '" + col + "': not a number");
  return v;
}

// The plan of a run folder: its scenario's robot and bounds (the recorded source file, else the recorded
// scenario name), the recorded goal and release knot, and the knots of trajectory.csv.
Plan load_plan(const std::string& dir) {
  const std::string sfile = dir + "/summary.json", tfile = dir + "/trajectory.csv";
  std::ifstream in(sfile);
  if (!in) throw std::invalid_argument(sfile + ": cannot read (is " + dir + " a folder written by throwbench solve?)");
  nlohmann::json s;
  try {
    s = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw std::invalid_argument(sfile + ": not JSON (" + one_line(e.what()) + ")");
  }
  for (const char* key : {"scenario", "goal", "release_index"})
    if (!s.contains(key) || s[key].is_null()) throw std::invalid_argument(sfile + ": no '" + key + "'");
  const std::string source = s.value("source", std::string());
  Scenario sc = load_scenario(!source.empty() && std::ifstream(source) ? source : s["scenario"].get<std::string>());
  sc.goal = s["goal"].get<double>();  // the goal the run was solved for (solve --goal may override the file's)
  Plan p = make_plan(sc, Trajectory{}, s["release_index"].get<int>());
  const CsvTable t = read_csv(tfile);
  if (t.rows.size() < 2) throw std::invalid_argument(tfile + ": missing or fewer than 2 knots");
  const char* xs[6] = {"x_b", "q1", "q2", "x_b_dot", "q1_dot", "q2_dot"};
  const char* us[3] = {"u_w", "u1", "u2"};
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    p.motion.t.push_back(field(t, i, "t", tfile));
    Vec6 x;
    for (int j = 0; j < 6; ++j) x(j) = field(t, i, xs[j], tfile);
    p.motion.x.push_back(x);
    if (i + 1 == t.rows.size()) break;  // the last knot has no input
    Vec3 u;
    for (int j = 0; j < 3; ++j) u(j) = field(t, i, us[j], tfile);
    p.motion.u.push_back(u);
  }
  return p;
}

void write_files(const std::string& dir, const std::string& stem, const ExecutionResult& r, const ExecuteOptions& o) {
  write_text_atomic(dir + "/" + stem + ".json", to_json(r, o).dump(2) + "\n");
  std::vector<std::vector<std::string>> rows;
  for (const ExecutionSample& s : r.samples) {
    std::vector<std::string> row;
    for (double v : execution_fields(s)) row.push_back(format_number(v));
    rows.push_back(std::move(row));
  }
  std::ostringstream os;
  write_csv(os, execution_columns(), rows);
  write_text_atomic(dir + "/" + stem + ".csv", os.str());
}

std::string details(const ExecutionResult& r) {
  char b[1400];
  std::snprintf(b, sizeof b,
                "landing: x = %.4f m executed, %.4f m planned (ballistic of the planned release state), error %.4g m\n"
                "supports: min normal force wheel %.4g N, rear %.4g N, front %.4g N; max lift %.3g m; max tilt %.3g rad\n"
                "tracking torque added to the plan: max %.4g / %.4g / %.4g N m, RMS %.4g / %.4g / %.4g N m (u_w / u1 / u2); "
                "max tracking error %.3g\n"
                "torques: plan within bounds %s, commanded/bound max %.3g, clipped on %.3g of the steps\n"
                "end: speed ||qd_r(T)|| = %.4g, state (%.4f, %.4f, %.4f, %.3g, %.3g, %.3g)\n"
                "plan's sensitivity max ||dx_land/dx_i|| = %.4g (knot %d)\n"
                "MuJoCo: %d steps of %.3g s, %d warnings\n",
                r.landing_x, r.planned_landing_x, r.landing_error, r.min_f_wheel, r.min_f_rear, r.min_f_front,
                r.max_lift, r.max_tilt, r.du_max(0), r.du_max(1), r.du_max(2), r.du_rms(0), r.du_rms(1), r.du_rms(2),
                r.max_tracking_error, r.plan_within_bounds ? "yes" : "NO", r.max_command_ratio, r.saturated_fraction,
                r.end_speed, r.end_state(0), r.end_state(1), r.end_state(2), r.end_state(3), r.end_state(4),
                r.end_state(5), r.sensitivity, r.sensitivity_knot, r.steps, r.timestep, r.warnings);
  return std::string(b) + (r.executable ? "" : "not executable: " + r.reasons + "\n");
}

}  // namespace

int run_execute(const std::vector<std::string>& args) {
  ExecuteOptions o;
  std::string dir;
  bool open_loop = false, quiet = false;
  CLI::App app{
      "Executes a run's plan in MuJoCo with contacts: the robot on its driving wheel (friction) and two\n"
      "frictionless casters, the ball held at the end effector until the release knot, then free. Applies the\n"
      "planned torques (zero-order hold) plus, unless --open-loop, the tracking torque\n"
      "E^-1 M(x) (omega^2 (q_ref - q) + 2 zeta omega (qd_ref - qd)) around the plan's flow, clipped to the\n"
      "scenario's torque bounds. Writes execution.json and execution.csv (open loop: execution-open-loop.*)\n"
      "into RUN_DIR and prints one line and the figures.\n"
      "executable: lands within --landing-tol of the goal, every support's normal force > 0 throughout,\n"
      "||qd_r(T)|| <= --rest-tol, the planned torques within the bounds, no simulation warning.\n"
      "Exit status: 0 executable, 1 not executable (files written), 2 bad input.",
      "throwbench execute"};
  app.add_option("RUN_DIR", dir, "run folder of throwbench solve (summary.json, trajectory.csv)")->required();
  app.add_flag("--open-loop", open_loop, "planned torques only, no tracking controller");
  app.add_option("--omega", o.omega, "tracking bandwidth [rad/s] (Kp = omega^2, Kd = 2 zeta omega), in [0.01, 1000]")
      ->capture_default_str();
  app.add_option("--zeta", o.zeta, "tracking damping ratio, in [0.01, 100]")->capture_default_str();
  app.add_option("--max-timestep", o.max_timestep,
                 "largest MuJoCo step [s] (the step divides the plan's delta), in [1e-6, half the contacts' time "
                 "constant]")
      ->capture_default_str();
  app.add_option("--landing-tol", o.landing_tol, "landing tolerance [m], in [1e-9, 1e3]")->capture_default_str();
  app.add_option("--rest-tol", o.rest_tol, "end-speed tolerance, in [1e-9, 1e3]")->capture_default_str();
  app.add_flag("--quiet", quiet, "print the one line only");
  if (const std::optional<int> rc = parse_args(app, args, "throwbench execute")) return *rc;
  o.tracking = !open_loop;
  try {
    check_range(o.omega, 0.01, 1000, "--omega");
    check_range(o.zeta, 0.01, 100, "--zeta");
    check_range(o.max_timestep, 1e-6, 1, "--max-timestep");
    check_range(o.landing_tol, 1e-9, 1e3, "--landing-tol");
    check_range(o.rest_tol, 1e-9, 1e3, "--rest-tol");
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "throwbench execute: %s\n", e.what());
    return 2;
  }
  if (o.mjcf.solref_timeconst < 2 * o.max_timestep) {
    std::fprintf(stderr, "throwbench execute: --max-timestep: must be at most half the contact time constant %g s\n",
                 o.mjcf.solref_timeconst);
    return 2;
  }
  ExecutionResult r;
  try {
    r = execute_plan(load_plan(dir), o);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "throwbench execute: %s\n", one_line(e.what()).c_str());
    return 2;
  }
  const std::string stem = open_loop ? "execution-open-loop" : "execution";
  try {
    write_files(dir, stem, r, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "throwbench execute: RUN_DIR: %s\n", one_line(e.what()).c_str());
    return 2;
  }
  std::cout << one_line_summary(r) << "\n";
  if (!quiet) std::cout << details(r) << "files: " << dir << "/{" << stem << ".json, " << stem << ".csv}\n";
  return r.executable ? 0 : 1;
}

}  // namespace tb::cli
