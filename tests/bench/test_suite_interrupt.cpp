// One writer per results folder (bench/lib/folder_lock.hpp) and a suite stopped by a signal
// (InterruptGuard, run_isolated): a second suite on a folder is refused naming the holder's PID, a lock of a
// dead process is taken over; SIGTERM, SIGINT, SIGHUP and SIGKILL to the suite's PID alone leave no process
// behind, no lost or duplicated row, and a resume that completes exactly the runs not done; so do SIGTERM and
// SIGKILL at each moment of the loop (a run in progress, between runs, between a run's rows), sent at a hook
// of the loop (SuiteOptions::at_moment) rather than after a sleep.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/cli/commands.hpp"
#include "bench/lib/folder_lock.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_runner.hpp"

namespace tb::suite {
namespace test_suite_interrupt {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_interrupt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Waits (at most 20 s) until the file exists and is not empty.
bool wait_for_file(const fs::path& p) {
  for (int i = 0; i < 4000; ++i) {
    std::error_code ec;
    if (fs::exists(p, ec) && fs::file_size(p, ec) > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

bool wait_for_path(const fs::path& p) {
  for (int i = 0; i < 4000; ++i) {
    std::error_code ec;
    if (fs::exists(p, ec)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// A process is gone when it has no /proc entry or is a zombie nobody has reaped yet.
bool process_gone(pid_t pid) {
  for (int i = 0; i < 400; ++i) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    if (!stat) return true;
    std::string line;
    std::getline(stat, line);
    const size_t close = line.rfind(')');
    if (close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z') return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// No process left in the group `pgid` (the run's child leads its own group).
bool group_gone(pid_t pgid) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    const size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    std::string state;
    long ppid = 0, pgrp = 0;
    rest >> state >> ppid >> pgrp;
    if (pgrp == pgid && state != "Z") return false;
  }
  return true;
}

RunRecord quick_record(const RunSpec& run) {
  NlpRecord n;
  n.nlp = "(26)";
  n.status = "success";
  n.solver_says_success = true;
  n.success = true;
  RunRecord r;
  r.scenario = run.scenario;
  r.backend = run.backend;
  r.integrator = run.integrator;
  r.tol = run.tol.tol;
  r.approach = 2;
  r.goal = 13.0;
  r.status = "success";
  r.nlps = {n};
  r.nlp_solved = r.plan_consistent = true;
  return r;
}

ScenarioInfo fake_describe(const RunSpec&) { return ScenarioInfo{2, 13.0}; }

// Three runs: ipopt, sqp, slsqp on paper-a2.
Matrix three_runs() {
  return parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"sqp\", \"slsqp\"]\ntimeout_s = 60\n",
                      "three.toml");
}

SuiteOptions quiet(const fs::path& out, bool resume = false) {
  SuiteOptions o;
  o.out_dir = out.string();
  o.progress = false;
  o.resume = resume;
  return o;
}

// The suite in a forked process, as a batch system starts it; `slow_backend`'s run writes its child's PID
// to `pid_file` and then hangs, so that a signal finds it mid-run. Returns the suite's PID.
pid_t start_suite(const fs::path& out, const std::string& slow_backend, const fs::path& pid_file) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const SuiteTotals t = run_suite_matrix(
      three_runs(), quiet(out),
      [&](const RunSpec& r, const Matrix&, const std::string&) {
        if (r.backend == slow_backend) {
          std::ofstream(pid_file) << ::getpid() << "\n";
          ::alarm(30);  // were the kill to fail, the child would end here, not hang the test
          ::pause();
        }
        return quick_record(r);
      },
      fake_describe);
  std::_Exit(t.interrupted != 0 ? 128 + t.interrupted : 0);
}

std::vector<std::string> overall_ids(const fs::path& out) {
  const CsvTable t = read_csv((out / "runs.csv").string());
  std::vector<std::string> ids;
  for (const auto& r : t.rows)
    if (r[t.column("nlp")] == "all") ids.push_back(r[t.column("run_id")]);
  return ids;
}

TEST(FolderLock, ASecondHolderIsRefusedNamingTheFolderAndPid) {
  const fs::path d = fresh_dir("lock");
  {
    const FolderLock first(d.string(), "--out");
    EXPECT_EQ(read_text(d / "suite.lock"), std::to_string(::getpid()) + "\n");
    try {
      const FolderLock second(d.string(), "--out");
      ADD_FAILURE() << "a second lock was taken";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "--out: " + d.string() + " is in use by another suite (pid " +
                                           std::to_string(::getpid()) +
                                           "); wait for it to end or choose another folder");
    }
  }
  // Released with its holder; a file left by a dead holder (a PID in it, no lock) is taken over.
  std::ofstream(d / "suite.lock") << "999999999\n";
  EXPECT_NO_THROW(const FolderLock again(d.string(), "--out"));
  fs::remove_all(d);
}

TEST(SuiteInterrupt, TwoSuitesOnOneFolderTheSecondIsRefused) {
  const fs::path d = fresh_dir("two"), out = d / "out", pid_file = d / "child.pid";
  const pid_t suite = start_suite(out, "sqp", pid_file);
  ASSERT_TRUE(wait_for_file(pid_file));
  try {
    run_suite_matrix(three_runs(), quiet(out, true), [](const RunSpec& r, const Matrix&, const std::string&) {
      return quick_record(r);
    }, fake_describe);
    ADD_FAILURE() << "the second suite ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(out.string() + " is in use by another suite (pid " + std::to_string(suite) +
                                         ")"),
              std::string::npos)
        << e.what();
  }
  ::kill(suite, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(suite, &status, 0), suite);
  EXPECT_EQ(overall_ids(out), std::vector<std::string>{"paper-a2_ipopt_rk4_exact_default_cold_r1"});
  fs::remove_all(d);
}

// SIGTERM, SIGINT, SIGHUP to the suite's PID alone (not its group), with the second of three runs in progress.
TEST(SuiteInterrupt, ASignalEndsTheRunsGroupRecordsNothingOfItAndTheResumeIsExact) {
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    SCOPED_TRACE(sig);
    const fs::path d = fresh_dir("sig"), out = d / "out", pid_file = d / "child.pid";
    const pid_t suite = start_suite(out, "sqp", pid_file);
    ASSERT_TRUE(wait_for_file(pid_file));
    const pid_t child = std::stoi(read_text(pid_file));
    EXPECT_EQ(::getpgid(child), child);  // the run leads its own group
    ASSERT_EQ(::kill(suite, sig), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(suite, &status, 0), suite);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    EXPECT_TRUE(process_gone(child));
    EXPECT_TRUE(group_gone(child));
    // The run that was done has its rows; the interrupted one none, and no folder left half written.
    EXPECT_EQ(overall_ids(out), std::vector<std::string>{"paper-a2_ipopt_rk4_exact_default_cold_r1"});
    EXPECT_FALSE(fs::exists(out / "runs" / "paper-a2_sqp_rk4_exact_default_cold_r1"));

    std::vector<std::string> called;
    const SuiteTotals t = run_suite_matrix(three_runs(), quiet(out, true),
                                           [&](const RunSpec& r, const Matrix&, const std::string&) {
                                             std::ofstream(d / "called.txt", std::ios::app) << r.run_id << "\n";
                                             return quick_record(r);
                                           },
                                           fake_describe);
    EXPECT_EQ(t.skipped, 1);
    EXPECT_EQ(t.ran, 2);
    EXPECT_EQ(read_text(d / "called.txt"),
              "paper-a2_sqp_rk4_exact_default_cold_r1\npaper-a2_slsqp_rk4_qn_default_cold_r1\n");
    const std::vector<std::string> ids = overall_ids(out);
    EXPECT_EQ(ids.size(), 3u);
    EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), 3u);
    fs::remove_all(d);
  }
}

