// One writer per results folder (bench/lib/folder_lock.hpp) and a suite stopped by a signal
// (InterruptGuard, run_isolated): a second suite on a folder is refused naming the holder's PID, a lock of a
// dead process is taken over; SIGTERM, SIGINT, SIGHUP and SIGKILL to the suite's PID alone leave no process
// behind, no lost or duplicated row, and a resume that completes exactly the runs not done (the moments of
// the loop between runs and rows: test_suite_moments_heavy.cpp).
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
#include "tests/bench/suite_interrupt_helpers.hpp"

namespace tb::suite {
namespace test_suite_interrupt {
namespace fs = std::filesystem;

using namespace interrupt_helpers;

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
// run as given, completes the folder. A real (coarse, 9-interval) paper-a2 by the SQP, six times: the signal
// comes when the first run's folder appears, long before the sixth run could end.
TEST(SuiteInterruptCli, TheLastLineGivesTheExactResumeCommand) {
  const fs::path d = fresh_dir("cli"), out = d / "out", err_file = d / "stderr.txt";
  const std::string matrix = (d / "tiny.toml").string();
  std::ofstream(matrix) << "scenarios = [\"paper-a2\"]\nbackends = [\"sqp\"]\nexecute = false\nrepeat = 6\n";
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
  ASSERT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << err;
  const size_t done = overall_ids(out).size();
  const std::string expected = "throwbench suite: interrupted by SIGTERM: " + std::to_string(done) +
                               " of 6 runs done (in " + out.string() + "/runs.csv); resume with: throwbench suite "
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
  std::vector<std::string> all;
  for (int r = 1; r <= 6; ++r) all.push_back("paper-a2+delta0.25_sqp_rk4_exact_default_cold_r" + std::to_string(r));
  EXPECT_LT(done, all.size());
  EXPECT_EQ(ids, all);
  fs::remove_all(d);
}


}  // namespace test_suite_interrupt
}  // namespace tb::suite
