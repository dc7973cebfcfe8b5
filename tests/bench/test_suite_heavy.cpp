// The suite and max-range with real solves (optimized build only): paper-a2 by Ipopt and the custom SQP,
// verified, validated and compared; max-range over three goals, cold and warm.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <cmath>
#include <fstream>

#include "bench/cli/commands.hpp"
#include "bench/lib/suite_csv.hpp"

namespace test_suite_heavy {
namespace fs = std::filesystem;
using tb::CsvTable;
using tb::read_csv;

// A field as a number; NaN when empty (so that a failed expectation reads as one, not as an exception).
double num(const std::string& s) { return s.empty() ? std::nan("") : std::stod(s); }

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_suite_heavy_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(SuiteHeavy, TwoRealRunsOnPaperA2) {
  const fs::path d = fresh_dir("two");
  const std::string m = (d / "two.toml").string();
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"sqp\"]\ntimeout_s = 300\n";
  testing::internal::CaptureStdout();
  ASSERT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string(), "--quiet"}), 0);
  const std::string summary = testing::internal::GetCapturedStdout();
  const CsvTable runs = read_csv((d / "out" / "runs.csv").string());
  ASSERT_EQ(runs.header, tb::suite::runs_columns());
  ASSERT_EQ(runs.rows.size(), 4u);
  for (const auto& r : runs.rows) {
    SCOPED_TRACE(r[runs.column("run_id")] + " " + r[runs.column("nlp")]);
    EXPECT_EQ(r[runs.column("status")], "success");
    EXPECT_EQ(r[runs.column("success")], "1");  // nlp_solved (NLP rows), and plan_consistent (the overall row)
    EXPECT_EQ(r[runs.column("nlp_solved")], "1");
    EXPECT_EQ(r[runs.column("solver_says_success")], "1");
    EXPECT_LE(num(r[runs.column("primal_inf")]), 1e-5);
    EXPECT_LE(num(r[runs.column("dual_inf")]), 1e-5);
    EXPECT_LT(num(r[runs.column("objective_gap")]), 1e-4);  // both reach the same optimum
    EXPECT_GT(num(r[runs.column("f_evals")]), 0);
    EXPECT_GT(num(r[runs.column("rhs_evals")]), 0);
    if (r[runs.column("nlp")] == "all") {
      EXPECT_LT(num(r[runs.column("landing_error_m")]), 0.02);
      EXPECT_GE(num(r[runs.column("min_margin_knots_Nm")]), -1e-6);
      EXPECT_EQ(r[runs.column("plan_consistent")], "1");
      // Executed in MuJoCo closed loop (the suite's default): paper-a2 lands and comes to rest.
      EXPECT_EQ(r[runs.column("executable")], "1") << r[runs.column("exec_check")];
      EXPECT_LT(num(r[runs.column("exec_landing_error_m")]), 0.02);
      EXPECT_GT(num(r[runs.column("exec_min_support_force_N")]), 10.0);  // measured 42.6 N (rear caster)
      EXPECT_LT(num(r[runs.column("landing_sensitivity")]), 1e3);     // measured 64
      EXPECT_LT(num(r[runs.column("max_defect")]), 1e-3);
      EXPECT_EQ(r[runs.column("intervals_outside_support")], "0");
    }
  }
  const CsvTable hist = read_csv((d / "out" / "history.csv").string());
  EXPECT_GT(hist.rows.size(), 4u);
  for (const char* id : {"paper-a2_ipopt_rk4_exact_default_cold_r1", "paper-a2_sqp_rk4_exact_default_cold_r1"}) {
    const CsvTable traj = read_csv((d / "out" / "runs" / id / "trajectory.csv").string());
    EXPECT_EQ(traj.rows.size(), 91u) << id;  // N_t + N_s + 1 knots
    EXPECT_TRUE(fs::exists(d / "out" / "runs" / id / "result.json"));
  }
  EXPECT_NE(summary.find("ipopt"), std::string::npos);
  EXPECT_NE(summary.find("2 success"), std::string::npos) << summary;

  // The report renders from a real folder too.
  const std::string cmd = std::string(THROWBENCH_SOURCE_DIR) + "/reports/render.sh " + (d / "out").string() +
                          " > " + (d / "render.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::exists(d / "out" / "figures" / "motion_paper-a2.png"));
  fs::remove_all(d);
}

TEST(SuiteHeavy, MaxRangeColdAndWarm) {
  const fs::path d = fresh_dir("mr");
  const std::string csv = (d / "mr.csv").string();
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = tb::cli::run_max_range({"--scenario", "paper-a2", "--backend", "sqp", "--start", "12.8", "--stop",
                                         "13.0", "--step", "0.1", "--out", csv});
  testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << out;
  const CsvTable t = read_csv(csv);
  ASSERT_EQ(t.rows.size(), 5u) << out;  // 12.8 cold; 12.9 and 13.0 cold and warm
  long cold_it = 0, warm_it = 0;
  for (const auto& r : t.rows) {
    EXPECT_EQ(r[t.column("success")], "1") << r[t.column("goal")] << " " << r[t.column("warm_start")];
    if (r[t.column("goal")] == "12.8") continue;
    (r[t.column("warm_start")] == "warm" ? warm_it : cold_it) += std::stol(r[t.column("iterations")]);
  }
  EXPECT_LT(warm_it, cold_it);  // a neighbouring goal's solution is a better start than rest
  EXPECT_NE(out.find("largest goal reached cold 13"), std::string::npos) << out;
  fs::remove_all(d);
}

}  // namespace test_suite_heavy