TEST(SuiteInterrupt, TheRunDiesWithTheSuiteEvenOnSigkill) {
  const fs::path d = fresh_dir("kill"), out = d / "out", pid_file = d / "child.pid";
  const pid_t suite = start_suite(out, "ipopt", pid_file);
  ASSERT_TRUE(wait_for_file(pid_file));
  const pid_t child = std::stoi(read_text(pid_file));
  ASSERT_EQ(::kill(suite, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(suite, &status, 0), suite);
  EXPECT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(process_gone(child));
  // The lock went with them: the folder can be resumed at once.
  EXPECT_NO_THROW(const FolderLock lock(out.string(), "--out"));
  fs::remove_all(d);
}

TEST(SuiteResume, ADifferentMatrixIsRefusedNamingTheDifference) {
  const fs::path d = fresh_dir("same"), out = d / "out";
  auto fn = [](const RunSpec& r, const Matrix&, const std::string&) { return quick_record(r); };
  run_suite_matrix(three_runs(), quiet(out), fn, fake_describe);
  Matrix other = three_runs();
  other.max_iter = 100;  // not part of the run id: the old rows would count as this work
  try {
    run_suite_matrix(other, quiet(out, true), fn, fake_describe);
    ADD_FAILURE() << "resumed another matrix";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--resume: " + out.string() +
                                         " was run with max_iter = 3000, this suite has 100; choose another folder");
  }
  SuiteOptions longer = quiet(out, true);
  longer.timeout_s = 120;
  EXPECT_THROW(run_suite_matrix(three_runs(), longer, fn, fake_describe), std::invalid_argument);
  // The same matrix resumes (nothing left to do).
  EXPECT_EQ(run_suite_matrix(three_runs(), quiet(out, true), fn, fake_describe).skipped, 3);
  fs::remove_all(d);
}

