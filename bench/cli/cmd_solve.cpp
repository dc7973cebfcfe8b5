// `throwbench solve`: one scenario, one backend, one integrator; writes trajectory.csv, summary.json
// and history.csv and prints a short summary.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "backends/factory/factory.hpp"
#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/output_guard.hpp"
#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"
#include "bench/lib/run_record.hpp"
#include "integrators/integrator.hpp"

namespace tb::cli {
namespace {
const char* kForceAdvice = "add --force to replace the earlier run's files, or choose another folder";
}  // namespace

int run_solve(const std::vector<std::string>& args) {
  const auto started = std::chrono::steady_clock::now();  // --time-limit bounds the whole command from here
  const SolverOptions defaults;
  std::string scenario_arg, backend = "ipopt", integrator = "rk4", hessian = "exact", out;
  double goal = std::nan(""), tol = defaults.tol, time_limit = defaults.time_limit_s;
  int max_iter = defaults.max_iter, print_level = 0;

  CLI::App app{
      "Solves one scenario: the NLPs of its approach's pipeline (spec section 7), one after another, with one\n"
      "backend and one integrator; validates the plan with CVODES (rtol 1e-10, checked at 1e-8); writes\n"
      "trajectory.csv, summary.json and history.csv into --out and prints a summary.\n"
      "Verdicts (README \"Verdicts\"): nlp_solved = the verified KKT rule at every NLP's returned point;\n"
      "plan_consistent = from each knot, its interval's exact flow meets the defect, bound, balance (fine grid\n"
      "with interval ends, extrema searched between its points), landing (<= 2 cm) and rest tolerances;\n"
      "executable = the solved plan executed closed loop in MuJoCo with contacts (--execute; `throwbench\n"
      "execute DIR` for the details) lands within 2 cm, keeps every support loaded, ends at rest, with the\n"
      "plan's torques within their bounds.\n"
      "Exit status: 0 success (nlp_solved and plan_consistent), 1 not solved, 3 solved but the plan not\n"
      "consistent (files written in both cases), 2 bad input (also an --out folder that already holds\n"
      "something: add --force to replace the earlier run's files).",
      "throwbench solve"};
  app.add_option("--scenario", scenario_arg, "built-in scenario name (problem/scenarios/NAME.toml) or a scenario file")
      ->required();
  app.add_option("--goal", goal, "x_goal [m], overrides the scenario's goal (default: the scenario's)");
  app.add_option("--backend", backend, "NLP backend")->check(CLI::IsMember(solver_names()))->capture_default_str();
  app.add_option("--integrator", integrator, "integrator of the multiple-shooting defects")
      ->check(CLI::IsMember(integrator_names()))
      ->capture_default_str();
  app.add_option("--hessian", hessian,
                 "Lagrangian Hessian: exact (by AD) or quasi-newton; exact needs second derivatives, so with "
                 "cvodes it falls back to quasi-newton")
      ->check(CLI::IsMember({"exact", "quasi-newton"}))
      ->capture_default_str();
  app.add_option("--tol", tol,
                 "KKT tolerance (primal and scaled dual infeasibility), in [1e-12, 1e-3]; the verified rule "
                 "allows 10 x tol, never above 1e-3")
      ->capture_default_str();
  app.add_option("--max-iter", max_iter, "iteration limit per NLP, in [1, 1e6]")->capture_default_str();
  app.add_option("--time-limit", time_limit,
                 "wall-clock limit of the whole run [s], reading and set-up, the solves (each NLP gets what is left) "
                 "and the plan's checks, in [1e-3, 1e7]; a run that reaches it has status time_limit")
      ->capture_default_str();
  app.add_option("--out", out,
                 "output folder (default: reports/results/solve-<scenario>-<backend>-<integrator> of the source tree); "
                 "refused when it already holds something, unless --force");
  bool force = false;
  app.add_flag("--force", force,
               "replace the results of an earlier run in --out (its trajectory.csv, summary.json, history.csv and "
               "execution files; other files stay)");
  app.add_option("--print-level", print_level, "backend's own log on stdout, in [0, 12] (0 = silent)")
      ->capture_default_str();
  bool quiet = false;
  app.add_flag("--quiet", quiet,
               "no heartbeat on stderr (otherwise a solve longer than 2 s prints, every 2 s, its NLP, iteration, "
               "objective, primal and dual infeasibility and elapsed time)");
  std::vector<std::string> option_flags;
  add_option_flag(app, option_flags);
  DiscretizationFlags disc;
  add_discretization_flags(app, disc);
  std::string execute = "on";
  add_execute_flag(app, execute);
  int refine = 1;
  app.add_option("--refine", refine,
                 "up to LEVELS solves: while the NLPs are solved but the plan is not plan_consistent, solve again "
                 "with twice the rk4_substeps, warm started from the last solution (needs rk4; the levels tried "
                 "are recorded in summary.json's discretization.refine_levels); 1: no refinement")
      ->type_name("LEVELS")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();

  if (const std::optional<int> rc = parse_args(app, args, "throwbench solve")) return *rc;

  PipelineResult result;
  std::string dir;
  try {
    check_tolerance(tol, "--tol");
    if (app.count("--out") && out.empty()) throw std::invalid_argument("--out: must not be empty");
    check_range(time_limit, 1e-3, 1e7, "--time-limit");
    check_range(max_iter, 1, 1e6, "--max-iter");
    check_range(print_level, 0, 12, "--print-level");
    Scenario scenario = load_scenario_flag(scenario_arg);
    apply_discretization_flags(disc, scenario);
    RunConfig config = make_run_config(backend, integrator, hessian, tol, max_iter, time_limit, print_level);
    config.solver.backend = options_for_backend(parse_option_flags(option_flags), backend);
    config.integrator_options = scenario.integrator_options;  // the scenario's discretization, flags applied
    config.execute = execute == "on";
    config.heartbeat = !quiet;
    config.run_time_limit_s = time_limit;
    config.budget_start = started;
    if (app.count("--goal")) {
      check_goal(scenario, goal, "--goal");
      config.goal = goal;
    }
    dir = out.empty() ? source_dir() + "/reports/results/solve-" + scenario.name + "-" + backend + "-" + integrator : out;
    // Earlier results are not overwritten by accident: checked before any work.
    require_kind(dir, true, "--out");
    if (!force) refuse_earlier_results(dir, "--out", kForceAdvice);
    result = refine > 1 ? run_pipeline_refined(scenario, config, refine) : run_pipeline(scenario, config);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "throwbench solve: %s\n", e.what());
    return 2;
  }
  const RunRecord record = make_run_record(result);
  try {
    if (force) remove_entries(dir, run_folder_files());  // no file of the earlier run left beside the new ones
    write_run_files(dir, result, record);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "throwbench solve: --out: %s\n", e.what());
    return 2;
  }
  std::cout << human_summary(result) << "files: " << dir << "/{trajectory.csv, summary.json, history.csv}\n";
  // nlp_solved is verified (tb::verified_success), whatever the solver says.
  if (!record.nlp_solved) return 1;
  return record.plan_consistent ? 0 : 3;
}

}  // namespace tb::cli
