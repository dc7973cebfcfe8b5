// `throwbench suite` and `throwbench max-range` through their command lines, with the real pipeline:
// bad input is refused naming the option or key, a real run that reaches --timeout is a `time_limit` row
// (its solver stops first, the hard kill comes a grace later).
// (Real solves to the end are in test_suite_heavy.cpp.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"
#include "bench/lib/suite_csv.hpp"

namespace test_suite_cli {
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
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string(), "--delta", "0.125"}), 2);
  const std::string err2 = testing::internal::GetCapturedStderr();
  EXPECT_NE(err2.find("paper-a9"), std::string::npos) << err2;

  // A sweep whose delta does not divide the horizon, named with its key.
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n[sweep]\ndelta = [0.03]\n";
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string()}), 2);
  const std::string err3 = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err3, "throwbench suite: " + m + ": sweep.delta: paper-a2: 0.03 does not divide T_t = 1 (within 1e-9 s)\n");

  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--out", (d / "out").string()}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--matrix"), std::string::npos);
  fs::remove_all(d);
}

TEST(SuiteCli, ARealRunThatReachesTheTimeoutIsATimeLimitRow) {
  const fs::path d = fresh_dir("timeout");
  const std::string m = (d / "t.toml").string();
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\nexecute = false\n";
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  // A coarse grid (18 intervals: the validation is quick even under the sanitizers) and a budget of 1 ms: the
  // solver stops at its first check, the hard kill would come 10 s later.
  const int rc = tb::cli::run_suite(
      {"--matrix", m, "--out", (d / "out").string(), "--timeout", "0.001", "--delta", "0.125"});
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(rc, 0) << err;
  const tb::CsvTable runs = read_csv((d / "out" / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 2u);  // its NLP's row and the overall row: the run was recorded, not killed
  EXPECT_EQ(runs.rows[0][runs.column("nlp")], "(26)");
  EXPECT_EQ(runs.rows[0][runs.column("status")], "time_limit");
  EXPECT_EQ(runs.rows[1][runs.column("status")], "time_limit");
  EXPECT_EQ(runs.rows[1][runs.column("nlp")], "all");
  EXPECT_EQ(runs.rows[1][runs.column("approach")], "2");
  EXPECT_EQ(runs.rows[1][runs.column("goal_m")], "13");
  EXPECT_EQ(runs.rows[1][runs.column("success")], "0");
  EXPECT_EQ(runs.rows[1][runs.column("scenario")], "paper-a2@delta=0.125");
  EXPECT_FALSE(read_csv((d / "out" / "history.csv").string()).rows.empty());  // the iterations it made
  EXPECT_TRUE(fs::exists(d / "out" / "runs" / "paper-a2+delta0.125_ipopt_rk4_exact_default_cold_r1" / "trajectory.csv"));
  EXPECT_NE(err.find("[1/1] paper-a2+delta0.125_ipopt_rk4_exact_default_cold_r1"), std::string::npos) << err;
  // The progress line labels the solver's status apart from the verdict.
  EXPECT_NE(err.find(" solver time_limit "), std::string::npos) << err;
  EXPECT_NE(err.find(" verdict NOT SOLVED "), std::string::npos) << err;
  // ... and the set-up, the solve (wall and CPU) and the checks apart from the process's lifetime.
  for (const char* label : {" setup ", " solve ", " s (cpu ", " checks ", " process "})
    EXPECT_NE(err.find(label), std::string::npos) << label << " in " << err;
  EXPECT_NE(out.find("0 timeouts"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(d / "out" / "meta.json"));

  // --resume on the finished folder runs nothing; without it the folder is refused.
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite({"--matrix", m, "--out", (d / "out").string()}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--resume"), std::string::npos);
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(tb::cli::run_suite(
                {"--matrix", m, "--out", (d / "out").string(), "--timeout", "0.001", "--delta", "0.125", "--resume"}),
            0);
  testing::internal::GetCapturedStderr();
  EXPECT_NE(testing::internal::GetCapturedStdout().find("0 runs"), std::string::npos);
  EXPECT_EQ(read_csv((d / "out" / "runs.csv").string()).rows.size(), 2u);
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
                                         "0.001", "--delta", "0.125", "--out", csv});
  testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 1);  // no goal was reached: running out of time before the first reached goal ends the search
  const tb::CsvTable t = read_csv(csv);
  ASSERT_EQ(t.rows.size(), 1u);  // cold only: no previous solution to warm-start from
  EXPECT_EQ(t.rows[0][t.column("status")], "time_limit");  // the solver's own limit, recorded
  EXPECT_EQ(t.rows[0][t.column("goal")], "12");
  EXPECT_EQ(t.rows[0][t.column("warm_start")], "cold");
  EXPECT_EQ(t.rows[0][t.column("first_goal_m")], "12");  // the search's first goal, not a kind of start
  EXPECT_NE(out.find("largest goal reached cold none"), std::string::npos) << out;
  EXPECT_NE(out.find("search ended at goal 12 m: its cold solve timed out before any goal was reached"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(fs::temp_directory_path() / ("throwbench-max-range-" + std::to_string(::getpid()))));
  fs::remove_all(d);
}

TEST(MaxRangeCli, EachSolvesCostIsInItsRow) {
  // the sqp backend on a coarse paper-a2 (delta 0.25 s: 4 + 5 intervals), goals 11.4 and 11.5 m: 11.5 is solved
  // cold and warm from 11.4's solution, and the warm solve takes fewer QP iterations
  const fs::path d = fresh_dir("mr-cost");
  const std::string csv = (d / "mr.csv").string();
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  tb::cli::run_max_range({"--scenario", "paper-a2", "--backend", "sqp", "--start", "11.4", "--stop", "11.5", "--step",
                          "0.1", "--delta", "0.25", "--out", csv});
  testing::internal::GetCapturedStderr();
  testing::internal::GetCapturedStdout();
  const tb::CsvTable t = read_csv(csv);
  ASSERT_EQ(t.rows.size(), 3u);  // 11.4 cold, 11.5 cold and warm
  long cold_qp = -1, warm_qp = -1;
  for (const auto& row : t.rows) {
    EXPECT_EQ(row[t.column("nlp_solved")], "1");
    EXPECT_GT(std::stod(row[t.column("cpu_s")]), 0.0);
    EXPECT_GT(std::stol(row[t.column("qp_iterations")]), 0);
    if (row[t.column("goal")] != "11.5") continue;
    (row[t.column("warm_start")] == "warm" ? warm_qp : cold_qp) = std::stol(row[t.column("qp_iterations")]);
  }
  ASSERT_GT(cold_qp, 0);
  ASSERT_GT(warm_qp, 0);
  EXPECT_LT(warm_qp, cold_qp);
  fs::remove_all(d);
}

// The discretization flags of solve, suite and max-range: one-line errors naming the option, and the values
// reach the NLP (a coarse paper-a2, delta 0.125: 8 + 10 intervals).
int quiet(int (*cmd)(const std::vector<std::string>&), const std::vector<std::string>& args, std::string& err) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = cmd(args);
  (void)testing::internal::GetCapturedStdout();
  err = testing::internal::GetCapturedStderr();
  return rc;
}

