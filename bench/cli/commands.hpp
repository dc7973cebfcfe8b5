// The `throwbench` subcommands. Each parses its own arguments (CLI11) and returns the process exit
// status: 0 success, 1 a solve/run that failed (status reported, files written), 2 bad input
// (one-line error on stderr naming the option, file or key).
#pragma once

#include <string>
#include <vector>

namespace tb::cli {

int run_model(const std::vector<std::string>& args);      // bench/cli/cmd_model.cpp
int run_solve(const std::vector<std::string>& args);      // bench/cli/cmd_solve.cpp
int run_suite(const std::vector<std::string>& args);      // bench/cli/cmd_suite.cpp
int run_max_range(const std::vector<std::string>& args);  // bench/cli/cmd_max_range.cpp
int run_execute(const std::vector<std::string>& args);    // bench/cli/cmd_execute.cpp
int run_list(const std::vector<std::string>& args);       // bench/cli/cmd_list.cpp
int run_compare(const std::vector<std::string>& args);    // bench/cli/cmd_compare.cpp
int run_merge(const std::vector<std::string>& args);      // bench/cli/cmd_merge.cpp

}  // namespace tb::cli
