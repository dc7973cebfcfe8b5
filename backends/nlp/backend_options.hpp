// A backend's own options as data: each backend declares the options it accepts (name, type, range, default,
// meaning), a matrix's [options.<backend>] table or `--option backend.key=value` gives values by those names,
// and the backend checks them before anything runs and applies them over its defaults in every solve.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "problem/common/text.hpp"  // format_number: an option value's number text

namespace tb {

/// Option values by the backend's own names, each as canonical text (canonical_option_value): what a run
/// records (options_text) and what the backend applies (SolverOptions::backend).
using BackendOptions = std::map<std::string, std::string>;

/// One option a backend declares.
struct OptionSpec {
  enum class Type { kNumber, kInteger, kBool, kChoice };
  std::string name;
  Type type = Type::kNumber;
  double min = 0, max = 0;            ///< kNumber, kInteger: the closed range of accepted values
  std::vector<std::string> choices;   ///< kChoice: the accepted words
  std::string default_value;          ///< canonical text
  std::string meaning;
};

/// "a=1;b=x": the options in key order, the one text a run records (runs.csv's `options`, meta.json).
std::string options_text(const BackendOptions& options);

/// The canonical text of `text` as a value of `spec`: numbers in shortest form, integers without a point,
/// booleans as true / false (also accepted: yes / no, on / off, 1 / 0). Throws
/// std::invalid_argument("<where>: ...") naming the expected type or range.
std::string canonical_option_value(const OptionSpec& spec, const std::string& text, const std::string& where);

/// Checks `options` against `specs`: every name declared (else std::invalid_argument("<prefix><key>: unknown
/// option (known: ...)")), every value of its type and range; returns them in canonical text.
BackendOptions check_declared_options(const std::vector<OptionSpec>& specs, const BackendOptions& options,
                                      const std::string& prefix);

/// A declared option's value: `options`' if given (canonical text), else the spec's default.
double option_number(const std::vector<OptionSpec>& specs, const BackendOptions& options, const std::string& name);
bool option_bool(const BackendOptions& options, const std::string& name, bool default_value);

/// One setting of a solve that differs from the solver's own default, for meta.json and the report: the
/// solver's option name, the value used, the solver's default, and who set it ("throwbench": the backend's
/// mapping of the common options and its own choices; "user": a matrix's [options.<backend>] or --option).
struct OptionSetting {
  std::string name, value, default_value, set_by;
};

}  // namespace tb
