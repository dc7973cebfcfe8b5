#include "bench/lib/csv.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace tb {

double read_number(const std::string& text) {
  double v = std::numeric_limits<double>::quiet_NaN();
  const char* b = text.data();
  const char* e = b + text.size();
  if (b != e && *b == '+') ++b;  // from_chars does not take a leading '+'
  const auto [end, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && end == e && b != e ? v : std::numeric_limits<double>::quiet_NaN();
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

void write_csv(std::ostream& os, const std::vector<std::string>& columns,
               const std::vector<std::vector<std::string>>& rows) {
  os << csv_line(columns) << "\n";
  for (const auto& r : rows) os << csv_line(r) << "\n";
}

CsvRow::CsvRow(const std::vector<std::string>* columns) : columns_(columns), values_(columns->size()) {}

CsvRow& CsvRow::set(const std::string& column, const std::string& value) {
  const auto it = std::find(columns_->begin(), columns_->end(), column);
  if (it == columns_->end()) throw std::logic_error("CSV: no column '" + column + "'");
  values_[static_cast<size_t>(it - columns_->begin())] = value;
  return *this;
}

CsvRow& CsvRow::set(const std::string& column, double value) { return set(column, format_number(value)); }

CsvRow& CsvRow::set(const std::string& column, long value) { return set(column, std::to_string(value)); }

const std::string& CsvRow::get(const std::string& column) const {
  const auto it = std::find(columns_->begin(), columns_->end(), column);
  if (it == columns_->end()) throw std::logic_error("CSV: no column '" + column + "'");
  return values_[static_cast<size_t>(it - columns_->begin())];
}

int CsvTable::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The records of an RFC 4180 text; a last record without its newline (cut off mid-write) is dropped.
std::vector<std::vector<std::string>> parse_records(const std::string& s) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> rec;
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (quoted) {
      if (c != '"') {
        field += c;
      } else if (i + 1 < s.size() && s[i + 1] == '"') {
        field += '"';
        ++i;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rec.push_back(field);
      field.clear();
    } else if (c == '\n') {
      rec.push_back(field);
      records.push_back(rec);
      rec.clear();
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  return records;
}

}  // namespace

CsvTable read_csv(const std::string& path) {
  CsvTable t;
  if (!std::filesystem::exists(path)) return t;
  std::vector<std::vector<std::string>> records = parse_records(read_all(path));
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
  const bool need_header = existing.header.empty();
  if (!need_header && existing.header != columns)
    throw std::runtime_error(path + ": existing file has other columns (header '" + csv_line(existing.header) +
                             "'); use another --out folder");
  if (!need_header) {
    // Drop a row cut off by an interrupted write, so that appending starts on a fresh line.
    std::string s = read_all(path);
    if (!s.empty() && s.back() != '\n') {
      s.erase(s.find_last_of('\n') + 1);
      write_text_atomic(path, s);
    }
  }
  f_ = std::fopen(path.c_str(), "ab");
  if (!f_) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  if (need_header) append_line(csv_line(columns) + "\n");
}

void CsvAppender::append_line(const std::string& line) {
  errno = 0;
  if (std::fputs(line.c_str(), f_) < 0 || std::fflush(f_) != 0)
    throw std::runtime_error(path_ + ": cannot write: " + std::strerror(errno != 0 ? errno : EIO));
}

CsvAppender::~CsvAppender() {
  if (f_) std::fclose(f_);
}

void CsvAppender::append(const std::vector<std::string>& fields) { append_line(csv_line(fields) + "\n"); }

void write_csv_atomic(const std::string& path, const CsvTable& table) {
  std::ostringstream text;
  write_csv(text, table.header, table.rows);
  write_text_atomic(path, text.str());
}

void write_text_atomic(const std::string& path, const std::string& text) {
  // Every step checked with the OS's reason: a full disk shows at write, fsync or close, a read-only
  // folder at open; the temporary file never replaces `path` unless it is whole.
  const std::string tmp = path + ".tmp";
  auto fail = [](const std::string& file, const char* what, int err) {
    throw std::runtime_error(file + ": cannot " + what + ": " + std::strerror(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(tmp, "open for writing", errno);
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      ::unlink(tmp.c_str());
      fail(tmp, "write", err);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 && errno != EINVAL) {  // EINVAL: a file that cannot be synced (e.g. a pipe)
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(tmp, "flush", err);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(tmp, "close", err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "replace", err);
  }
}

}  // namespace tb
