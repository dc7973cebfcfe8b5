// `throwbench max-range`: the command line of the largest-reachable-goal search (bench/lib/max_range.hpp)
// and its printing.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/factory/factory.hpp"
#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/max_range.hpp"
#include "bench/lib/output_guard.hpp"
#include "bench/lib/pipeline.hpp"
#include "integrators/integrator.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::cli {
namespace {

constexpr int kMaxGoals = 1000;  // goals of one search (start to stop in steps)

std::string goal_text(double g) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", g);
  return std::isnan(g) ? std::string("none") : std::string(b) + " m";
}

void print_solve(const GoalSolve& g) {
  const RunRecord& r = g.record;
  std::fprintf(stderr, "  goal %7.3f  %-4s  %-18s %-9s %5.0f it  %8.3f s\n", g.goal, g.start.c_str(), r.status.c_str(),
               r.success() ? "reached" : r.nlp_solved ? "inconsistent" : "not", static_cast<double>(r.total.iterations), r.total.wall_s);
}

void print_result(const MaxRangeParams& p, const MaxRangeResult& res) {
  std::printf("max-range %s (%s, %s): largest goal reached cold %s", p.scenario.name.c_str(), p.config.backend.c_str(),
              p.config.integrator.c_str(), goal_text(res.max_cold).c_str());
  if (p.warm) {
    std::printf(", warm %s\n", goal_text(res.max_warm).c_str());
    std::printf("warm start over %d goals reached both ways: %.3f s cold vs %.3f s warm, saving %.2fx (median per goal "
                "%.2fx; the paper: 4x)\n",
                res.both, res.total_cold_s, res.total_warm_s, res.saving(), res.median_ratio);
  } else {
    std::printf("\n");
  }
  std::printf("%s\n", search_end_text(res).c_str());
  std::printf("csv: %s\n", p.out_csv.c_str());
}

}  // namespace

