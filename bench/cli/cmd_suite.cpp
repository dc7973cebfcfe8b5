// `throwbench suite`: runs a benchmark matrix (bench/matrices/*.toml) and writes runs.csv, history.csv,
// meta.json and one folder per run (README "throwbench suite").
#include <CLI/CLI.hpp>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_pipeline.hpp"
#include "bench/lib/suite_runner.hpp"
#include "problem/model/robot.hpp"

namespace tb::cli {
namespace {

const char* kSuiteFooter =
    "\nEach run is solved in a child process: its solvers stop at --timeout (status 'time_limit'), the child is\n"
    "killed at 1.25 x --timeout + 10 s (status 'timeout'); rows are appended to\n"
    "DIR/runs.csv as each run ends: one per NLP of the approach's pipeline and one overall row (nlp 'all').\n"
    "Verdicts (README: Verdicts): nlp_solved (the verified KKT rule at the returned points), plan_consistent\n"
    "(each interval's exact flow from its knot within the plan tolerances), executable (empty: not run);\n"
    "'success' = nlp_solved and plan_consistent ('all' rows; an NLP's row: its nlp_solved). objective_gap\n"
    "(among nlp_solved rows) is filled when the suite ends. --summary DIR prints the backend comparison of an existing folder.\n"
    "SIGINT, SIGTERM or SIGHUP stop the suite: the run in progress is ended (its whole process group) and\n"
    "not recorded, and the last line on stderr gives the runs done and the command that resumes.\n"
    "One suite at a time per folder (DIR/suite.lock); a second one is refused naming the holder's PID.\n"
    "A DIR that already holds something is refused unless --resume (continue it) or --force (start afresh).\n"
    "Exit status: 0 when every run has its row (whatever the runs' statuses), 2 for bad input,\n"
    "128 + the signal when interrupted.";

// The argument as the shell reads it back: unquoted when it holds only safe characters.
std::string shell_word(const std::string& a) {
  const bool plain = !a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                       "0123456789-_./=:,+@%") == std::string::npos;
  if (plain) return a;
  std::string q = "'";
  for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The command that continues the folder: the same arguments, with --out and --resume.
std::string resume_command(const std::vector<std::string>& args, bool has_out, const std::string& out_dir) {
  std::string cmd = "throwbench suite";
  bool resume = false;
  for (const std::string& a : args) {
    if (a == "--force") continue;  // the resumed suite continues the folder this one started
    cmd += " " + shell_word(a);
    resume = resume || a == "--resume";
  }
  if (!has_out) cmd += " --out " + shell_word(out_dir);
  if (!resume) cmd += " --resume";
  return cmd;
}

}  // namespace

int run_suite(const std::vector<std::string>& args) {
  CLI::App app{"throwbench suite: run a benchmark matrix, write runs.csv, history.csv, meta.json", "throwbench suite"};
  std::string matrix_arg, out_arg, summary_arg;
  int repeat = 0;
  double timeout = 0;
  bool resume = false, quiet = false;
  app.add_option("--matrix", matrix_arg, "matrix file, or a name in bench/matrices/ (quick, paper, scaling, ...)")
      ->type_name("FILE");
  app.add_option("--out", out_arg, "results folder (default reports/results/<matrix name>)")->type_name("DIR");
  app.add_option("--repeat", repeat, "repetitions of every run, interleaved (default: the matrix's repeat)")
      ->type_name("K")
      ->check(CLI::Range(1, 1000));
  app.add_option("--timeout", timeout, "wall-clock limit of one run's solves [s] (a time_limit row); the hard kill comes at 1.25 S + 10 s "
                 "(default: the matrix's timeout_s)")
      ->type_name("S")
      ->check(CLI::PositiveNumber);
  app.add_flag("--resume", resume, "continue DIR: skip the runs already in its runs.csv");
  bool force = false;
  app.add_flag("--force", force,
               "start DIR afresh: remove an earlier suite's files (runs.csv, history.csv, meta.json, COLUMNS.md, "
               "runs/) and its report's; other entries (e.g. max_range/) stay")
      ->excludes("--resume");
  app.add_flag("--quiet", quiet, "no progress lines on stderr");
  app.add_option("--summary", summary_arg, "print the backend comparison of an existing results folder and exit")
      ->type_name("DIR");
  app.footer(kSuiteFooter);
  DiscretizationFlags disc;
  add_discretization_flags(app, disc);
  std::string execute;
  add_execute_flag(app, execute);
  if (const std::optional<int> rc = parse_args(app, args, "throwbench suite")) return *rc;

  try {
    if (!summary_arg.empty()) {
      std::cout << suite::summary_table(suite::read_runs_for_summary(summary_arg, "--summary"));
      return 0;
    }
    if (matrix_arg.empty()) throw std::invalid_argument("--matrix: required (a file or a name in bench/matrices/)");
    if (app.count("--out") && out_arg.empty()) throw std::invalid_argument("--out: must not be empty");
    if (app.count("--timeout")) check_range(timeout, 1e-3, 1e7, "--timeout");
    suite::Matrix matrix = suite::load_matrix(matrix_arg);
    apply_discretization_flags(disc, matrix);  // every run's variant: the flags win over the matrix's sweep
    if (!execute.empty()) matrix.execute = execute == "on";
    suite::SuiteOptions opt;
    opt.out_dir = out_arg.empty() ? source_dir() + "/reports/results/" + matrix.name : out_arg;
    opt.repeat = repeat;
    opt.timeout_s = timeout;
    opt.resume = resume;
    opt.force = force;
    opt.progress = !quiet;
    opt.command_line = "throwbench suite";
    for (const std::string& a : args) opt.command_line += " " + a;
    const suite::SuiteTotals t = suite::run_suite_matrix(matrix, opt, suite::pipeline_run, suite::describe_scenario);
    if (t.interrupted != 0) {  // the last line: what is done and how to go on
      std::cerr << "throwbench suite: interrupted by SIG" << sigabbrev_np(t.interrupted) << ": " << t.done() << " of "
                << t.planned << " runs done (in " << opt.out_dir << "/runs.csv); resume with: "
                << resume_command(args, !out_arg.empty(), opt.out_dir) << "\n";
      return 128 + t.interrupted;
    }
    std::cout << suite::summary_table(read_csv(opt.out_dir + "/runs.csv"));
    std::cout << "suite " << matrix.name << ": " << t.ran << " runs in " << t.elapsed_s << " s (" << t.skipped
              << " resumed), " << t.succeeded << " success (nlp_solved and plan_consistent), " << t.timeouts << " timeouts, " << t.errors
              << " errors\nresults: " << opt.out_dir << "\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench suite: " << one_line(e.what()) << "\n";
    return 2;
  }
}

}  // namespace tb::cli
