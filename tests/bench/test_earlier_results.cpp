// Earlier results are refused, not overwritten (tests/fixtures/bad/cases.toml has the refusals): with
// --force, solve replaces only its run folder's own files, the suite removes only its own and its report's
// files (a max_range/ folder stays), max-range replaces its CSV.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_runner.hpp"
#include "tests/bench/stand_in_run.hpp"

namespace tb::suite {
namespace test_earlier_results {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_earlier_" + name + "_" + std::to_string(::getpid()));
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

RunRecord one_nlp_record(const RunSpec& run) { return stand_in_run::record_of(run, stand_in_run::solved_nlp()); }

TEST(EarlierResults, SuiteForceRemovesOnlyTheSuitesAndTheReportsFiles) {
  const fs::path out = fresh_dir("suite");
  const Matrix m = parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n", "one.toml");
  auto fn = [](const RunSpec& r, const Matrix&, const std::string&) { return one_nlp_record(r); };
  SuiteOptions o;
  o.out_dir = out.string();
  o.progress = false;
  run_suite_matrix(m, o, fn, [](const RunSpec&) { return ScenarioInfo{2, 13.0}; });
  // An earlier suite's rows and a stale run folder, its report, and max-range CSVs put in for the report.
  std::ofstream(out / "runs.csv", std::ios::app) << "stale\n";
  fs::create_directories(out / "runs" / "stale_run");
  std::ofstream(out / "report.md") << "old report\n";
  fs::create_directories(out / "figures");
  std::ofstream(out / "figures" / "a.png") << "png";
  fs::create_directories(out / "max_range");
  std::ofstream(out / "max_range" / "paper-a2_ipopt_rk4.csv") << "kept\n";
  EXPECT_THROW(run_suite_matrix(m, o, fn, [](const RunSpec&) { return ScenarioInfo{2, 13.0}; }),
               std::invalid_argument);

  o.force = true;
  const SuiteTotals t = run_suite_matrix(m, o, fn, [](const RunSpec&) { return ScenarioInfo{2, 13.0}; });
  EXPECT_EQ(t.ran, 1);
  EXPECT_EQ(t.skipped, 0);
  EXPECT_EQ(read_csv((out / "runs.csv").string()).rows.size(), 2u);  // this suite's NLP and overall rows only
  EXPECT_FALSE(fs::exists(out / "runs" / "stale_run"));
  EXPECT_FALSE(fs::exists(out / "report.md"));
  EXPECT_FALSE(fs::exists(out / "figures"));
  EXPECT_EQ(read_text(out / "max_range" / "paper-a2_ipopt_rk4.csv"), "kept\n");

  o.resume = true;  // the two exclude each other
  EXPECT_THROW(run_suite_matrix(m, o, fn, [](const RunSpec&) { return ScenarioInfo{2, 13.0}; }),
               std::invalid_argument);
  fs::remove_all(out);
}

// A real solve on a coarse grid (9 intervals, the SQP): refused into a folder of an earlier run, and with
// --force its files replaced, the execution files of the earlier plan removed, other files kept.
TEST(EarlierResults, SolveForceReplacesTheRunFolderFilesOnly) {
  const fs::path out = fresh_dir("solve");
  std::ofstream(out / "summary.json") << "{\"earlier\": true}\n";
  std::ofstream(out / "execution.json") << "{\"executable\": true}\n";
  std::ofstream(out / "notes.txt") << "mine\n";
  const std::vector<std::string> args = {"--scenario", "paper-a2", "--backend", "sqp", "--delta", "0.25",
                                         "--execute", "off", "--out", out.string()};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(cli::run_solve(args), 2);
  const std::string refused = testing::internal::GetCapturedStderr();
  testing::internal::GetCapturedStdout();
  EXPECT_NE(refused.find("already holds execution.json and 2 more"), std::string::npos) << refused;
  EXPECT_EQ(read_text(out / "summary.json"), "{\"earlier\": true}\n");

  std::vector<std::string> forced = args;
  forced.push_back("--force");
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = cli::run_solve(forced);
  const std::string err = testing::internal::GetCapturedStderr();
  testing::internal::GetCapturedStdout();
  EXPECT_NE(rc, 2) << err;
  EXPECT_NE(read_text(out / "summary.json").find("\"scenario\": \"paper-a2\""), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  EXPECT_FALSE(fs::exists(out / "execution.json"));  // it judged the earlier plan
  EXPECT_EQ(read_text(out / "notes.txt"), "mine\n");
  fs::remove_all(out);
}

TEST(EarlierResults, MaxRangeForceReplacesTheCsv) {
  const fs::path d = fresh_dir("mr");
  const std::string csv = (d / "mr.csv").string();
  std::ofstream(csv) << "an earlier search\n";
  const std::vector<std::string> args = {"--scenario", "paper-a2", "--backend", "sqp",   "--start", "12",
                                         "--stop",     "12",       "--timeout", "0.001", "--delta", "0.25",
                                         "--warm-start", "off",    "--out",     csv};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(cli::run_max_range(args), 2);
  testing::internal::GetCapturedStderr();
  testing::internal::GetCapturedStdout();
  EXPECT_EQ(read_text(csv), "an earlier search\n");

  std::vector<std::string> forced = args;
  forced.push_back("--force");
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(cli::run_max_range(forced), 1);  // 1 ms: no goal reached, one time_limit row
  testing::internal::GetCapturedStderr();
  testing::internal::GetCapturedStdout();
  const CsvTable t = read_csv(csv);
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0][t.column("goal")], "12");
  fs::remove_all(d);
}

}  // namespace test_earlier_results
}  // namespace tb::suite
