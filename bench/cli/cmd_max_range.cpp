// `throwbench max-range`: the paper's experiment of the largest reachable goal (section 5), the goal
// increased in fixed steps, each goal solved cold and warm-started from the previous goal's solution.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/factory/factory.hpp"
#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_pipeline.hpp"
#include "bench/lib/suite_runner.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::cli {
namespace {
using Json = nlohmann::json;

const std::vector<std::string>& max_range_columns() {
  static const std::vector<std::string> c = {
      "scenario", "approach", "backend", "integrator", "start", "goal", "warm_start", "status", "success",
      "iterations", "wall_s", "objective", "landing_error_m", "release_vx", "release_vz", "flight_time", "range"};
  return c;
}

Json vec_json(const Eigen::VectorXd& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(std::isfinite(v(i)) ? Json(v(i)) : Json(nullptr));
  return a;
}

Eigen::VectorXd json_vec(const Json& a) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.size()));
  for (size_t i = 0; i < a.size(); ++i) v(static_cast<Eigen::Index>(i)) = a[i].is_number() ? a[i].get<double>() : 0.0;
  return v;
}

double jnum(const Json& j, const char* k) {
  return j.is_object() && j.contains(k) && j[k].is_number() ? j[k].get<double>() : std::nan("");
}

// One solve of the goal in a child process (hard limit `timeout` s). The result carries summary.json's
// fields plus each NLP's returned point and multipliers (for the next goal's warm start).
struct GoalSolve {
  std::string status;
  bool success = false;
  Json summary;
  std::vector<SolveSummary> solution;  // per NLP: w, lambda, z_l, z_u
};

