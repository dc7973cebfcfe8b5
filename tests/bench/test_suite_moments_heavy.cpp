// A signal at each moment of the suite's loop (the moments during a run: test_suite_interrupt.cpp): between
// runs, between a run's rows, inside a row. The loop's hook (SuiteOptions::at_moment) sends it, so each moment
// is hit exactly, without sleeps. Each leaves no process of any run, the rows of exactly the runs done, and a
// resume that redoes exactly the others, every row and history row once. Optimized build only: every run is a
// forked child, and forking a sanitized process costs about 0.3 s.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_runner.hpp"
#include "tests/bench/suite_interrupt_helpers.hpp"

namespace tb::suite {
namespace test_suite_moments_heavy {
namespace fs = std::filesystem;
using namespace interrupt_helpers;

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
  SuiteMoment at;
  bool half_line;           // a SIGKILL inside a row's write: half a line left at the end of runs.csv
  int recorded;             // runs with their overall row after the signal
};

// The suite in a forked process; the loop's hook sends the signal to the suite's PID, as a batch system
// would. Every run's child appends its PID to `pids`.
pid_t start_suite_at(const fs::path& out, const fs::path& pids, const Moment& m) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const pid_t suite = ::getpid();
  SuiteOptions o = quiet(out);
  o.at_moment = [&](SuiteMoment at, int index) {
    if (at != m.at || index != m.run) return;
    if (m.half_line) std::ofstream(out / "runs.csv", std::ios::app) << "paper-a2_slsqp_rk4_qn_def";
    ::kill(suite, m.signal);
  };
  const SuiteTotals t = run_suite_matrix(
      three_runs(), o,
      [&](const RunSpec& r, const Matrix&, const std::string&) {
        std::ofstream(pids, std::ios::app) << ::getpid() << "\n";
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

TEST(SuiteMoments, AtEveryMomentNoOrphanNoLostOrDoubledRowAndAnExactResume) {
  const std::vector<std::string> ids = {"paper-a2_ipopt_rk4_exact_default_cold_r1",
                                        "paper-a2_sqp_rk4_exact_default_cold_r1",
                                        "paper-a2_slsqp_rk4_qn_default_cold_r1"};
  const Moment moments[] = {
      {"SIGTERM between runs 1 and 2", SIGTERM, 1, SuiteMoment::kRunRecorded, false, 1},
      {"SIGKILL between runs 2 and 3", SIGKILL, 2, SuiteMoment::kRunRecorded, false, 2},
      // Under the guard a signal cannot cut the rows: the run is written whole, then the suite stops.
      {"SIGTERM between a run's rows", SIGTERM, 2, SuiteMoment::kBeforeOverallRow, false, 2},
      // SIGKILL can: run 3's NLP row and history rows without its overall row, half a line after them.
      {"SIGKILL inside a run's rows", SIGKILL, 3, SuiteMoment::kBeforeOverallRow, true, 2},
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

}  // namespace test_suite_moments_heavy
}  // namespace tb::suite
