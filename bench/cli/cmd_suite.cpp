// `throwbench suite`: runs a benchmark matrix (bench/matrices/*.toml) and writes runs.csv, history.csv,
// meta.json and one folder per run (README "throwbench suite").
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/cli/shard_args.hpp"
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
    "Progress on stderr: a line per run (solver status, verdict, setup, solve wall and cpu, checks, process\n"
    "lifetime, elapsed, ETA) and, while a run works, its elapsed time and latest heartbeat (its log.txt): on a\n"
    "terminal one line redrawn every second, otherwise a plain line every 10 s up to 1 min, then every minute.\n"
    "--shard K/N runs shard K (0-based) of a partition of the matrix balanced by expected cost, the same on\n"
    "every machine, into DIR/shard-K-of-N/ (--shard slurm: K, N from SLURM_ARRAY_TASK_ID, _COUNT); join the\n"
    "shards with throwbench merge. --jobs J runs J runs at once, each child pinned to its own CPU (the first J\n"
    "this process may use, or --pin's); concurrent runs share memory bandwidth: keep --jobs 1 for timing.\n"
    "--plan prints the partition (every shard's expected time, this shard's runs) and runs nothing.\n"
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

// --plan: the partition as every shard computes it, with expected costs (bench/lib/run_cost.hpp).
void print_plan(suite::Matrix matrix, const suite::SuiteOptions& opt) {
  if (opt.timeout_s > 0) matrix.timeout_s = opt.timeout_s;  // as run_suite_matrix plans it
  const std::vector<suite::PlannedRun> all = suite::plan_suite(matrix, opt.repeat, suite::describe_scenario);
  double total = 0;
  for (const suite::PlannedRun& p : all) total += p.cost;
  std::printf("suite %s: %zu runs, expected %.0f s of one core in all (bench/lib/run_cost.hpp)\n", matrix.name.c_str(),
              all.size(), total);
  for (int k = 0; k < opt.shard_count; ++k) {
    const std::vector<suite::PlannedRun> mine = suite::shard_of(all, k, opt.shard_count);
    double cost = 0;
    for (const suite::PlannedRun& p : mine) cost += p.cost;
    if (opt.shard_count > 1)
      std::printf("shard %d/%d: %zu runs, expected %.0f s%s\n", k, opt.shard_count, mine.size(), cost,
                  k == opt.shard_index ? "  <- this shard's runs below" : "");
  }
  for (const suite::PlannedRun& p : suite::shard_of(all, opt.shard_index, opt.shard_count))
    std::printf("  %10.1f s  %s\n", p.cost, p.run.run_id.c_str());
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
  app.add_option("--timeout", timeout, "wall-clock budget of one run [s] from its start, set-up, solves and checks (a "
                 "time_limit row); the hard kill comes at 1.25 S + 10 s, for a warm run 2.5 S + 10 s (default: the "
                 "matrix's timeout_s), in [1e-3, 1e7]")
      ->type_name("S");
  app.add_flag("--resume", resume, "continue DIR: skip the runs already in its runs.csv");
  std::string shard_arg, pin_arg;
  int jobs = 1;
  app.add_option("--shard", shard_arg, "run only shard K of N (0 <= K < N) into DIR/shard-K-of-N; 'slurm': "
                 "K = SLURM_ARRAY_TASK_ID, N = SLURM_ARRAY_TASK_COUNT")->type_name("K/N|slurm");
  app.add_option("--jobs", jobs, "runs at once, each pinned to its own CPU (default 1: for timing studies)")
      ->type_name("J")
      ->check(CLI::Range(1, 1024));
  bool plan = false;
  app.add_flag("--plan", plan, "print the runs (of --shard's shard) with their expected cost and every shard's total, "
               "run nothing");
  app.add_option("--pin", pin_arg, "the CPUs runs are pinned to, one per job, e.g. 1 or 0-1 (recorded per row and "
                 "in meta.json)")->type_name("CPUS");
  bool force = false;
  app.add_flag("--force", force,
               "start DIR afresh: remove an earlier suite's files (runs.csv, history.csv, meta.json, COLUMNS.md, "
               "runs/) and its report's; other entries (e.g. max_range/) stay")
      ->excludes("--resume");
  app.add_flag("--quiet", quiet, "no progress or status lines on stderr");
  app.add_option("--summary", summary_arg, "print the backend comparison of an existing results folder and exit")
      ->type_name("DIR");
  app.footer(kSuiteFooter);
  std::vector<std::string> option_flags;
  add_option_flag(app, option_flags);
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
    {  // --option over the matrix's [options.<backend>]: the backends are the matrix's
      OptionsByBackend given;
      for (const std::string& v : option_flags) add_option_assignment(given, v, "--option");
      suite::set_backend_options(matrix, given, "--option");
    }
    suite::SuiteOptions opt;
    opt.out_dir = out_arg.empty() ? source_dir() + "/reports/results/" + matrix.name : out_arg;
    if (!shard_arg.empty()) {
      const Shard sh = parse_shard(shard_arg, "--shard");
      opt.shard_index = sh.index;
      opt.shard_count = sh.count;
      opt.out_dir += "/" + shard_folder_name(sh);
    }
    opt.jobs = jobs;
    opt.cpus = job_cpus(pin_arg, jobs);
    if (plan) {
      print_plan(matrix, opt);
      return 0;
    }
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
