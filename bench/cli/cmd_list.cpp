// `throwbench list KIND`: the names the other commands accept (built-in scenarios, robots, matrices; the
// backends and integrators the factories know), one a line, with what the files or factories say of each.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/factory/factory.hpp"
#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "integrators/integrator.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::cli {
namespace {

const std::vector<std::string> kKinds = {"scenarios", "robots", "matrices", "backends", "integrators"};

void line(const std::string& name, const std::string& about) {
  std::printf("%-28s %s\n", name.c_str(), about.c_str());
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

int run_list(const std::vector<std::string>& args) {
  CLI::App app{"throwbench list: the names the other commands accept, one a line", "throwbench list"};
  std::string kind;
  app.add_option("kind", kind, "scenarios, robots, matrices, backends or integrators")
      ->required()
      ->check(CLI::IsMember(kKinds));
  app.footer(
      "\nscenarios, robots and matrices are the built-in files (problem/scenarios/, problem/robots/,\n"
      "bench/matrices/; a path to a file is accepted wherever a name is); backends and integrators are the\n"
      "names the factories create. Exit status 0, 2 for bad input.");
  if (const std::optional<int> rc = parse_args(app, args, "throwbench list")) return *rc;
  try {
    if (kind == "scenarios") {
      for (const std::string& n : scenario_names()) {
        const Scenario s = load_scenario(n);
        line(n, "approach " + std::to_string(s.approach) + ", goal " + number(s.goal) + " m, robot " + s.robot.name + ", bounds (" +
                    s.bounds_name + ")" + (s.balance ? "" : ", no balance constraint"));
      }
    } else if (kind == "robots") {
      for (const std::string& n : robot_names()) line(n, resolve_robot_path(n));
    } else if (kind == "matrices") {
      for (const std::string& n : suite::matrix_names()) line(n, suite::load_matrix(n).description);
    } else if (kind == "backends") {
      for (const std::string& n : solver_names())
        line(n, create_solver(n)->uses_exact_hessian()
                    ? "Hessian: exact (AD) or quasi-newton (--hessian)"
                    : "Hessian: its own quasi-Newton (BFGS) always");
    } else {
      for (const std::string& n : integrator_names())
        line(n, create_integrator(n)->has_second_derivatives()
                    ? "second derivatives: yes (exact Hessian possible)"
                    : "second derivatives: no (the Hessian is quasi-Newton)");
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench list: " << one_line(e.what()) << "\n";
    return 2;
  }
  return 0;
}

}  // namespace tb::cli
