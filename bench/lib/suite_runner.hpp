// The suite's scheduler: every run in a forked child process under a hard wall-clock kill (isolation.hpp),
// its run record handed to the parent through result.json, rows appended to runs.csv and history.csv as
// each run ends, --resume, progress and ETA on stderr, the objective_gap pass at the end.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "bench/lib/isolation.hpp"
#include "bench/lib/run_record.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_summary.hpp"

namespace tb::suite {

/// What one run does (in the child): solve, write the run's files into run_dir, and return the run's record
/// (run_record.hpp). The scheduler writes it to runs/<run_id>/result.json (to_json, RecordJson::kResult) and
/// reads it back in the parent, which tabulates it as it is.
using RunFunction = std::function<RunRecord(const RunSpec& run, const Matrix& matrix, const std::string& run_dir)>;

/// Approach and goal of a scenario, from the one load that checks it before anything runs (for the rows of
/// runs that returned nothing, e.g. timeouts). Throws std::invalid_argument naming the scenario when it does not.
struct ScenarioInfo {
  int approach = -1;
  double goal = 0;
  double delta = 0, T_t = 0;  ///< the scenario file's own (a sweep value equal to it is no variant)
  /// The run's own size (its variant's discretization), for its expected cost (run_cost.hpp).
  int intervals = 0, rk4_substeps = 1, subpoints = 0;
};
using ScenarioDescriber = std::function<ScenarioInfo(const RunSpec& run)>;

/// Fixed moments of the suite's loop, for SuiteOptions::at_moment.
enum class SuiteMoment {
  kBeforeOverallRow,  ///< a run's history rows and its NLPs' rows are written, its overall row is not yet
  kRunRecorded,       ///< every row of the run is written, the next run not started
};

struct SuiteOptions {
  std::string out_dir;      ///< results folder (created)
  int repeat = 0;           ///< > 0 overrides the matrix's repeat
  double timeout_s = 0;     ///< > 0 overrides the matrix's timeout_s
  bool resume = false;      ///< skip runs already in out_dir/runs.csv
  /// Start out_dir afresh: remove an earlier suite's files and its report's (earlier_suite_files()) first.
  bool force = false;
  bool progress = true;     ///< progress lines on stderr
  std::string command_line; ///< recorded in meta.json
  double kill_grace_s = kKillGrace;  ///< the hard kill at hard_kill_s(timeout, kill_grace_s) (isolation.hpp)
  int jobs = 1;                 ///< runs at once (--jobs), each child on its own CPU of `cpus`
  std::vector<int> cpus;        ///< one CPU per job that runs are pinned to (--pin); empty: not pinned
  int shard_index = 0, shard_count = 1;  ///< --shard K/N: only the runs of shard K (partition_by_cost)
  /// Called in the suite's process at each SuiteMoment with the run's index (from 1): the interruption
  /// tests' deterministic hook (a signal at a known point of the loop); unset in the command.
  std::function<void(SuiteMoment, int run_index)> at_moment;
};

struct SuiteTotals {
  int planned = 0, skipped = 0, ran = 0, succeeded = 0, timeouts = 0, errors = 0;
  double elapsed_s = 0;
  int interrupted = 0;  ///< the signal (SIGINT, SIGTERM, SIGHUP) that stopped the suite, 0 when it ran to its end
  int done() const { return skipped + ran; }  ///< runs with their rows in runs.csv
};

/// The entries of a results folder that a suite and its report write (runs.csv, history.csv, meta.json,
/// COLUMNS.md, runs/; report.md, figures/ and the report's CSVs): what --force removes. Other entries stay
/// (a max_range/ folder of max-range CSVs, put there for the report).
const std::vector<std::string>& earlier_suite_files();

/// Runs the matrix. Without `resume` or `force`, an out_dir that already holds anything (but an empty
/// runs/ and the lock file) is refused (std::invalid_argument naming --out and the first entry); `force`
/// removes earlier_suite_files() first. The folder is locked for the whole suite (FolderLock: a second
/// suite on it is refused naming the holder's PID). Returns the totals; run failures are rows, not
/// exceptions. SIGINT, SIGTERM or SIGHUP stop it (InterruptGuard): the run in progress is ended with its
/// child's whole process group, gets no row and its folder is removed, and the totals say which signal.
SuiteTotals run_suite_matrix(const Matrix& matrix, const SuiteOptions& options, const RunFunction& fn,
                             const ScenarioDescriber& describe);

/// The suite's status of the run in progress on stderr, called with its child's elapsed time while the suite
/// waits: the run ("[i/n] run_id"), "running m:ss" and the latest heartbeat the child wrote into its log.txt.
/// On a terminal one line redrawn in place every kTerminalPeriod (cleared before the run's own line);
/// otherwise a plain line at kPlainFirst, 2 kPlainFirst, ... up to kPlainSlow, then every kPlainSlow.
class RunningStatus {
 public:
  static constexpr double kTerminalPeriod = 1.0, kPlainFirst = 10.0, kPlainSlow = 60.0;
  RunningStatus(bool terminal, std::string run_label, std::string log_path);
  void operator()(double elapsed_s);
  /// Erases a status line drawn on a terminal (nothing otherwise).
  void clear();
  /// The status text at elapsed_s.
  std::string line(double elapsed_s) const;

 private:
  bool terminal_;
  std::string label_, log_;
  double next_s_;
  bool drawn_ = false;
};

/// The matrix's runs as the suite plans them (every scenario loaded and checked, a sweep value equal to the
/// scenario's own made no variant, run ids unique) with each run's expected cost (run_cost.hpp, capped at
/// the matrix's timeout_s: pass the matrix with the timeout the runs get).
struct PlannedRun {
  RunSpec run;
  ScenarioInfo info;
  double cost = 0;
};
std::vector<PlannedRun> plan_suite(const Matrix& matrix, int repeat, const ScenarioDescriber& describe);
/// The runs of shard `index` of `count` (partition_by_cost of the costs), in the matrix's order.
std::vector<PlannedRun> shard_of(const std::vector<PlannedRun>& all, int index, int count);

/// The rows of one run, copied from its record: one per NLP of its pipeline (nlp "(14)", ..., "(26)") and one
/// overall row (nlp "all"); a record that is not `completed` has only its overall row.
std::vector<CsvRow> rows_for_run(const RunSpec& run, const RunRecord& record);
/// The run's rows of the suite's history.csv (suite_history_columns()).
std::vector<std::vector<std::string>> history_rows_for_run(const RunSpec& run, const RunRecord& record);

/// The run ids present in runs.csv with an overall ("all") row: the runs --resume skips.
std::vector<std::string> completed_run_ids(const CsvTable& runs);

}  // namespace tb::suite
