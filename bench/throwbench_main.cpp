// throwbench: plans throwing motions for a planar mobile manipulator and compares NLP solvers on them.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"

namespace tb {
std::string version_text();  // generated at build time by cmake/VersionInfo.cmake (bench/CMakeLists.txt)
}  // namespace tb

namespace {

const char* kUsage =
    "usage: throwbench <command> [options]   (throwbench <command> --help for its options)\n"
    "       throwbench --version              (the version and the git commit it was built from)\n"
    "\n"
    "commands:\n"
    "  model      evaluate the robot model at one state and input, print JSON\n"
    "  solve      solve one scenario (an approach's pipeline of NLPs) with one backend, write CSV/JSON\n"
    "  suite      run a benchmark matrix (scenarios x backends x integrators x settings), write runs.csv\n"
    "  max-range  largest reachable goal of a scenario, cold and warm-started\n"
    "  execute    execute a run's plan in MuJoCo with contacts (tracking controller), write execution.json\n"
    "  list       list scenarios|robots|matrices|backends|integrators: the names the commands accept\n"
    "  compare    two suite results folders side by side: CPU time, iterations, nlp_solved, ratio, spread\n"
    "  merge      join the folders of a sharded suite (suite --shard K/N, a Slurm job array) into one\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (cmd == "model") return tb::cli::run_model(args);
    if (cmd == "solve") return tb::cli::run_solve(args);
    if (cmd == "suite") return tb::cli::run_suite(args);
    if (cmd == "max-range") return tb::cli::run_max_range(args);
    if (cmd == "execute") return tb::cli::run_execute(args);
    if (cmd == "list") return tb::cli::run_list(args);
    if (cmd == "compare") return tb::cli::run_compare(args);
    if (cmd == "merge") return tb::cli::run_merge(args);
    if (cmd == "--version" || cmd == "version") {
      std::printf("%s\n", tb::version_text().c_str());
      return 0;
    }
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    std::fprintf(stderr, "throwbench: unknown command '%s' (known: model, solve, suite, max-range, execute, list, compare, merge, --version)\n", cmd.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "throwbench %s: %s\n", cmd.c_str(), e.what());
    return 2;
  }
}
