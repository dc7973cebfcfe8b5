// The suite's CSV files: runs.csv (the documented columns, in order) and history.csv, written row by
// row and flushed, and read back for --resume and the final objective_gap pass.
#pragma once

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace tb::suite {

/// runs.csv's columns, in order (README "runs.csv").
const std::vector<std::string>& runs_columns();
/// history.csv's columns: run_id, nlp, iter, objective, primal_inf, dual_inf, step.
const std::vector<std::string>& history_columns();

/// One CSV row addressed by column name; columns never set are written empty.
class CsvRow {
 public:
  explicit CsvRow(const std::vector<std::string>* columns = &runs_columns());
  /// Sets a field; throws std::logic_error for a column the file does not have.
  CsvRow& set(const std::string& column, const std::string& value);
  CsvRow& set(const std::string& column, double value);  ///< %.10g; NaN as "nan"; +-inf as "inf"/"-inf"
  CsvRow& set(const std::string& column, long value);
  CsvRow& set(const std::string& column, int value) { return set(column, static_cast<long>(value)); }
  CsvRow& set(const std::string& column, bool value) { return set(column, std::string(value ? "1" : "0")); }
  CsvRow& set(const std::string& column, const char* value) { return set(column, std::string(value)); }
  const std::string& get(const std::string& column) const;
  const std::vector<std::string>& values() const { return values_; }
  std::vector<std::string>& values() { return values_; }

 private:
  const std::vector<std::string>* columns_;
  std::vector<std::string> values_;
};

/// Quotes a field when it holds a comma, a quote or a line break (RFC 4180).
std::string csv_escape(const std::string& field);
/// One line (no newline) of escaped fields.
std::string csv_line(const std::vector<std::string>& fields);

/// A parsed CSV file: header and rows (RFC 4180 quoting).
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const;  ///< index, or -1
};
/// Reads a CSV file; an absent file gives an empty table. A last line without its newline (a row cut off
/// by a crash) is dropped.
CsvTable read_csv(const std::string& path);

/// Appends rows to a CSV file, writing the header first when the file is new or empty, and flushing
/// after every row so that an interrupted suite keeps every finished row. Throws std::runtime_error if
/// an existing file's header differs from `columns` (resuming into another format).
class CsvAppender {
 public:
  CsvAppender(const std::string& path, const std::vector<std::string>& columns);
  ~CsvAppender();
  CsvAppender(const CsvAppender&) = delete;
  CsvAppender& operator=(const CsvAppender&) = delete;
  void append(const std::vector<std::string>& fields);

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
};

/// Writes a whole table to `path` atomically (a temporary file renamed over it).
void write_csv_atomic(const std::string& path, const CsvTable& table);

/// Fills objective_gap = |f - f_best| / max(1, |f_best|) in every row with an objective, f_best being the
/// smallest objective among rows with success == 1 of the same NLP (scenario, goal, nlp, integrator);
/// rows of NLPs that no run solved get an empty gap. Returns how many rows got a gap.
int fill_objective_gap(CsvTable& runs);

}  // namespace tb::suite
