// What every `throwbench` subcommand does with its arguments: CLI11 parsing with --help, and one-line
// errors (exit status 2) naming the option.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::cli {

/// The text with line breaks turned into spaces and trailing spaces dropped (errors are one line).
std::string one_line(std::string s);

/// Parses args (in order) into app. Returns 0 after printing --help, 2 after printing
/// "<command>: <error> (see --help)" on stderr, nothing when the command should run.
std::optional<int> parse_args(CLI::App& app, const std::vector<std::string>& args, const std::string& command);

/// The discretization flags shared by `solve`, `suite` and `max-range`, each overriding the scenario's
/// value (problem/scenarios/README keys): --delta, --rk4-substeps, --rtol, --atol and
/// --constraints-at-interval-end on|off and --constraints-at-subpoints P.
struct DiscretizationFlags {
  double delta = 0, rk4_substeps = 0, rtol = 0, atol = 0, subpoints = 0;
  std::string at_end;
  std::vector<std::pair<std::string, CLI::Option*>> given;  ///< scenario key -> its option
};
void add_discretization_flags(CLI::App& app, DiscretizationFlags& f);

/// --execute on|off: each solved plan also executed closed loop in MuJoCo (RunConfig::execute, the verdict
/// `executable`); `value` keeps its default when the flag is not given.
void add_execute_flag(CLI::App& app, std::string& value);
/// Applies the flags given to s (set_discretization); throws std::invalid_argument("--delta: ...") for a
/// value the scenario file would refuse (delta must divide T_t and T_s).
void apply_discretization_flags(const DiscretizationFlags& f, Scenario& s);
/// Applies the flags given to every variant of m (override_variants); a delta not dividing a scenario's
/// horizon is refused when the suite loads its scenarios, naming the option.
void apply_discretization_flags(const DiscretizationFlags& f, suite::Matrix& m);

/// --option backend.key=value, repeatable: a backend's own option (docs/matrices.md, "[options.<backend>]").
void add_option_flag(CLI::App& app, std::vector<std::string>& values);
/// The --option values by backend, each checked by its backend; throws std::invalid_argument("--option
/// <backend>.<key>: <reason>") for text that is not backend.key=value, an unknown backend, option or value.
OptionsByBackend parse_option_flags(const std::vector<std::string>& values);
/// The options of `backend`, the only backend a solve runs: an --option for another one is refused by name.
BackendOptions options_for_backend(const OptionsByBackend& given, const std::string& backend);

/// The scenario `--scenario` names (a built-in name or a file): "--scenario: NAME: no such ..." when it names
/// neither; a file's errors name the file and key.
Scenario load_scenario_flag(const std::string& arg);

/// Throws std::invalid_argument("<option>: must be a number in [lo, hi] (got v)") unless lo <= v <= hi
/// (NaN and infinities never are: CLI11's PositiveNumber and Range let NaN through).
void check_range(double v, double lo, double hi, const std::string& option);

}  // namespace tb::cli
