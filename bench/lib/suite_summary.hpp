// The per problem x backend comparison that `throwbench suite` prints at its end and `suite --summary DIR`
// prints for a folder: the report's own aggregation (reports/tbreport/stats.py, Cell), so the two agree.
#pragma once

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
  double iterations;              ///< median over the nlp_solved runs
  double x_best, x_ipopt;         ///< median / the fastest solved solver's, / ipopt's (NaN when either is unsolved)
};

/// The cells in the report's order: problems sorted by their text, solvers ipopt, sqp, slsqp (then others).
std::vector<SummaryCell> summarize(const CsvTable& runs);

/// summarize() as text: one block per problem, one line per solver; "—" where a figure does not exist.
std::string summary_table(const CsvTable& runs);

}  // namespace tb::suite
