#include "bench/lib/suite_pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "bench/lib/output_results.hpp"
#include "integrators/integrator.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb::suite {
using Json = nlohmann::json;

Scenario scenario_for(const RunSpec& run) {
  Scenario s = load_scenario(run.scenario);
  const Variant& v = run.variant;
  // an error names where the value came from (the matrix's sweep or a flag) and the scenario it fails for
  auto where = [&](const std::string& key) {
    const auto o = v.origin.find(key);
    return (o != v.origin.end() ? o->second : "sweep." + key) + ": " + s.name;
  };
  if (v.T_t) s.T_t = *v.T_t;
  // delta must divide the (possibly swept) horizon into at most kMaxIntervals: the scenario file's one rule.
  if (v.delta || v.T_t) set_discretization(s, "delta", v.delta.value_or(s.delta), where(v.delta ? "delta" : "T_t"));
  if (v.rk4_substeps) set_discretization(s, "rk4_substeps", *v.rk4_substeps, where("rk4_substeps"));
  if (v.rtol) set_discretization(s, "rtol", *v.rtol, where("rtol"));
  if (v.atol) set_discretization(s, "atol", *v.atol, where("atol"));
  if (v.constraints_at_subpoints)
    set_discretization(s, "constraints_at_subpoints", *v.constraints_at_subpoints, where("constraints_at_subpoints"));
  if (v.constraints_at_interval_end) {
    if (*v.constraints_at_interval_end && !s.balance)
      throw std::invalid_argument(where("constraints_at_interval_end") + ": needs the scenario's balance = true");
    s.constraints_at_interval_end = *v.constraints_at_interval_end;
  }
  check_size(s, s.name + ": sweep");
  return s;
}

RunConfig config_for(const RunSpec& run, const Matrix& matrix) {
  RunConfig c;
  c.backend = run.backend;
  c.integrator = run.integrator;
  c.solver.tol = run.tol.tol;
  c.solver.max_iter = matrix.max_iter;
  c.solver.time_limit_s = matrix.timeout_s;
  c.run_time_limit_s = matrix.timeout_s;  // the run's NLPs share it; the hard kill comes a grace later
  c.solver.hessian = parse_hessian_mode(run.hessian);
  c.solver.backend = run.options;
  c.goal = run.goal;
  c.execute = matrix.execute;
  c.heartbeat = true;  // into the run's log.txt, where the suite's status line reads the latest
  return c;
}

Json scenario_json(const Scenario& s) {
  Json robot;
  for (const std::string& k : robot_param_names()) robot[k] = robot_param(s.robot, k);
  robot["name"] = s.robot.name;
  Json b = {{"name", s.bounds_name},
            {"x_min", std::vector<double>(s.bounds.x_min.data(), s.bounds.x_min.data() + 6)},
            {"x_max", std::vector<double>(s.bounds.x_max.data(), s.bounds.x_max.data() + 6)},
            {"u_min", std::vector<double>(s.bounds.u_min.data(), s.bounds.u_min.data() + 3)},
            {"u_max", std::vector<double>(s.bounds.u_max.data(), s.bounds.u_max.data() + 3)}};
  // inf is not JSON: null stands for an unbounded side.
  for (const char* k : {"x_min", "x_max", "u_min", "u_max"})
    for (auto& v : b[k])
      if (!std::isfinite(v.get<double>())) v = nullptr;
  return {{"name", s.name},   {"approach", s.approach}, {"T_t", s.T_t},     {"T_s", s.T_s},
          {"delta", s.delta}, {"N_t", s.N_t()},         {"N_s", s.N_s()},   {"rho", s.rho},
          {"balance", s.balance}, {"goal", s.goal},     {"bounds", b},      {"robot", robot},
          {"constraints_at_interval_end", s.constraints_at_interval_end},
          {"constraints_at_subpoints", s.constraints_at_subpoints},
          {"rk4_substeps", s.integrator_options.rk4_substeps},
          {"rtol", s.integrator_options.rtol}, {"atol", s.integrator_options.atol},
          {"x_init", std::vector<double>(s.x_init.data(), s.x_init.data() + 6)}};
}

WarmStart warm_start_from(const Scenario& s, const RunConfig& cfg, double goal_offset) {
  RunConfig prep = cfg;
  prep.warm_start.clear();
  prep.goal = cfg.goal.value_or(s.goal) + goal_offset;
  const PipelineResult p = run_pipeline(s, prep);
  WarmStart w;
  w.source = WarmSource{*prep.goal, to_string(p.status), false};
  w.nlp_solved = p.nlp_solved;
  if (static_cast<int>(p.nlps.size()) == pipeline_length(s.approach)) {
    for (const NlpRun& n : p.nlps) w.solutions.push_back(n.summary);
    w.source.used = true;
  }
  return w;
}

RunRecord pipeline_run(const RunSpec& run, const Matrix& matrix, const std::string& run_dir) {
  const auto started = std::chrono::steady_clock::now();  // the run's budget covers its set-up too
  const Scenario s = scenario_for(run);
  RunConfig cfg = config_for(run, matrix);
  cfg.budget_start = started;
  cfg.integrator_options = s.integrator_options;  // the scenario's (and its variant's) discretization
  std::optional<WarmSource> warm_source;
  if (run.warm_start) {
    WarmStart w = warm_start_from(s, cfg, matrix.warm_goal_offset);
    cfg.budget_start = std::chrono::steady_clock::now();  // the source is untimed: the timed run's own budget
    warm_source = w.source;
    cfg.warm_start = std::move(w.solutions);
  }
  const PipelineResult r = run_pipeline(s, cfg);
  RunRecord record = make_run_record(r);
  write_run_files(run_dir, r, record);
  record.scenario_info = scenario_json(r.scenario);
  record.warm_source = warm_source;
  return record;
}

ScenarioInfo describe_scenario(const RunSpec& run) {
  const Scenario file = load_scenario(run.scenario);
  const Scenario s = scenario_for(run);  // checks the variant
  if (run.goal) check_goal(s, *run.goal, s.name + ": goals");  // finite and ahead of the robot, up front
  ScenarioInfo info{s.approach, run.goal.value_or(s.goal), file.delta, file.T_t};
  info.intervals = s.N_t() + s.N_s();
  info.rk4_substeps = s.integrator_options.rk4_substeps;
  info.subpoints = s.constraints_at_subpoints;
  return info;
}

}  // namespace tb::suite
