// The run record: everything one run of an approach's pipeline produced, as figures (per NLP and over the
// whole run), the verified verdict with its measures, and the options given and used. It is made once from
// the PipelineResult (make_run_record), written once as JSON (summary.json, result.json) and read back
// (from_json) by whoever tabulates it: `solve`, the suite's runs.csv rows and max-range's CSV rows use the
// same record and compute nothing again.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "backends/nlp/solver.hpp"
#include "bench/lib/csv.hpp"
#include "bench/lib/isolation.hpp"
#include "bench/lib/pipeline.hpp"
#include "problem/ocp/validation.hpp"

namespace tb {

/// A solver's figures: of one NLP as the backend reports them, or (RunRecord::total) over a run's NLPs.
struct SolveFigures {
  long iterations = 0;
  double objective = 0, primal_inf = 0, dual_inf = 0;  ///< the solver's own
  double wall_s = 0, cpu_s = 0, t_eval_s = 0, t_linalg_s = 0;
  long f_evals = 0, grad_evals = 0, con_evals = 0, jac_evals = 0, hess_evals = 0;
  long rhs_evals = 0, sens_evals = 0;  ///< the integrator's
};

/// The measure behind the verified success (measure_kkt with verification_options, pipeline.hpp), whose
/// rule is tb::verified_success. A point it cannot measure has +infinity (JSON null).
struct VerifiedFigures {
  double primal_inf = 0, bound_violation = 0, dual_inf = 0, complementarity = 0;
  std::string message;
};

struct NlpRecord {
  std::string nlp;  ///< "(14)", ..., "(26)"
  int num_variables = 0, num_constraints = 0;
  long nnz_jacobian = 0, nnz_hessian = 0;  ///< structural nonzeros (the Hessian's lower triangle)
  std::string status, native_status, message;
  bool solver_says_success = false;
  bool success = false;  ///< verified (NlpRun::success)
  SolveFigures figures;
  VerifiedFigures verified;
};

/// One iteration of one NLP: history.csv's row.
struct HistoryRow {
  std::string nlp;
  IterationRecord it;
};
/// history.csv's columns with unit and meaning (solve's; the suite's puts run_id in front): nlp, iter,
/// objective, primal_inf, dual_inf, step_length, step_norm, barrier_mu, penalty, qp_iterations, wall_s, cpu_s,
/// kkt_primal_inf, kkt_dual_inf.
const std::vector<ColumnDoc>& history_column_docs();
/// Their names, in order.
const std::vector<std::string>& history_columns();
/// The row's fields in history_columns() order, numbers as format_number (csv.hpp).
std::vector<std::string> history_fields(const HistoryRow& h);

/// Where a warm run's start came from (the suite's warm runs).
struct WarmSource {
  double goal = 0;
  std::string status;
  bool used = false;  ///< every NLP of the source returned a point (else the run started cold)
};

struct RunRecord {
  /// False for a run that returned nothing (timeout, crash, error): only status, times and message hold.
  bool completed = true;
  // What was solved, and how: the options given and used.
  std::string scenario, source;
  int approach = -1;
  double goal = 0;
  std::string backend, integrator;
  HessianMode hessian_given = HessianMode::kExact, hessian_used = HessianMode::kExact;
  double tol = 0, time_limit_s = 0;
  int max_iter = 0;
  /// The discretization used: {delta, N_t, N_s, rk4_substeps, rtol, atol, constraints_at_interval_end,
  /// constraints_at_subpoints} and, for a refined run (run_pipeline_refined), refine_levels: the
  /// rk4_substeps of every level tried (the last is rk4_substeps)
  /// (null for a run that returned nothing).
  nlohmann::json discretization;
  // Verdicts (README "Verdicts").
  std::string status;  ///< the first failure of the pipeline or success; or timeout / crash / error
  bool nlp_solved = false;       ///< PipelineResult::nlp_solved (verified KKT, tb::verified_success)
  bool plan_consistent = false;  ///< PipelineResult::plan_consistent (tb::plan_consistent of `validation`)
  std::string plan_check;        ///< why the plan is not consistent (empty when it is)
  /// Closed-loop execution of the plan; nullopt = not run (JSON null, an empty CSV field).
  std::optional<bool> executable;
  /// Its figures (ExecutionResult; NaN and empty when not run): why not executable, the landing error,
  /// the smallest normal force of any support, the largest tracking torque added to the plan, the end
  /// speed, and the plan's landing sensitivity max_i ||d x_land / d x_i||.
  struct Execution {
    std::string check;
    double landing_error_m = std::nan(""), min_support_force = std::nan(""), tracking_torque_max = std::nan("");
    double end_speed = std::nan(""), sensitivity = std::nan("");
  } execution;
  /// success = nlp_solved && plan_consistent (PipelineResult::success).
  bool success() const { return nlp_solved && plan_consistent; }
  bool solver_says_success = false;  ///< every NLP's backend said success
  std::vector<NlpRecord> nlps;
  SolveFigures total;  ///< sums over the NLPs; primal_inf, dual_inf: the solver's maxima
  /// Maxima over the NLPs of their verified primal_inf and dual_inf (a measure that is NaN counting as +inf);
  /// bound_violation and complementarity unused.
  VerifiedFigures verified;
  // The whole motion.
  double motion_cost = 0;
  int release_index = 0;
  double release_time = 0, flight_time = 0, landing_x = 0, range = 0;
  double release_position[2] = {0, 0}, release_velocity[2] = {0, 0};
  Validation validation;
  std::string message;
  // result.json only.
  std::vector<HistoryRow> history;
  nlohmann::json scenario_info;  ///< null, or the suite's scenario_json
  std::optional<WarmSource> warm_source;
};

/// The record of a finished pipeline: r's figures, the aggregation over its NLPs (sum_over_nlps), and
/// r.hessian_given / r.config's mode as the Hessian given / used.
RunRecord make_run_record(const PipelineResult& r);

/// Fills record.total, record.verified and record.solver_says_success from record.nlps: the one place where
/// a run's NLPs are summed.
void sum_over_nlps(RunRecord& record);

/// A record of a run that returned nothing: `status` ("timeout", "crash", "error"), the child's times.
RunRecord failed_record(const std::string& status, const std::string& message, double wall_s, double cpu_s);

/// Which fields to_json writes: summary.json's, or result.json's (those plus history, scenario_info and
/// warm_source).
enum class RecordJson { kSummary, kResult };

/// summary.json: scenario, source, approach, goal, backend, integrator, hessian (the mode used),
/// hessian_given, tol, max_iter, time_limit_s, discretization (when known: delta, N_t, N_s, rk4_substeps,
/// rtol, atol, constraints_at_interval_end, constraints_at_subpoints, refine_levels when refined), status, success (nlp_solved && plan_consistent), nlp_solved,
/// plan_consistent, plan_check, executable (null: not run), solver_says_success, nlps (each:
/// nlp, num_variables, num_constraints, nnz_jacobian, nnz_hessian, status, native_status, message, solver_says_success, success,
/// iterations, objective, primal_inf, dual_inf, wall_s, cpu_s, t_eval_s, t_linalg_s, f_evals, grad_evals,
/// con_evals, jac_evals, hess_evals, rhs_evals, sens_evals, verified {primal_inf, bound_violation, dual_inf,
/// complementarity, message}), the same figures over all NLPs (sums; primal_inf, dual_inf the solver's
/// maxima), verified {primal_inf, dual_inf} (the maxima), motion_cost, release_index, release_time,
/// release_position [x, z], release_velocity [vx, vz], flight_time, landing_x, range, validation (every field
/// of tb::Validation under its name), plan_tolerances (the PlanTolerances of plan_consistent: defect, bound,
/// margin, landing, rest, accuracy_fraction; written, not read back), message. NaN and
/// infinities are written as null. result.json adds history (rows of history_fields), scenario_info and,
/// for warm runs, warm_source {goal, status, used}.
nlohmann::json to_json(const RunRecord& record, RecordJson fields = RecordJson::kSummary);

/// The record to_json wrote (either set of fields). Throws std::invalid_argument for JSON that is no record.
RunRecord run_record_from_json(const nlohmann::json& j);

/// The record an isolated child returned (run_record_from_json of its JSON); for a child that returned
/// nothing, or JSON that is no record ("crash"), failed_record with child_status and the child's times.
RunRecord record_of_child(const ChildResult& child);

}  // namespace tb