GoalSolve solve_goal(const Scenario& s, RunConfig cfg, double goal, double timeout, const std::string& tmp) {
  cfg.goal = goal;
  const suite::ChildResult child = suite::run_isolated(
      [&] {
        const PipelineResult r = run_pipeline(s, cfg);
        Json j = summary_json(r);
        Json sol = Json::array();
        for (const NlpRun& n : r.nlps)
          sol.push_back({{"w", vec_json(n.summary.w)},
                         {"lambda", vec_json(n.summary.lambda)},
                         {"z_l", vec_json(n.summary.z_l)},
                         {"z_u", vec_json(n.summary.z_u)}});
        j["solution"] = sol;
        return j;
      },
      timeout, tmp + "/result.json", tmp + "/log.txt");
  GoalSolve g;
  if (child.kind != suite::ChildResult::Kind::kOk) {
    g.status = child.kind == suite::ChildResult::Kind::kTimeout ? "timeout"
               : child.kind == suite::ChildResult::Kind::kCrash ? "crash"
                                                                 : "error";
    g.summary = {{"wall_s", child.wall_s}, {"message", child.message}};
    return g;
  }
  g.summary = child.value;
  g.status = g.summary.value("status", "unknown");
  g.success = g.summary.value("success", false);  // verified (pipeline.hpp)
  for (const Json& sj : g.summary.value("solution", Json::array())) {
    SolveSummary ss;
    ss.w = json_vec(sj["w"]);
    ss.lambda = json_vec(sj["lambda"]);
    ss.z_l = json_vec(sj["z_l"]);
    ss.z_u = json_vec(sj["z_u"]);
    g.solution.push_back(ss);
  }
  g.summary.erase("solution");
  return g;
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
  app.add_option("--hessian", hessian, "exact or quasi-newton")->capture_default_str();
  app.add_option("--step", step, "goal increment [m]")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--start", start, "first goal [m] (default: the scenario's goal - 1 m)");
  app.add_option("--stop", stop, "last goal tried [m] (default: start + 5 m)");
  app.add_option("--warm-start", warm, "on: also solve each goal from the previous goal's solution; off: cold only")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--tol", tol, "solver tolerance (and of the verified success)")->capture_default_str()->check(
      CLI::PositiveNumber);
  app.add_option("--max-iter", max_iter, "iteration limit per NLP")->capture_default_str();
  app.add_option("--timeout", timeout, "hard wall-clock limit of one solve [s]")->capture_default_str()->check(
      CLI::PositiveNumber);
  app.add_option("--out", out_arg,
                 "CSV file (default reports/results/max_range/<scenario>_<backend>_<integrator>.csv; put it in a "
                 "suite folder's max_range/ to have its report show it)");
  app.footer(
      "\nA goal counts as reached when its solve is verified (README: Verified success). The search begins at the\n"
      "first goal reached (goals below it are tried cold and recorded; a timeout there ends it) and stops at the\n"
      "first goal after it that is reached neither cold nor warm. The warm solve of goal g starts from the verified solution of the\n"
      "previous goal (warm if verified, else cold), primal and multipliers. Exit 0 when some goal is reached,\n"
      "1 when none is, 2 for bad input.");
  if (const std::optional<int> rc = parse_args(app, args, "throwbench max-range")) return *rc;

  try {
    const Scenario s = load_scenario(scenario_arg);
    (void)create_solver(backend);  // names checked here, before any child runs
    if (integrator != "rk4" && integrator != "cvodes")
      throw std::invalid_argument("--integrator: unknown integrator '" + integrator + "' (known: rk4, cvodes)");
    const RunConfig cfg = make_run_config(backend, integrator, hessian, tol, max_iter, timeout);
    if (std::isnan(start)) start = std::round((s.goal - 1.0) / step) * step;
    if (std::isnan(stop)) stop = start + 5.0;
    if (stop < start) throw std::invalid_argument("--stop: must not be below --start");
    const bool use_warm = warm == "on";

    const std::string out = out_arg.empty() ? source_dir() + "/reports/results/max_range/" + s.name + "_" + backend +
                                                  "_" + integrator + ".csv"
                                            : out_arg;
    const std::filesystem::path out_path(out);
    if (out_path.has_parent_path()) std::filesystem::create_directories(out_path.parent_path());
    std::filesystem::remove(out_path);
    const std::string tmp = (std::filesystem::temp_directory_path() /
                             ("throwbench-max-range-" + std::to_string(::getpid())))
                                .string();
    std::filesystem::create_directories(tmp);
    suite::CsvAppender csv(out, max_range_columns());

    std::fprintf(stderr, "max-range %s, %s/%s, goals %.4g to %.4g in steps of %g m, %s\n", s.name.c_str(),
                 backend.c_str(), integrator.c_str(), start, stop, step, use_warm ? "cold and warm" : "cold only");
    std::vector<SolveSummary> previous;  // the previous goal's verified solution (warm source)
    double max_cold = std::nan(""), max_warm = std::nan("");
    double total_cold = 0, total_warm = 0;
    int both = 0;
    std::vector<double> ratios;
    bool any_ok = false;
    for (int i = 0;; ++i) {
      const double goal = std::round((start + i * step) * 1e9) / 1e9;
      if (goal > stop + 1e-9) break;
      auto record = [&](const char* mode, const GoalSolve& g) {
        suite::CsvRow row(&max_range_columns());
        const Json& j = g.summary;
        const Json rv = j.value("release_velocity", Json::array());
        row.set("scenario", s.name)
            .set("approach", s.approach)
            .set("backend", backend)
            .set("integrator", integrator)
            .set("start", start)
            .set("goal", goal)
            .set("warm_start", mode)
            .set("status", g.status)
            .set("success", g.success)
            .set("iterations", static_cast<long>(jnum(j, "iterations") >= 0 ? jnum(j, "iterations") : 0))
            .set("wall_s", jnum(j, "wall_s"))
            .set("objective", jnum(j, "objective"))
            .set("landing_error_m", jnum(j.value("validation", Json::object()), "landing_error_m"))
            .set("release_vx", rv.size() == 2 && rv[0].is_number() ? rv[0].get<double>() : std::nan(""))
            .set("release_vz", rv.size() == 2 && rv[1].is_number() ? rv[1].get<double>() : std::nan(""))
            .set("flight_time", jnum(j, "flight_time"))
            .set("range", jnum(j, "range"));
        csv.append(row.values());
        std::fprintf(stderr, "  goal %7.3f  %-4s  %-18s %-9s %5.0f it  %8.3f s\n", goal, mode, g.status.c_str(),
                     g.success ? "reached" : "not", jnum(j, "iterations"), jnum(j, "wall_s"));
      };
      const GoalSolve cold = solve_goal(s, cfg, goal, timeout, tmp);
      record("cold", cold);
      GoalSolve warm_solve;
      bool warm_ran = false;
      if (use_warm && !previous.empty()) {
        RunConfig wc = cfg;
        wc.warm_start = previous;
        warm_solve = solve_goal(s, wc, goal, timeout, tmp);
        warm_ran = true;
        record("warm", warm_solve);
      }
      if (cold.success) max_cold = goal;
      if (warm_ran && warm_solve.success) max_warm = goal;
      any_ok = any_ok || cold.success || (warm_ran && warm_solve.success);
      if (warm_ran && cold.success && warm_solve.success) {
        ++both;
        total_cold += jnum(cold.summary, "wall_s");
        total_warm += jnum(warm_solve.summary, "wall_s");
        if (jnum(warm_solve.summary, "wall_s") > 0)
          ratios.push_back(jnum(cold.summary, "wall_s") / jnum(warm_solve.summary, "wall_s"));
      }
      if (warm_ran && warm_solve.success)
        previous = warm_solve.solution;
      else if (cold.success)
        previous = cold.solution;
      else if (any_ok || cold.status == "timeout")
        break;  // reached neither cold nor warm (or out of time): the search ends
      // (not reached yet: a lower goal can fail where higher ones solve, e.g. Approach 0's (14) returning a
      // release state at rest that (18) cannot reach; the search begins at the first goal reached)
    }
    std::filesystem::remove_all(tmp);
    std::sort(ratios.begin(), ratios.end());
    const double median = ratios.empty() ? std::nan("")
                          : ratios.size() % 2 ? ratios[ratios.size() / 2]
                                              : 0.5 * (ratios[ratios.size() / 2 - 1] + ratios[ratios.size() / 2]);
    auto goal_text = [](double g) {
      char b[32];
      std::snprintf(b, sizeof b, "%.4g", g);
      return std::isnan(g) ? std::string("none") : std::string(b);
    };
    std::printf("max-range %s (%s, %s): largest goal reached cold %s m", s.name.c_str(), backend.c_str(),
                integrator.c_str(), goal_text(max_cold).c_str());
    if (use_warm) {
      std::printf(", warm %s m\n", goal_text(max_warm).c_str());
      std::printf("warm start over %d goals reached both ways: %.3f s cold vs %.3f s warm, saving %.2fx (median per goal "
                  "%.2fx; the paper: 4x)\n",
                  both, total_cold, total_warm, total_warm > 0 ? total_cold / total_warm : std::nan(""), median);
    } else {
      std::printf("\n");
    }
    std::printf("csv: %s\n", out.c_str());
    return any_ok ? 0 : 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench max-range: " << one_line(e.what()) << "\n";
    return 2;
  }
}

}  // namespace tb::cli
