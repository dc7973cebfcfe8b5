#include "bench/lib/suite_csv.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace tb::suite {

const std::vector<std::string>& runs_columns() {
  static const std::vector<std::string> kColumns = {
      "run_id",           "scenario",         "approach",        "nlp",           "goal",          "backend",
      "integrator",       "hessian",          "tol",             "warm_start",    "repeat",        "status",
      "success",          "iterations",       "objective",       "primal_inf",    "dual_inf",      "wall_s",
      "cpu_s",            "f_evals",          "grad_evals",      "con_evals",     "jac_evals",     "hess_evals",
      "landing_error_m",  "min_margin_knots", "min_margin_fine", "max_bound_violation", "final_speed", "t_eval_s",
      "t_linalg_s",       "rhs_evals",        "sens_evals",      "objective_gap", "solver_says_success"};
  return kColumns;
}

const std::vector<std::string>& history_columns() {
  static const std::vector<std::string> kColumns = {"run_id", "nlp", "iter", "objective", "primal_inf", "dual_inf",
                                                    "step"};
  return kColumns;
}

CsvRow::CsvRow(const std::vector<std::string>* columns) : columns_(columns), values_(columns->size()) {}

CsvRow& CsvRow::set(const std::string& column, const std::string& value) {
  const auto it = std::find(columns_->begin(), columns_->end(), column);
  if (it == columns_->end()) throw std::logic_error("CSV: no column '" + column + "'");
  values_[static_cast<size_t>(it - columns_->begin())] = value;
  return *this;
}

CsvRow& CsvRow::set(const std::string& column, double value) {
  if (std::isnan(value)) return set(column, std::string("nan"));
  if (std::isinf(value)) return set(column, std::string(value > 0 ? "inf" : "-inf"));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  return set(column, std::string(buf));
}

CsvRow& CsvRow::set(const std::string& column, long value) { return set(column, std::to_string(value)); }

const std::string& CsvRow::get(const std::string& column) const {
  const auto it = std::find(columns_->begin(), columns_->end(), column);
  if (it == columns_->end()) throw std::logic_error("CSV: no column '" + column + "'");
  return values_[static_cast<size_t>(it - columns_->begin())];
}

std::string csv_escape(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    line += csv_escape(fields[i]);
  }
  return line;
}

int CsvTable::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

CsvTable read_csv(const std::string& path) {
  CsvTable t;
  std::ifstream in(path, std::ios::binary);
  if (!in) return t;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> rec;
  std::string field;
  bool quoted = false, any = false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < s.size() && s[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
      continue;
    }
    if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      rec.push_back(field);
      field.clear();
      any = true;
    } else if (c == '\n') {
      rec.push_back(field);
      records.push_back(rec);
      rec.clear();
      field.clear();
      any = false;
    } else if (c != '\r') {
      field += c;
      any = true;
    }
  }
  (void)any;  // a record without its final newline was cut off mid-write: dropped.
  if (records.empty()) return t;
  t.header = records.front();
  for (size_t i = 1; i < records.size(); ++i) {
    if (records[i].size() == 1 && records[i][0].empty()) continue;  // blank line
    records[i].resize(t.header.size());
    t.rows.push_back(records[i]);
  }
  return t;
}

CsvAppender::CsvAppender(const std::string& path, const std::vector<std::string>& columns) : path_(path) {
  const CsvTable existing = read_csv(path);
  bool need_header = existing.header.empty();
  if (!need_header && existing.header != columns)
    throw std::runtime_error(path + ": existing file has other columns (header '" + csv_line(existing.header) +
                             "'); use another --out folder");
  if (!need_header) {
    // Drop a row cut off by an interrupted write, so that appending starts on a fresh line.
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string s = ss.str();
    if (!s.empty() && s.back() != '\n') {
      s.erase(s.find_last_of('\n') + 1);
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out << s;
    }
  }
  f_ = std::fopen(path.c_str(), "ab");
  if (!f_) throw std::runtime_error(path + ": cannot open for writing");
  if (need_header) {
    const std::string line = csv_line(columns) + "\n";
    std::fputs(line.c_str(), f_);
    std::fflush(f_);
  }
}

CsvAppender::~CsvAppender() {
  if (f_) std::fclose(f_);
}

void CsvAppender::append(const std::vector<std::string>& fields) {
  const std::string line = csv_line(fields) + "\n";
  if (std::fputs(line.c_str(), f_) < 0 || std::fflush(f_) != 0) throw std::runtime_error(path_ + ": write failed");
}

void write_csv_atomic(const std::string& path, const CsvTable& table) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
    out << csv_line(table.header) << "\n";
    for (const auto& r : table.rows) out << csv_line(r) << "\n";
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

namespace {
bool parse_double(const std::string& s, double* v) {
  if (s.empty()) return false;
  try {
    size_t used = 0;
    *v = std::stod(s, &used);
    return used == s.size();
  } catch (const std::exception&) {
    return false;
  }
}
}  // namespace

int fill_objective_gap(CsvTable& runs) {
  const int c_sc = runs.column("scenario"), c_goal = runs.column("goal"), c_nlp = runs.column("nlp"),
            c_int = runs.column("integrator"), c_succ = runs.column("success"), c_obj = runs.column("objective"),
            c_gap = runs.column("objective_gap");
  if (c_sc < 0 || c_goal < 0 || c_nlp < 0 || c_int < 0 || c_succ < 0 || c_obj < 0 || c_gap < 0) return 0;
  auto key = [&](const std::vector<std::string>& r) {
    return r[c_sc] + "\x1f" + r[c_goal] + "\x1f" + r[c_nlp] + "\x1f" + r[c_int];
  };
  std::map<std::string, double> best;
  for (const auto& r : runs.rows) {
    double f = 0;
    if (r[c_succ] != "1" || !parse_double(r[c_obj], &f) || !std::isfinite(f)) continue;
    auto [it, inserted] = best.emplace(key(r), f);
    if (!inserted) it->second = std::min(it->second, f);
  }
  int filled = 0;
  for (auto& r : runs.rows) {
    double f = 0;
    const auto it = best.find(key(r));
    if (it == best.end() || !parse_double(r[c_obj], &f) || !std::isfinite(f)) {
      r[c_gap].clear();
      continue;
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", std::abs(f - it->second) / std::max(1.0, std::abs(it->second)));
    r[c_gap] = buf;
    ++filled;
  }
  return filled;
}

}  // namespace tb::suite
