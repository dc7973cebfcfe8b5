// `throwbench suite` and `throwbench max-range` through their command lines, with the real pipeline:
// bad input is refused naming the option or key, a real run stopped by --timeout is a `timeout` row.
// (Real solves to the end are in test_suite_heavy.cpp.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "bench/cli/commands.hpp"
#include "bench/lib/suite_csv.hpp"

namespace {
namespace fs = std::filesystem;
using tb::read_csv;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_suite_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(SuiteCli, MalformedMatrixIsRejectedNamingTheKey) {
  const fs::path d = fresh_dir("bad");
  const std::string m = (d / "bad.toml").string();
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\ntolerance = [\"low\"]\n";
  testing::internal::CaptureStderr();
  const int rc = tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string()});
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, 2);
  EXPECT_NE(err.find("bad.toml: tolerance: unknown key"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "out" / "runs.csv"));

  // A scenario that does not exist is refused before anything runs, naming it.
  std::ofstream(m) << "scenarios = [\"paper-a9\"]\nbackends = [\"ipopt\"]\n";
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string()}), 2);
  const std::string err2 = testing::internal::GetCapturedStderr();
  EXPECT_NE(err2.find("paper-a9"), std::string::npos) << err2;

  // A sweep whose delta does not divide the horizon, named with its key.
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n[sweep]\ndelta = [0.03]\n";
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string()}), 2);
  const std::string err3 = testing::internal::GetCapturedStderr();
  EXPECT_NE(err3.find("sweep.delta"), std::string::npos) << err3;

  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--out", (d / "out").string()}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--matrix"), std::string::npos);
  fs::remove_all(d);
}

TEST(SuiteCli, ARealRunStoppedByTheTimeoutIsARow) {
  const fs::path d = fresh_dir("timeout");
  const std::string m = (d / "t.toml").string();
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n";
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string(), "--timeout", "0.3"});
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(rc, 0) << err;
  const tb::CsvTable runs = read_csv((d / "out" / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 1u);
  EXPECT_EQ(runs.rows[0][runs.column("status")], "timeout");
  EXPECT_EQ(runs.rows[0][runs.column("nlp")], "all");
  EXPECT_EQ(runs.rows[0][runs.column("approach")], "2");
  EXPECT_EQ(runs.rows[0][runs.column("goal")], "13");
  EXPECT_NE(err.find("[1/1] paper-a2_ipopt_rk4_exact_default_cold_r1"), std::string::npos) << err;
  EXPECT_NE(out.find("1 timeouts"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(d / "out" / "meta.json"));

  // --resume on the finished folder runs nothing; without it the folder is refused.
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string()}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--resume"), std::string::npos);
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string(), "--resume"}), 0);
  testing::internal::GetCapturedStderr();
  EXPECT_NE(testing::internal::GetCapturedStdout().find("0 runs"), std::string::npos);
  EXPECT_EQ(read_csv((d / "out" / "runs.csv").string()).rows.size(), 1u);
  fs::remove_all(d);
}

TEST(MaxRangeCli, BadInputIsRefusedNamingTheOption) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_max_range({"--scenario", "paper-a2", "--backend", "ipop"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("ipop"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_max_range({"--scenario", "paper-a2", "--warm-start", "maybe"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--warm-start"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_max_range({"--scenario", "paper-a2", "--start", "13", "--stop", "12"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--stop"), std::string::npos);
}

TEST(MaxRangeCli, AGoalThatTimesOutEndsTheSearchWithARow) {
  const fs::path d = fresh_dir("mr");
  const std::string csv = (d / "mr.csv").string();
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = tb::cli::run_max_range({"--scenario", "paper-a2", "--backend", "ipopt", "--start", "12", "--timeout",
                                         "0.3", "--out", csv});
  testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 1);  // no goal was reached: a timeout before the first reached goal ends the search
  const tb::CsvTable t = read_csv(csv);
  ASSERT_EQ(t.rows.size(), 1u);  // cold only: no previous solution to warm-start from
  EXPECT_EQ(t.rows[0][t.column("status")], "timeout");
  EXPECT_EQ(t.rows[0][t.column("goal")], "12");
  EXPECT_EQ(t.rows[0][t.column("warm_start")], "cold");
  EXPECT_NE(out.find("largest goal reached cold none"), std::string::npos) << out;
  fs::remove_all(d);
}

}  // namespace
