#include "problem/common/toml_reader.hpp"

#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>

namespace tb {

void toml_error(const std::string& source, const std::string& key, const std::string& reason) {
  throw std::invalid_argument(source + ": " + key + ": " + reason);
}

toml::table parse_toml(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw std::invalid_argument(os.str());
  }
}

TomlReader::TomlReader(const toml::table& table, std::string source, std::string prefix)
    : table_(table), source_(std::move(source)), prefix_(std::move(prefix)) {}

void TomlReader::fail(const std::string& key, const std::string& reason) const {
  toml_error(source_, prefix_ + key, reason);
}

void TomlReader::only(const std::set<std::string>& allowed) const {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  only(allowed, "unknown key (expected one of: " + list + ")");
}

void TomlReader::only(const std::set<std::string>& allowed, const std::string& reason) const {
  for (const auto& [k, v] : table_) {
    const std::string key(k.str());
    if (!allowed.count(key)) fail(key, reason);
  }
}

bool TomlReader::has(const std::string& key) const { return static_cast<bool>(table_[key]); }

const toml::node& TomlReader::node(const std::string& key) const {
  const toml::node* n = table_.get(key);
  if (!n) fail(key, "missing");
  return *n;
}

double TomlReader::as_number(const toml::node& n, const std::string& key) const {
  if (auto i = n.value_exact<int64_t>()) return static_cast<double>(*i);
  if (auto d = n.value_exact<double>()) return *d;
  fail(key, "must be a number");
}

double TomlReader::number(const std::string& key) const { return as_number(node(key), key); }

double TomlReader::finite(const std::string& key) const {
  const double v = number(key);
  if (std::isnan(v)) fail(key, "must not be nan");
  if (!std::isfinite(v)) fail(key, "must be finite");
  return v;
}

long TomlReader::integer(const std::string& key, const std::string& reason) const {
  auto i = node(key).value_exact<int64_t>();
  if (!i) fail(key, reason);
  return static_cast<long>(*i);
}

bool TomlReader::boolean(const std::string& key) const {
  auto b = node(key).value_exact<bool>();
  if (!b) fail(key, "must be true or false");
  return *b;
}

std::string TomlReader::string(const std::string& key, const std::string& reason) const {
  auto s = node(key).value_exact<std::string>();
  if (!s) fail(key, reason);
  return *s;
}

std::vector<double> TomlReader::numbers(const std::string& key, std::size_t size) const {
  const toml::array* a = node(key).as_array();
  const std::string reason = "must be an array of " + std::to_string(size) + " numbers";
  if (!a || a->size() != size) fail(key, reason);
  std::vector<double> v;
  for (const toml::node& e : *a) {
    if (!e.is_number()) fail(key, reason);
    v.push_back(as_number(e, key));
    if (std::isnan(v.back())) fail(key, "must not contain nan");
  }
  return v;
}

std::vector<double> TomlReader::numbers(const std::string& key) const {
  const toml::array* a = node(key).as_array();
  if (!a) fail(key, "must be an array of numbers");
  std::vector<double> v;
  for (const toml::node& e : *a) v.push_back(as_number(e, key));
  return v;
}

std::vector<std::string> TomlReader::strings(const std::string& key) const {
  const toml::array* a = node(key).as_array();
  if (!a) fail(key, "must be an array of strings");
  std::vector<std::string> v;
  for (const toml::node& e : *a) {
    auto s = e.value_exact<std::string>();
    if (!s) fail(key, "must be an array of strings");
    v.push_back(*s);
  }
  if (v.empty()) fail(key, "must not be empty");
  return v;
}

TomlReader TomlReader::table(const std::string& key) const {
  return table(key, "must be a table ([" + prefix_ + key + "])");
}

TomlReader TomlReader::table(const std::string& key, const std::string& reason) const {
  const toml::table* t = node(key).as_table();
  if (!t) fail(key, reason);
  return TomlReader(*t, source_, prefix_ + key + ".");
}

}  // namespace tb