int run_max_range(const std::vector<std::string>& args) {
  CLI::App app{"throwbench max-range: largest reachable goal, goals increased in steps, cold and warm-started",
               "throwbench max-range"};
  std::string scenario_arg, backend = "ipopt", integrator = "rk4", hessian = "exact", warm = "on", out_arg;
  double step = 0.1, timeout = 300, tol = 1e-6;
  double start = std::nan(""), stop = std::nan("");
  int max_iter = 3000;
  app.add_option("--scenario", scenario_arg, "scenario name (problem/scenarios/) or file")->required();
  app.add_option("--backend", backend, "ipopt, slsqp or sqp")->capture_default_str();
  app.add_option("--integrator", integrator, "rk4 or cvodes")->capture_default_str();
  app.add_option("--hessian", hessian, "exact or quasi-newton")
      ->check(CLI::IsMember({"exact", "quasi-newton"}))
      ->capture_default_str();
  app.add_option("--step", step, "goal increment [m], in [1e-6, 1e3]")->capture_default_str();
  app.add_option("--start", start, "first goal [m], finite and ahead of the end effector's initial x (default: the "
                 "scenario's goal - 1 m)");
  app.add_option("--stop", stop, "last goal tried [m], finite, ahead of the end effector and not below --start, at "
                 "most 1000 goals of --step from it (default: start + 5 m)");
  app.add_option("--warm-start", warm, "on: also solve each goal from the previous goal's solution; off: cold only")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--tol", tol, "solver tolerance (and of the verified success), in [1e-12, 1e-3]")->capture_default_str();
  app.add_option("--max-iter", max_iter, "iteration limit per NLP, in [1, 1e6]")->capture_default_str();
  app.add_option("--timeout", timeout,
                 "wall-clock limit of one goal's solve [s], in [1e-3, 1e7]: its solvers stop there (a time_limit "
                 "row); the hard kill comes at 1.25 S + 10 s")
      ->capture_default_str();
  app.add_option("--out", out_arg,
                 "CSV file (default reports/results/max_range/<scenario>_<backend>_<integrator>.csv; put it in a "
                 "suite folder's max_range/ to have its report show it); refused when it exists and is not empty, "
                 "unless --force");
  bool force = false;
  app.add_flag("--force", force, "replace the CSV of an earlier search at --out");
  std::vector<std::string> option_flags;
  add_option_flag(app, option_flags);
  DiscretizationFlags disc;
  add_discretization_flags(app, disc);
  app.footer(
      "\nA goal counts as reached when its run is a success: nlp_solved and plan_consistent (README: Verdicts).\n"
      "The search begins at the first goal reached (goals below it are tried cold and recorded; a timeout there\n"
      "ends it) and stops at the first goal after it that is reached neither cold nor warm. The warm solve of goal\n"
      "g starts from the latest nlp_solved solution (warm if solved, else cold), primal and multipliers.\n"
      "Exit 0 when some goal is reached,\n"
      "1 when none is, 2 for bad input (also an --out CSV that already holds rows: add --force to replace it).");
  if (const std::optional<int> rc = parse_args(app, args, "throwbench max-range")) return *rc;

  try {
    MaxRangeParams p;
    check_tolerance(tol, "--tol");
    if (app.count("--out") && out_arg.empty()) throw std::invalid_argument("--out: must not be empty");
    check_range(timeout, 1e-3, 1e7, "--timeout");
    check_range(max_iter, 1, 1e6, "--max-iter");
    check_range(step, 1e-6, 1e3, "--step");
    p.scenario = load_scenario_flag(scenario_arg);
    apply_discretization_flags(disc, p.scenario);
    // Given goals are checked as the scenario's own (finite, ahead of the robot); a NaN is no default.
    if (app.count("--start")) check_goal(p.scenario, start, "--start");
    if (app.count("--stop")) check_goal(p.scenario, stop, "--stop");
    (void)create_solver(backend);  // names checked here, before any child runs
    (void)create_integrator(integrator);
    p.config = make_run_config(backend, integrator, hessian, tol, max_iter, timeout);
    p.config.solver.backend = options_for_backend(parse_option_flags(option_flags), backend);
    p.config.integrator_options = p.scenario.integrator_options;  // the scenario's discretization, flags applied
    p.step = step;
    p.start = app.count("--start") ? start : std::round((p.scenario.goal - 1.0) / step) * step;
    p.stop = app.count("--stop") ? stop : p.start + 5.0;
    if (p.stop < p.start) throw std::invalid_argument("--stop: must not be below --start");
    if ((p.stop - p.start) / step >= kMaxGoals)
      throw std::invalid_argument("--step: " + std::to_string(static_cast<long>((p.stop - p.start) / step) + 1) +
                                  " goals from --start to --stop, more than the limit of " +
                                  std::to_string(kMaxGoals));
    p.warm = warm == "on";
    p.timeout_s = timeout;
    p.out_csv = out_arg.empty() ? source_dir() + "/reports/results/max_range/" + p.scenario.name + "_" + backend + "_" +
                                      integrator + ".csv"
                                : out_arg;
    require_kind(p.out_csv, false, "--out");
    if (!force) refuse_earlier_results(p.out_csv, "--out", "add --force to replace it, or choose another file");
    p.on_solve = print_solve;
    std::fprintf(stderr, "max-range %s, %s/%s, goals %.4g to %.4g in steps of %g m, %s\n", p.scenario.name.c_str(),
                 backend.c_str(), integrator.c_str(), p.start, p.stop, step, p.warm ? "cold and warm" : "cold only");
    const MaxRangeResult res = search_max_range(p);
    if (res.interrupted != 0) {
      std::fprintf(stderr, "throwbench max-range: interrupted by SIG%s: the goals done are in %s\n",
                   sigabbrev_np(res.interrupted), p.out_csv.c_str());
      return 128 + res.interrupted;
    }
    print_result(p, res);
    return res.any_reached ? 0 : 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench max-range: " << one_line(e.what()) << "\n";
    return 2;
  }
}

}  // namespace tb::cli