// The command line: the last line says how many runs are done and the command that resumes; that command,
// run as given, completes the folder. A real (coarse, 9-interval) paper-a2 by the SQP, twice.
TEST(SuiteInterruptCli, TheLastLineGivesTheExactResumeCommand) {
  const fs::path d = fresh_dir("cli"), out = d / "out", err_file = d / "stderr.txt";
  const std::string matrix = (d / "tiny.toml").string();
  std::ofstream(matrix) << "scenarios = [\"paper-a2\"]\nbackends = [\"sqp\"]\nexecute = false\nrepeat = 2\n";
  const std::vector<std::string> args = {"--matrix", matrix, "--out", out.string(), "--delta", "0.25", "--quiet"};
  const pid_t suite = ::fork();
  if (suite == 0) {
    std::FILE* f = std::freopen(err_file.c_str(), "w", stderr);
    (void)f;
    std::FILE* o = std::freopen("/dev/null", "w", stdout);
    (void)o;
    std::_Exit(tb::cli::run_suite(args));
  }
  // The first run's folder is made under the suite's interrupt guard.
  ASSERT_TRUE(wait_for_path(out / "runs" / "paper-a2+delta0.25_sqp_rk4_exact_default_cold_r1"));
  ::kill(suite, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(suite, &status, 0), suite);
  ASSERT_TRUE(WIFEXITED(status));
  const std::string err = read_text(err_file);
  if (WEXITSTATUS(status) == 0) GTEST_SKIP() << "the suite ended before the signal reached it";
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << err;
  const size_t done = overall_ids(out).size();
  const std::string expected = "throwbench suite: interrupted by SIGTERM: " + std::to_string(done) +
                               " of 2 runs done (in " + out.string() + "/runs.csv); resume with: throwbench suite "
                               "--matrix " + matrix + " --out " + out.string() + " --delta 0.25 --quiet --resume\n";
  ASSERT_GE(err.size(), expected.size()) << err;
  EXPECT_EQ(err.substr(err.size() - expected.size()), expected);

  // The command as printed, word by word.
  std::istringstream words(expected.substr(expected.find("resume with: ") + 13));
  std::vector<std::string> resume;
  for (std::string w; words >> w;) resume.push_back(w);
  ASSERT_EQ(resume.at(0), "throwbench");
  ASSERT_EQ(resume.at(1), "suite");
  testing::internal::CaptureStdout();
  EXPECT_EQ(tb::cli::run_suite(std::vector<std::string>(resume.begin() + 2, resume.end())), 0);
  testing::internal::GetCapturedStdout();
  const std::vector<std::string> ids = overall_ids(out);
  EXPECT_EQ(ids, (std::vector<std::string>{"paper-a2+delta0.25_sqp_rk4_exact_default_cold_r1",
                                           "paper-a2+delta0.25_sqp_rk4_exact_default_cold_r2"}));
  fs::remove_all(d);
}

// ---- a signal at each moment of the suite's loop ----

// A run's record with two iterations of history: rows to be found once each, neither lost nor doubled.
RunRecord record_with_history(const RunSpec& run) {
  RunRecord r = quick_record(run);
  for (int k = 0; k < 2; ++k) {
    HistoryRow h;
    h.nlp = "(26)";
    h.it.iter = k;
    r.history.push_back(h);
  }
  return r;
}

struct Moment {
  const char* name;
  int signal;
  int run;                  // the run (1..3) at which it comes
  bool in_run;              // while the run's child solves (else at `at` in the suite's loop)
  SuiteMoment at;
  bool half_line;           // a SIGKILL inside a row's write: half a line left at the end of runs.csv
  int recorded;             // runs with their overall row after the signal
};

// The suite in a forked process; the signal comes from the run's child (in_run: to the suite's PID, as a
// batch system sends it, the child then waiting to be ended) or from the loop's hook. Every run's child
// appends its PID to `pids`.
pid_t start_suite_at(const fs::path& out, const fs::path& pids, const Moment& m) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const pid_t suite = ::getpid();
  SuiteOptions o = quiet(out);
  o.at_moment = [&](SuiteMoment at, int index) {
    if (m.in_run || at != m.at || index != m.run) return;
    if (m.half_line) std::ofstream(out / "runs.csv", std::ios::app) << "paper-a2_slsqp_rk4_qn_def";
    ::kill(suite, m.signal);
  };
  const SuiteTotals t = run_suite_matrix(
      three_runs(), o,
      [&](const RunSpec& r, const Matrix&, const std::string&) {
        std::ofstream(pids, std::ios::app) << ::getpid() << "\n";
        if (m.in_run && r.backend == std::vector<std::string>{"ipopt", "sqp", "slsqp"}[m.run - 1]) {
          ::kill(suite, m.signal);
          ::alarm(30);  // were the kill to fail, the child would end here, not hang the test
          ::pause();
        }
        return record_with_history(r);
      },
      fake_describe);
  std::_Exit(t.interrupted != 0 ? 128 + t.interrupted : 0);
}

