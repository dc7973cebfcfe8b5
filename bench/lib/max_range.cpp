#include "bench/lib/max_range.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "bench/lib/csv.hpp"
#include "bench/lib/isolation.hpp"

namespace tb {
namespace {
using Json = nlohmann::json;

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

// One solve of the goal in a child process: its record, and each NLP's returned point and multipliers (the
// next goal's warm start).
struct Solved {
  RunRecord record;
  std::vector<SolveSummary> solution;  // per NLP: w, lambda, z_l, z_u
};

Solved solve_goal(const Scenario& s, RunConfig cfg, double goal, double timeout, const std::string& tmp) {
  cfg.goal = goal;
  cfg.run_time_limit_s = timeout;  // the solvers stop first (a time_limit row), the hard kill a grace later
  const ChildResult child = run_isolated(
      [&] {
        const PipelineResult r = run_pipeline(s, cfg);
        Json j = to_json(make_run_record(r), RecordJson::kResult);  // with the history (qp_iterations)
        Json sol = Json::array();
        for (const NlpRun& n : r.nlps)
          sol.push_back({{"w", vec_json(n.summary.w)},
                         {"lambda", vec_json(n.summary.lambda)},
                         {"z_l", vec_json(n.summary.z_l)},
                         {"z_u", vec_json(n.summary.z_u)}});
        j["solution"] = sol;
        return j;
      },
      hard_kill_s(timeout), tmp + "/result.json", tmp + "/log.txt");
  Solved g;
  g.record = record_of_child(child);
  if (!g.record.completed) return g;
  for (const Json& sj : child.value.value("solution", Json::array())) {
    SolveSummary ss;
    ss.w = json_vec(sj["w"]);
    ss.lambda = json_vec(sj["lambda"]);
    ss.z_l = json_vec(sj["z_l"]);
    ss.z_u = json_vec(sj["z_u"]);
    g.solution.push_back(ss);
  }
  return g;
}

// The inner QP iterations of every NLP's iterations (history.csv's qp_iterations; 0 but for the SQP).
long qp_iterations(const RunRecord& r) {
  long k = 0;
  for (const HistoryRow& h : r.history) k += h.it.qp_iterations;
  return k;
}

std::vector<std::string> csv_row(const MaxRangeParams& p, const GoalSolve& g) {
  const RunRecord& r = g.record;
  CsvRow row(&max_range_columns());
  row.set("scenario", p.scenario.name)
      .set("approach", p.scenario.approach)
      .set("backend", p.config.backend)
      .set("integrator", p.config.integrator)
      .set("first_goal_m", p.start)
      .set("goal", g.goal)
      .set("warm_start", g.start)
      .set("status", r.status.empty() ? std::string("unknown") : r.status)
      .set("success", r.success())
      .set("nlp_solved", r.nlp_solved)
      .set("plan_consistent", r.plan_consistent)
      .set("iterations", r.total.iterations)
      .set("wall_s", r.total.wall_s)
      .set("objective", r.total.objective)
      .set("landing_error_m", r.validation.landing_error_m)
      .set("release_vx", r.release_velocity[0])
      .set("release_vz", r.release_velocity[1])
      .set("flight_time", r.flight_time)
      .set("range", r.range)
      .set("cpu_s", r.total.cpu_s)
      .set("qp_iterations", qp_iterations(r));
  return row.values();
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

const std::vector<std::string>& max_range_columns() {
  static const std::vector<std::string> c = {
      "scenario", "approach", "backend", "integrator", "first_goal_m", "goal", "warm_start", "status", "success",
      "iterations", "wall_s", "objective", "landing_error_m", "release_vx", "release_vz", "flight_time", "range",
      "nlp_solved", "plan_consistent", "cpu_s", "qp_iterations"};
  return c;
}

std::string search_end_text(const MaxRangeResult& res) {
  char goal[32];
  std::snprintf(goal, sizeof goal, "%.4g", res.end_goal);
  const std::string at = goal;
  if (res.interrupted != 0) return "search interrupted by a signal at goal " + at + " m";
  switch (res.end) {
    case MaxRangeResult::End::kStop:
      return res.end_goal_reached ? "search stopped at --stop " + at +
                                        " m, which was reached: the largest reachable goal may be larger (raise --stop)"
                                  : "search stopped at --stop " + at + " m";
    case MaxRangeResult::End::kNotReached:
      return "search ended at goal " + at + " m, reached neither cold nor warm";
    case MaxRangeResult::End::kTimeout:
      return "search ended at goal " + at + " m: its cold solve timed out before any goal was reached";
  }
  return "";
}

MaxRangeResult search_max_range(const MaxRangeParams& p) {
  namespace fs = std::filesystem;
  const fs::path out_path(p.out_csv);
  if (out_path.has_parent_path()) fs::create_directories(out_path.parent_path());
  fs::remove(out_path);
  const std::string tmp = (fs::temp_directory_path() / ("throwbench-max-range-" + std::to_string(::getpid()))).string();
  fs::create_directories(tmp);
  // The children's scratch folder goes however the search ends (an exception, a signal).
  struct RemoveTmp {
    std::string dir;
    ~RemoveTmp() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } remove_tmp{tmp};
  CsvAppender csv(p.out_csv, max_range_columns());
  // SIGINT, SIGTERM, SIGHUP: the solve in progress is ended (its process group) and not recorded.
  const InterruptGuard interrupts;

  MaxRangeResult res;
  std::vector<SolveSummary> previous;  // the previous goal's verified solution (warm source)
  std::vector<double> ratios;
  auto record = [&](double goal, const char* start, const Solved& s) {
    const GoalSolve g{goal, start, s.record};
    csv.append(csv_row(p, g));
    if (p.on_solve) p.on_solve(g);
  };
  for (int i = 0;; ++i) {
    const double goal = std::round((p.start + i * p.step) * 1e9) / 1e9;
    if (goal > p.stop + 1e-9) break;  // res.end stays kStop
    res.end_goal = goal;
    const Solved cold = solve_goal(p.scenario, p.config, goal, p.timeout_s, tmp);
    if (interrupt_signal() != 0) break;
    record(goal, "cold", cold);
    Solved warm;
    const bool warm_ran = p.warm && !previous.empty();
    if (warm_ran) {
      RunConfig wc = p.config;
      wc.warm_start = previous;
      warm = solve_goal(p.scenario, wc, goal, p.timeout_s, tmp);
      if (interrupt_signal() != 0) break;
      record(goal, "warm", warm);
    }
    // Reached: success (nlp_solved and plan_consistent). A solved but inconsistent goal still warm-starts the
    // next one (its KKT point is the NLP's solution).
    const bool cold_ok = cold.record.success(), warm_ok = warm_ran && warm.record.success();
    if (cold_ok) res.max_cold = goal;
    if (warm_ok) res.max_warm = goal;
    res.any_reached = res.any_reached || cold_ok || warm_ok;
    if (cold_ok && warm_ok) {
      const double tc = cold.record.total.wall_s, tw = warm.record.total.wall_s;
      ++res.both;
      res.total_cold_s += tc;
      res.total_warm_s += tw;
      if (tw > 0) ratios.push_back(tc / tw);
    }
    if (warm_ran && warm.record.nlp_solved)
      previous = warm.solution;
    else if (cold.record.nlp_solved)
      previous = cold.solution;
    res.end_goal_reached = cold_ok || warm_ok;
    if (cold_ok || warm_ok) continue;
    if (res.any_reached || cold.record.status == "timeout" || cold.record.status == "time_limit") {
      // reached neither cold nor warm (or out of time): the search ends
      res.end = res.any_reached ? MaxRangeResult::End::kNotReached : MaxRangeResult::End::kTimeout;
      break;
    }
    // (not reached yet: a lower goal can fail where higher ones solve, e.g. Approach 0's (14) returning a
    // release state at rest that (18) cannot reach; the search begins at the first goal reached)
  }
  res.interrupted = interrupt_signal();
  res.median_ratio = median(ratios);
  return res;
}

}  // namespace tb
