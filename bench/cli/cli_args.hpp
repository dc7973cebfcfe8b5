// What every `throwbench` subcommand does with its arguments: CLI11 parsing with --help, and one-line
// errors (exit status 2) naming the option.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

namespace tb::cli {

/// The text with line breaks turned into spaces and trailing spaces dropped (errors are one line).
std::string one_line(std::string s);

/// Parses args (in order) into app. Returns 0 after printing --help, 2 after printing
/// "<command>: <error> (see --help)" on stderr, nothing when the command should run.
std::optional<int> parse_args(CLI::App& app, const std::vector<std::string>& args, const std::string& command);

}  // namespace tb::cli
