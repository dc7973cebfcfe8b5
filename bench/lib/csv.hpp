// The one CSV writer and reader of bench/: runs.csv, history.csv (suite and solve), trajectory.csv and the
// max-range CSV all go through it, so they share one number format and one quoting rule.
#pragma once

#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "problem/common/text.hpp"  // format_number: the number format of every CSV

namespace tb {

/// One column of a CSV file as its data dictionary (COLUMNS.md) describes it.
struct ColumnDoc {
  std::string name;
  std::string unit;     ///< "s", "m", "N m", "count", "0/1", "mixed", ...; empty: none
  std::string meaning;
};

/// Reads format_number's text (and any decimal or scientific number) back; NaN for anything else.
double read_number(const std::string& text);

/// Quotes a field when it holds a comma, a quote or a line break (RFC 4180).
std::string csv_escape(const std::string& field);
/// One line (no newline) of escaped fields.
std::string csv_line(const std::vector<std::string>& fields);
/// A header line and the rows, each line ended by "\n".
void write_csv(std::ostream& os, const std::vector<std::string>& columns,
               const std::vector<std::vector<std::string>>& rows);

/// One CSV row addressed by column name; columns never set are written empty.
class CsvRow {
 public:
  explicit CsvRow(const std::vector<std::string>* columns);
  /// Sets a field; throws std::logic_error for a column the file does not have.
  CsvRow& set(const std::string& column, const std::string& value);
  CsvRow& set(const std::string& column, double value);  ///< format_number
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
/// after every row so that an interrupted run keeps every finished row. Throws std::runtime_error if
/// an existing file's header differs from `columns` (resuming into another format).
class CsvAppender {
 public:
  CsvAppender(const std::string& path, const std::vector<std::string>& columns);
  ~CsvAppender();
  CsvAppender(const CsvAppender&) = delete;
  CsvAppender& operator=(const CsvAppender&) = delete;
  /// Throws std::runtime_error naming the file and the OS's reason when the row cannot be written whole.
  void append(const std::vector<std::string>& fields);

 private:
  void append_line(const std::string& line);
  std::FILE* f_ = nullptr;
  std::string path_;
};

/// Writes a whole table to `path` atomically (a temporary file renamed over it).
void write_csv_atomic(const std::string& path, const CsvTable& table);
/// Writes `text` to path + ".tmp", flushes it to the disk (fsync) and renames it onto `path`, so a reader
/// never sees half a file; throws std::runtime_error("<file>: cannot <step>: <the OS's reason>") when any
/// step fails (the temporary file is removed).
void write_text_atomic(const std::string& path, const std::string& text);

}  // namespace tb
