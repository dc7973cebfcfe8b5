// The suite's CSV files: runs.csv (the documented columns, in order) and history.csv, written row by
// row through csv.hpp's one writer, and read back for --resume and the final objective_gap pass.
#pragma once

#include <string>
#include <vector>

#include "bench/lib/csv.hpp"
#include "bench/lib/run_record.hpp"

namespace tb::suite {

/// runs.csv's columns, in order, with unit and meaning: the one list runs_columns() and COLUMNS.md come from.
const std::vector<ColumnDoc>& runs_column_docs();
/// runs.csv's column names, in order (README "runs.csv").
const std::vector<std::string>& runs_columns();
/// COLUMNS.md, the data dictionary written into every results folder: every column of runs.csv and
/// history.csv with its unit and meaning, from runs_column_docs() and history_column_docs().
std::string columns_markdown();
/// The suite's history.csv: run_id, then solve's history_columns() (run_record.hpp).
const std::vector<std::string>& suite_history_columns();

/// Fills objective_gap = |f - f_best| / max(1, |f_best|) in every row with an objective, f_best being the
/// smallest objective among rows with nlp_solved == 1 of the same NLP (scenario, goal, nlp, integrator);
/// rows of NLPs that no run solved get an empty gap. Returns how many rows got a gap.
int fill_objective_gap(CsvTable& runs);

}  // namespace tb::suite
