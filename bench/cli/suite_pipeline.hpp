// What one suite run does in its child process: load the scenario (and its horizon variant), solve its
// pipeline with run_pipeline, write the run's files, and return the summary for runs.csv.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "bench/cli/pipeline.hpp"
#include "bench/cli/suite_runner.hpp"
#include "problem/scenario.hpp"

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

/// Options of the suite's own KKT measurement (the verified success, README "Verified success"):
/// - active_tol = max(1e-4, 10 tol): a bound or constraint side within active_tol * max(1, |b|) may carry a
///   multiplier (an epsilon-active set). Interior-point points keep slacks ~ mu / z from their active sides:
///   on paper-a2-torque70, Ipopt's solution at tol 1e-6 has two active balance rows at 1.9e-6, which an
///   active_tol of 1e-6 misses (stationarity 0.18 instead of 7.7e-8). Ipopt itself accepts complementarity
///   up to 1e-4 (compl_inf_tol).
/// - ls_regularization = 1e-13: with measure_kkt's default 1e-10 the two refinement steps leave the
///   least-squares residual far above the point's true stationarity (paper-a2, Ipopt's solution: 8.3e-4
///   unscaled where a dense QR gives 2.7e-6 and 1e-13 gives 2.4e-6).
KktOptions verification_options(double tol);

/// The suite's verification of every NLP of a pipeline result: each NLP rebuilt from the scenario (and the
/// previous NLP's solution, as run_pipeline chains them) with a fresh integrator of the run's kind, and
/// measure_kkt at the returned point with least-squares multipliers (verification_options). One entry per
/// attempted NLP.
std::vector<KktMeasure> verify_pipeline(const PipelineResult& r, double tol);

/// Solves the run (a warm run first solves goal + warm_goal_offset cold, untimed, and starts from its
/// solution), writes trajectory.csv, summary.json and history.csv into run_dir (output_results.hpp), and
/// returns summary.json plus "suite_verified" in every NLP (verify_pipeline: primal_inf, bound_violation,
/// dual_inf, complementarity, message), "history" (rows nlp, iter, objective, primal_inf, dual_inf, step), "scenario_info"
/// (scenario_json) and, for a warm run, "warm_source" {goal, status}.
nlohmann::json pipeline_run(const RunSpec& run, const Matrix& matrix, const std::string& run_dir);

/// Loads every run's scenario once (bad input throws before anything runs).
ScenarioInfo describe_scenario(const RunSpec& run);

}  // namespace tb::suite