std::vector<pid_t> read_pids(const fs::path& p) {
  std::vector<pid_t> v;
  std::ifstream in(p);
  for (long x; in >> x;) v.push_back(static_cast<pid_t>(x));
  return v;
}

TEST(SuiteInterrupt, AtEveryMomentNoOrphanNoLostOrDoubledRowAndAnExactResume) {
  const std::vector<std::string> ids = {"paper-a2_ipopt_rk4_exact_default_cold_r1",
                                        "paper-a2_sqp_rk4_exact_default_cold_r1",
                                        "paper-a2_slsqp_rk4_qn_default_cold_r1"};
  const Moment moments[] = {
      {"SIGTERM before the first run ends", SIGTERM, 1, true, SuiteMoment::kRunRecorded, false, 0},
      {"SIGKILL before the first run ends", SIGKILL, 1, true, SuiteMoment::kRunRecorded, false, 0},
      {"SIGTERM between runs 1 and 2", SIGTERM, 1, false, SuiteMoment::kRunRecorded, false, 1},
      {"SIGKILL between runs 2 and 3", SIGKILL, 2, false, SuiteMoment::kRunRecorded, false, 2},
      // Under the guard a signal cannot cut the rows: the run is written whole, then the suite stops.
      {"SIGTERM between a run's rows", SIGTERM, 2, false, SuiteMoment::kBeforeOverallRow, false, 2},
      // SIGKILL can: run 3's NLP row and history rows without its overall row, half a line after them.
      {"SIGKILL inside a run's rows", SIGKILL, 3, false, SuiteMoment::kBeforeOverallRow, true, 2},
  };
  for (const Moment& m : moments) {
    SCOPED_TRACE(m.name);
    const fs::path d = fresh_dir("moment"), out = d / "out", pids = d / "pids.txt";
    const pid_t suite = start_suite_at(out, pids, m);
    int status = 0;
    ASSERT_EQ(::waitpid(suite, &status, 0), suite);
    if (m.signal == SIGKILL) {
      EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    } else {
      ASSERT_TRUE(WIFEXITED(status));
      EXPECT_EQ(WEXITSTATUS(status), 128 + m.signal);
    }
    // No run's child or its group left behind (each child leads its group; SIGKILL: PR_SET_PDEATHSIG).
    const std::vector<pid_t> children = read_pids(pids);
    EXPECT_EQ(children.size(), static_cast<size_t>(m.run));  // runs 1..m.run were started
    for (const pid_t c : children) {
      EXPECT_TRUE(process_gone(c)) << c;
      EXPECT_TRUE(group_gone(c)) << c;
    }
    EXPECT_EQ(overall_ids(out), std::vector<std::string>(ids.begin(), ids.begin() + m.recorded));

    // The resume runs exactly the runs without their overall row, in order, and leaves every row once.
    const SuiteTotals t = run_suite_matrix(three_runs(), quiet(out, true),
                                           [&](const RunSpec& r, const Matrix&, const std::string&) {
                                             std::ofstream(d / "called.txt", std::ios::app) << r.run_id << "\n";
                                             return record_with_history(r);
                                           },
                                           fake_describe);
    EXPECT_EQ(t.skipped, m.recorded);
    EXPECT_EQ(t.ran, 3 - m.recorded);
    std::string expected_calls;
    for (int i = m.recorded; i < 3; ++i) expected_calls += ids[static_cast<size_t>(i)] + "\n";
    EXPECT_EQ(read_text(d / "called.txt"), expected_calls);
    EXPECT_EQ(overall_ids(out), ids);
    const CsvTable runs = read_csv((out / "runs.csv").string()), hist = read_csv((out / "history.csv").string());
    ASSERT_EQ(runs.rows.size(), 6u);  // per run: its NLP's row, then its overall row
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(runs.rows[2 * i][runs.column("run_id")], ids[i]);
      EXPECT_EQ(runs.rows[2 * i][runs.column("nlp")], "(26)");
      EXPECT_EQ(runs.rows[2 * i + 1][runs.column("run_id")], ids[i]);
    }
    ASSERT_EQ(hist.rows.size(), 6u);  // two iterations per run
    for (size_t i = 0; i < 6; ++i) {
      EXPECT_EQ(hist.rows[i][hist.column("run_id")], ids[i / 2]);
      EXPECT_EQ(hist.rows[i][hist.column("iter")], std::to_string(i % 2));
    }
    fs::remove_all(d);
  }
}

}  // namespace test_suite_interrupt
}  // namespace tb::suite
