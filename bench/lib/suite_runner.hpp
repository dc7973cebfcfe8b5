// The suite's scheduler: every run in a forked child process under a hard wall-clock kill, its result
// (JSON) handed to the parent through a file, rows appended to runs.csv and history.csv as each run
// ends, --resume, progress and ETA on stderr, the objective_gap pass at the end.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"

namespace tb::suite {

// The verified-success rule (tb::verified_success, kVerifyFactor) is bench/lib/pipeline.hpp's.

/// How a child process ended.
struct ChildResult {
  enum class Kind { kOk, kTimeout, kCrash, kError };
  Kind kind = Kind::kError;
  nlohmann::json value;  ///< what the function returned (kOk)
  std::string message;   ///< exception text (kError) or signal (kCrash)
  double wall_s = 0;     ///< child's lifetime [s]
  double cpu_s = 0;      ///< child's user + system CPU time [s]
};

/// Runs fn() in a forked child and waits at most timeout_s wall-clock seconds, then kills it (SIGKILL),
/// so a hanging solver cannot hang the caller. The child writes fn's JSON to result_path (then renamed
/// into place), and its stdout/stderr to log_path when given. Exceptions in fn become kError.
ChildResult run_isolated(const std::function<nlohmann::json()>& fn, double timeout_s, const std::string& result_path,
                         const std::string& log_path = "");

/// What one run returns (in the child) for the parent to tabulate: the JSON of output_results'
/// summary_json (approach, goal, status, motion_cost, nlps[] with nlp, status, solver_says_success,
/// iterations, objective, wall_s, cpu_s, t_eval_s, t_linalg_s, *_evals, rhs_evals, sens_evals and
/// verified {primal_inf, bound_violation, dual_inf}, validation {...}) plus "history": rows [nlp, iter,
/// objective, primal_inf, dual_inf, step]. It is kept as runs/<run_id>/result.json.
using RunFunction = std::function<nlohmann::json(const RunSpec& run, const Matrix& matrix, const std::string& run_dir)>;

/// Approach and goal of a scenario (for the rows of runs that returned nothing, e.g. timeouts), and a
/// check that it loads. Throws std::invalid_argument naming the scenario when it does not.
struct ScenarioInfo {
  int approach = -1;
  double goal = 0;
  double delta = 0, T_t = 0;  ///< the scenario file's own (a sweep value equal to it is no variant)
};
using ScenarioDescriber = std::function<ScenarioInfo(const RunSpec& run)>;

struct SuiteOptions {
  std::string out_dir;      ///< results folder (created)
  int repeat = 0;           ///< > 0 overrides the matrix's repeat
  double timeout_s = 0;     ///< > 0 overrides the matrix's timeout_s
  bool resume = false;      ///< skip runs already in out_dir/runs.csv
  bool progress = true;     ///< progress lines on stderr
  std::string command_line; ///< recorded in meta.json
};

struct SuiteTotals {
  int planned = 0, skipped = 0, ran = 0, succeeded = 0, timeouts = 0, errors = 0;
  double elapsed_s = 0;
};

/// Runs the matrix. Without `resume`, an out_dir that already holds runs.csv is refused
/// (std::invalid_argument naming --out). Returns the totals; run failures are rows, not exceptions.
SuiteTotals run_suite_matrix(const Matrix& matrix, const SuiteOptions& options, const RunFunction& fn,
                             const ScenarioDescriber& describe);

/// The rows of one run: one per NLP of its pipeline (nlp "(14)", ..., "(26)") and one overall row
/// (nlp "all"). `child` is the run's outcome.
std::vector<CsvRow> rows_for_run(const RunSpec& run, const ScenarioInfo& info, const ChildResult& child,
                                 std::vector<std::vector<std::string>>* history);

/// The per scenario x backend comparison printed after a suite (and by `suite --summary DIR`): runs,
/// verified successes, median / min / max wall time of the overall rows, and the ratio of each median to
/// the fastest backend's on that scenario setting.
std::string summary_table(const CsvTable& runs);

/// The run ids present in runs.csv with an overall ("all") row: the runs --resume skips.
std::vector<std::string> completed_run_ids(const CsvTable& runs);

}  // namespace tb::suite
