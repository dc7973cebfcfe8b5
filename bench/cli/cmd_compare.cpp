// `throwbench compare BASE NEW`: two results folders of `throwbench suite` side by side per problem and
// backend (bench/lib/suite_summary.hpp), to judge a change to a solver as Google Benchmark's compare.py does.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/suite_summary.hpp"

namespace tb::cli {

int run_compare(const std::vector<std::string>& args) {
  CLI::App app{"throwbench compare: two results folders of throwbench suite side by side", "throwbench compare"};
  std::string base, fresh;
  app.add_option("BASE", base, "the reference results folder (its runs.csv)")->required();
  app.add_option("NEW", fresh, "the folder to judge against it")->required();
  app.footer(
      "\nPer problem (scenario, goal, integrator, tol, start) and backend: the median CPU time and iterations over\n"
      "the nlp_solved runs of each folder, the ratio NEW / BASE, the nlp_solved runs of all, and a note: within the\n"
      "runs' spread (the two CPU-time ranges overlap), faster / slower beyond it, or why there is no ratio.\n"
      "Exit status 0, 2 for bad input.");
  if (const std::optional<int> rc = parse_args(app, args, "throwbench compare")) return *rc;
  try {
    const CsvTable b = suite::read_runs_for_summary(base, "BASE"), f = suite::read_runs_for_summary(fresh, "NEW");
    std::cout << "compare BASE " << base << " with NEW " << fresh << "\n"
              << suite::comparison_table(suite::compare_folders(b, f));
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench compare: " << one_line(e.what()) << "\n";
    return 2;
  }
}

}  // namespace tb::cli
