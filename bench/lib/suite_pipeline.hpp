// What one suite run does in its child process: load the scenario (and its horizon variant), solve its
// pipeline with run_pipeline, write the run's files, and return its run record.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/run_record.hpp"
#include "bench/lib/suite_runner.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::suite {

/// The scenario of a run: the file's, with the variant's delta / T_t. Throws std::invalid_argument naming
/// the scenario and the sweep key when delta does not divide T_t or T_s.
Scenario scenario_for(const RunSpec& run);

/// The RunConfig of a run: backend, integrator, hessian, tolerance, the matrix's max_iter, a solver time
/// limit of timeout_s per NLP, the goal override.
RunConfig config_for(const RunSpec& run, const Matrix& matrix);

/// The robot's parameters and the horizon (T_t, T_s, delta, N_t, N_s, rho, balance, bounds) as JSON, for
/// the report's figures.
nlohmann::json scenario_json(const Scenario& s);


/// A warm run's start (the suite's warm_start = "warm"): `s` solved cold with `cfg` at its goal (cfg.goal, else
/// the scenario's) + goal_offset, as run_pipeline solves it (untimed by the caller). `solutions` are its NLPs'
/// solutions (primal and multipliers), one per NLP as RunConfig::warm_start takes them, when every NLP of the
/// pipeline was attempted (source.used), else empty: the run then starts cold. nlp_solved: the source's verdict.
struct WarmStart {
  WarmSource source;
  std::vector<SolveSummary> solutions;
  bool nlp_solved = false;
};
WarmStart warm_start_from(const Scenario& s, const RunConfig& cfg, double goal_offset);

/// Solves the run (a warm run first solves goal + warm_goal_offset cold, untimed, and starts from its
/// solution), writes trajectory.csv, summary.json and history.csv into run_dir (output_results.hpp), and
/// returns the run's record with scenario_info (scenario_json) and, for a warm run, warm_source.
RunRecord pipeline_run(const RunSpec& run, const Matrix& matrix, const std::string& run_dir);

/// Loads every run's scenario once (bad input throws before anything runs).
ScenarioInfo describe_scenario(const RunSpec& run);

}  // namespace tb::suite
