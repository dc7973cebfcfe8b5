#include "backends/nlp/backend_options.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace tb {

std::string options_text(const BackendOptions& options) {
  std::string s;
  for (const auto& [key, value] : options) s += (s.empty() ? "" : ";") + key + "=" + value;
  return s;
}

namespace {

// The whole text as a finite double, or false.
bool parse_number_text(const std::string& text, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::string known_list(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::string canonical_option_value(const OptionSpec& spec, const std::string& text, const std::string& where) {
  auto fail = [&](const std::string& expected) {
    throw std::invalid_argument(where + ": must be " + expected + " (got '" + text + "')");
  };
  const std::string range = "[" + format_number(spec.min) + ", " + format_number(spec.max) + "]";
  switch (spec.type) {
    case OptionSpec::Type::kNumber: {
      double v = 0;
      if (!parse_number_text(text, &v) || v < spec.min || v > spec.max) fail("a number in " + range);
      return format_number(v);
    }
    case OptionSpec::Type::kInteger: {
      double v = 0;
      if (!parse_number_text(text, &v) || v != std::round(v) || v < spec.min || v > spec.max)
        fail("an integer in " + range);
      return std::to_string(static_cast<long long>(v));
    }
    case OptionSpec::Type::kBool:
      if (text == "true" || text == "yes" || text == "on" || text == "1") return "true";
      if (text == "false" || text == "no" || text == "off" || text == "0") return "false";
      fail("true or false");
      break;
    case OptionSpec::Type::kChoice:
      for (const std::string& c : spec.choices)
        if (c == text) return c;
      fail("one of " + known_list(spec.choices));
      break;
  }
  return text;
}

BackendOptions check_declared_options(const std::vector<OptionSpec>& specs, const BackendOptions& options,
                                      const std::string& prefix) {
  BackendOptions out;
  for (const auto& [key, value] : options) {
    const OptionSpec* spec = nullptr;
    for (const OptionSpec& s : specs)
      if (s.name == key) spec = &s;
    if (!spec) {
      std::vector<std::string> names;
      for (const OptionSpec& s : specs) names.push_back(s.name);
      throw std::invalid_argument(prefix + key + ": unknown option (known: " + known_list(names) + ")");
    }
    out[key] = canonical_option_value(*spec, value, prefix + key);
  }
  return out;
}

double option_number(const std::vector<OptionSpec>& specs, const BackendOptions& options, const std::string& name) {
  const auto it = options.find(name);
  if (it != options.end()) return std::strtod(it->second.c_str(), nullptr);
  for (const OptionSpec& s : specs)
    if (s.name == name) return std::strtod(s.default_value.c_str(), nullptr);
  throw std::logic_error("option_number: undeclared option " + name);
}

bool option_bool(const BackendOptions& options, const std::string& name, bool default_value) {
  const auto it = options.find(name);
  return it == options.end() ? default_value : it->second == "true";
}

}  // namespace tb
