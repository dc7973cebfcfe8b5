// The per problem x backend comparison that `throwbench suite` prints at its end and `suite --summary DIR`
// prints for a folder: the report's own aggregation (reports/tbreport/stats.py, Cell), so the two agree.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bench/lib/csv.hpp"

namespace tb::suite {

/// All repetitions of one solver on one problem, aggregated as the report does over the overall rows:
/// a problem is (scenario, goal_m, integrator, tol, warm_start); a solver the backend, "-qn" appended when a
/// backend that can use exact Hessians ran quasi-Newton (SLSQP always does, no suffix). A run counts when it
/// is nlp_solved (the backend's verdict, as every comparison of the report); the cell is solved when at least
/// half its runs are. Times and iterations are over the nlp_solved runs only; NaN where there is none.
struct SummaryCell {
  std::string problem;  ///< "paper-a2 (goal 13, rk4, tol 1e-06, cold)", as the report writes it
  std::string solver;
  int runs = 0, nlp_solved = 0, timeouts = 0;
  bool solved = false;
  double median_s, min_s, max_s;  ///< wall time of the nlp_solved runs (median: NaN unless solved)
  double cpu_median_s, cpu_min_s, cpu_max_s;  ///< CPU time of the nlp_solved runs, the same way
  double iterations;              ///< median over the nlp_solved runs
  double x_best, x_ipopt;         ///< median CPU time / the fastest solved solver's, / ipopt's (NaN when either is unsolved)
};

/// The runs.csv columns summarize() reads.
const std::vector<std::string>& summary_columns();

/// DIR/runs.csv for summarize(); throws std::invalid_argument("<what>: ...") when the file is missing or lacks
/// a column summarize() reads (a folder of another version).
CsvTable read_runs_for_summary(const std::string& dir, const std::string& what);

/// The cells in the report's order: problems sorted by their text, solvers ipopt, sqp, slsqp (then others).
std::vector<SummaryCell> summarize(const CsvTable& runs);

/// summarize() as text: one block per problem, one line per solver; "—" where a figure does not exist.
std::string summary_table(const CsvTable& runs);

/// One problem and solver of two results folders side by side (`throwbench compare BASE NEW`).
struct Comparison {
  std::string problem, solver;
  std::optional<SummaryCell> base, fresh;  ///< absent: the folder has no run of it
  double ratio;                            ///< fresh / base median CPU time; NaN unless both are solved
  std::string note;                        ///< whether the difference is within the runs' own spread
};
/// The cells of both folders in the report's order (BASE's, then those only NEW has). The difference of two
/// solved cells is within the runs' own spread when their CPU-time ranges [min, max] over the nlp_solved runs
/// overlap (each needs two runs to have a spread at all).
std::vector<Comparison> compare_folders(const CsvTable& base, const CsvTable& fresh);
std::string comparison_table(const std::vector<Comparison>& rows);

}  // namespace tb::suite
