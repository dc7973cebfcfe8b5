// `throwbench compare BASE NEW` (bench/lib/suite_summary.hpp): cells of two folders side by side, the ratio of
// the median CPU times, and whether the difference is within the runs' own spread.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_summary.hpp"

namespace tb::test_compare {
using suite::Comparison;

CsvTable folder(const std::vector<std::tuple<std::string, std::string, double, bool>>& runs) {
  CsvTable t;
  t.header = suite::runs_columns();
  for (const auto& [scenario, backend, cpu, solved] : runs) {
    CsvRow r(&suite::runs_columns());
    r.set("nlp", "all").set("scenario", scenario).set("goal_m", "13").set("backend", backend).set("integrator", "rk4");
    r.set("hessian", "exact").set("tol", "1e-06").set("warm_start", "cold").set("status", "success");
    r.set("nlp_solved", solved).set("wall_s", cpu).set("cpu_s", cpu).set("iterations", 10L);
    t.rows.push_back(r.values());
  }
  return t;
}

TEST(Compare, RatioAndWhetherTheDifferenceIsWithinTheSpread) {
  const CsvTable base = folder({{"paper-a2", "ipopt", 1.0, true}, {"paper-a2", "ipopt", 1.2, true},
                                {"paper-a2", "sqp", 0.50, true},  {"paper-a2", "sqp", 0.52, true},
                                {"paper-a1", "sqp", 2.0, true},   {"paper-a0", "ipopt", 5.0, false}});
  const CsvTable fresh = folder({{"paper-a2", "ipopt", 1.1, true}, {"paper-a2", "ipopt", 1.3, true},
                                 {"paper-a2", "sqp", 0.25, true},  {"paper-a2", "sqp", 0.26, true},
                                 {"paper-a1", "sqp", 1.0, true},   {"paper-a0", "ipopt", 4.0, true},
                                 {"paper-a0", "sqp", 0.3, true}});
  const std::vector<Comparison> c = suite::compare_folders(base, fresh);
  ASSERT_EQ(c.size(), 5u);
  // The report's order: paper-a0, paper-a1, paper-a2; ipopt before sqp.
  EXPECT_EQ(c[0].problem, "paper-a0 (goal 13, rk4, tol 1e-06, cold)");
  EXPECT_EQ(c[0].solver, "ipopt");
  EXPECT_EQ(c[0].note, "solved in NEW only");
  EXPECT_TRUE(std::isnan(c[0].ratio));
  EXPECT_EQ(c[1].solver, "sqp");
  EXPECT_EQ(c[1].note, "only in NEW");
  EXPECT_EQ(c[2].note, "one run: no spread to judge by");
  EXPECT_DOUBLE_EQ(c[2].ratio, 0.5);
  EXPECT_EQ(c[3].solver, "ipopt");  // [1.0, 1.2] and [1.1, 1.3] overlap
  EXPECT_NEAR(c[3].ratio, 1.2 / 1.1, 1e-12);
  EXPECT_EQ(c[3].note, "within the runs' spread");
  EXPECT_EQ(c[4].solver, "sqp");  // [0.50, 0.52] and [0.25, 0.26] do not
  EXPECT_NEAR(c[4].ratio, 0.255 / 0.51, 1e-12);
  EXPECT_EQ(c[4].note, "faster beyond the spread");
  const std::string text = suite::comparison_table(c);
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  EXPECT_NE(text.find("  sqp              0.5100     0.2550    0.500      10      10     2/2     2/2 faster beyond the spread"),
            std::string::npos)
      << text;
}

TEST(Compare, AFolderWithoutRunsOrOfAnotherVersionIsRefused) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("tb_test_compare_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d / "old");
  write_text_atomic((d / "old" / "runs.csv").string(), "run_id,scenario,goal\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(cli::run_compare({(d / "none").string(), (d / "old").string()}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("BASE: no "), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(cli::run_compare({(d / "old").string(), (d / "old").string()}), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("BASE: " + (d / "old" / "runs.csv").string() + " has no column nlp"), std::string::npos) << err;
  std::filesystem::remove_all(d);
}

}  // namespace tb::test_compare