nlohmann::json summary_of(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

TEST(DiscretizationCli, BadValuesAreRefusedNamingTheOption) {
  using tb::cli::run_max_range;
  using tb::cli::run_solve;
  using tb::cli::run_suite;
  std::string err;
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2", "--delta", "0.03"}, err), 2);
  EXPECT_EQ(err, "throwbench solve: --delta: 0.03 does not divide T_t = 1 (within 1e-9 s)\n");
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2", "--delta", "0"}, err), 2);
  EXPECT_EQ(err, "throwbench solve: --delta: must be > 0 (got 0)\n");
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2", "--rk4-substeps", "0"}, err), 2);
  EXPECT_EQ(err, "throwbench solve: --rk4-substeps: must be an integer in [1, 1e6] (got 0)\n");
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2", "--rtol", "-1e-8"}, err), 2);
  EXPECT_EQ(err, "throwbench solve: --rtol: must be > 0 (got -1e-08)\n");
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2", "--atol", "tight"}, err), 2);
  EXPECT_NE(err.find("--atol"), std::string::npos) << err;
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2", "--constraints-at-interval-end", "yes"}, err), 2);
  EXPECT_NE(err.find("--constraints-at-interval-end"), std::string::npos) << err;
  EXPECT_EQ(quiet(run_solve, {"--scenario", "paper-a2-torque70-nobalance", "--constraints-at-interval-end", "on"}, err),
            2);
  EXPECT_NE(err.find("--constraints-at-interval-end: on needs a scenario with balance = true"), std::string::npos)
      << err;
  EXPECT_EQ(quiet(run_max_range, {"--scenario", "paper-a2", "--delta", "0.3"}, err), 2);
  EXPECT_EQ(err, "throwbench max-range: --delta: 0.3 does not divide T_t = 1 (within 1e-9 s)\n");
  EXPECT_EQ(quiet(run_max_range, {"--scenario", "paper-a2", "--rtol", "0"}, err), 2);
  EXPECT_EQ(err, "throwbench max-range: --rtol: must be > 0 (got 0)\n");
  const fs::path d = fresh_dir("disc");
  EXPECT_EQ(quiet(run_suite, {"--matrix", "quick", "--out", (d / "out").string(), "--rk4-substeps", "1.5"}, err), 2);
  EXPECT_EQ(err, "throwbench suite: --rk4-substeps: each value must be an integer >= 1 (got 1.5)\n");
  EXPECT_EQ(quiet(run_suite, {"--matrix", "quick", "--out", (d / "out").string(), "--delta", "0.03"}, err), 2);
  EXPECT_EQ(err, "throwbench suite: --delta: paper-a2: 0.03 does not divide T_t = 1 (within 1e-9 s)\n");
  EXPECT_FALSE(fs::exists(d / "out" / "runs.csv"));
  fs::remove_all(d);
}

TEST(DiscretizationCli, ValuesReachTheNlp) {
  const fs::path d = fresh_dir("disc_run");
  std::string err;
  auto solve = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args{"--scenario", "paper-a2", "--goal", "11.5", "--delta", "0.125", "--backend", "sqp",
                                  "--out", (d / name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    // Exit 3: solved, but at delta = 0.125 one RK4 step per interval is far from the exact flow, so the plan is
    // not consistent (README "Verdicts").
    EXPECT_EQ(quiet(tb::cli::run_solve, args, err), 3) << name << ": " << err;
    EXPECT_EQ(summary_of(d / name)["nlp_solved"], true) << name;
    EXPECT_EQ(summary_of(d / name)["plan_consistent"], false) << name;
    return summary_of(d / name)["nlps"][0];
  };
  const nlohmann::json plain = solve("plain", {});
  EXPECT_EQ(plain["num_variables"], 9 * 18 + 6);
  EXPECT_EQ(plain["num_constraints"], 18 * 8 + 4);
  const nlohmann::json ends = solve("ends", {"--constraints-at-interval-end", "on"});
  EXPECT_EQ(ends["num_variables"], 9 * 18 + 6);
  EXPECT_EQ(ends["num_constraints"], 18 * 10 + 4);
  // Two RK4 substeps change the flow, so the defects and the optimum (a real effect, not a label).
  const nlohmann::json m2 = solve("m2", {"--rk4-substeps", "2", "--rtol", "1e-9"});
  // The run record says which discretization was used.
  const nlohmann::json disc = summary_of(d / "m2")["discretization"];
  EXPECT_EQ(disc["delta"], 0.125);
  EXPECT_EQ(disc["N_t"], 8);
  EXPECT_EQ(disc["N_s"], 10);
  EXPECT_EQ(disc["rk4_substeps"], 2);
  EXPECT_EQ(disc["rtol"], 1e-9);
  EXPECT_EQ(disc["atol"], 1e-10);
  EXPECT_EQ(disc["constraints_at_interval_end"], false);
  EXPECT_EQ(summary_of(d / "ends")["discretization"]["constraints_at_interval_end"], true);
  const double f1 = plain["objective"].get<double>(), f2 = m2["objective"].get<double>();
  EXPECT_GT(std::abs(f2 - f1), 1e-6 * f1);
  fs::remove_all(d);
}

// --constraints-at-subpoints: refused outside [0, 64] naming the flag; a value reaches the NLP and the record.
TEST(DiscretizationCliSubpoints, FlagReachesTheNlp) {
  std::string err;
  EXPECT_EQ(quiet(tb::cli::run_solve, {"--scenario", "paper-a2", "--constraints-at-subpoints", "-1"}, err), 2);
  EXPECT_EQ(err, "throwbench solve: --constraints-at-subpoints: must be an integer in [0, 64] (got -1)\n");
  EXPECT_EQ(quiet(tb::cli::run_solve, {"--scenario", "paper-a2", "--constraints-at-subpoints", "1.5"}, err), 2);
  EXPECT_NE(err.find("--constraints-at-subpoints"), std::string::npos) << err;
  const fs::path d = fresh_dir("disc_sub");
  const int rc = quiet(tb::cli::run_solve,
                       {"--scenario", "paper-a2", "--goal", "11.5", "--delta", "0.125", "--backend", "sqp",
                        "--execute", "off", "--constraints-at-subpoints", "1", "--out", (d / "sub").string()},
                       err);
  // Solved, but on this coarse grid the exact flow from a knot misses its defect: plan not consistent, 3.
  EXPECT_EQ(rc, 3) << err;
  const nlohmann::json s = summary_of(d / "sub");
  // 18 intervals: 6 defect + 2 balance rows, and one sub-point with 3 velocity + 2 balance rows each
  EXPECT_EQ(s["nlps"][0]["num_constraints"], 18 * (8 + 5) + 4);
  EXPECT_EQ(s["discretization"]["constraints_at_subpoints"], 1);
  fs::remove_all(d);
}

// --refine LEVELS: a coarse plan (delta 0.125, one RK4 step: not consistent) solved again with doubled
// substeps, warm started, until consistent or LEVELS levels; the levels tried are in the record.
TEST(RefineCli, DoublesTheSubstepsAndRecordsTheLevels) {
  std::string err;
  EXPECT_EQ(quiet(tb::cli::run_solve, {"--scenario", "paper-a2", "--refine", "0"}, err), 2);
  EXPECT_NE(err.find("--refine"), std::string::npos) << err;
  EXPECT_EQ(quiet(tb::cli::run_solve, {"--scenario", "paper-a2", "--integrator", "cvodes", "--refine", "2"}, err), 2);
  EXPECT_NE(err.find("throwbench solve: --refine: doubles rk4_substeps, so needs --integrator rk4"), std::string::npos) << err;
  const fs::path d = fresh_dir("refine");
  const int rc = quiet(tb::cli::run_solve,
                       {"--scenario", "paper-a2", "--goal", "11.5", "--delta", "0.125", "--backend", "sqp", "--execute",
                        "off", "--refine", "3", "--out", (d / "r").string()},
                       err);
  const nlohmann::json s = summary_of(d / "r");
  const nlohmann::json levels = s["discretization"]["refine_levels"];
  ASSERT_TRUE(levels.is_array()) << s.dump();
  ASSERT_GE(levels.size(), 2u);  // level 1 is not consistent at this delta (DiscretizationCli.ValuesReachTheNlp)
  ASSERT_LE(levels.size(), 3u);
  for (std::size_t i = 0; i < levels.size(); ++i) EXPECT_EQ(levels[i], 1 << i);
  EXPECT_EQ(s["discretization"]["rk4_substeps"], levels.back());
  // It stops at the first consistent level, or at the last one.
  if (levels.size() < 3u) {
    EXPECT_EQ(s["plan_consistent"], true);
  }
  EXPECT_EQ(rc, s["plan_consistent"] == true ? 0 : 3);
  fs::remove_all(d);
}

TEST(ExecuteCli, OffLeavesTheVerdictUnmeasuredAndBadValuesAreRefused) {
  const fs::path d = fresh_dir("exec");
  std::string err;
  // Coarse, so solved but not consistent (exit 3); --execute off: no MuJoCo run, executable null.
  EXPECT_EQ(quiet(tb::cli::run_solve,
                  {"--scenario", "paper-a2", "--goal", "11.5", "--delta", "0.125", "--backend", "sqp", "--execute",
                   "off", "--out", (d / "off").string()},
                  err),
            3)
      << err;
  const nlohmann::json off = summary_of(d / "off");
  EXPECT_TRUE(off["executable"].is_null());
  EXPECT_FALSE(off.contains("execution"));
  EXPECT_EQ(quiet(tb::cli::run_solve, {"--scenario", "paper-a2", "--execute", "maybe"}, err), 2);
  EXPECT_NE(err.find("--execute"), std::string::npos) << err;
  // A matrix's execute key must be a boolean, named with its file.
  const std::string m = (d / "bad.toml").string();
  std::ofstream(m) << "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\nexecute = \"yes\"\n";
  EXPECT_EQ(quiet(tb::cli::run_suite, {"--matrix", m, "--out", (d / "out").string()}, err), 2);
  EXPECT_NE(err.find("bad.toml: execute"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "out" / "runs.csv"));
  fs::remove_all(d);
}

}  // namespace test_suite_cli
