// Suites beyond one process (bench/lib/run_cost.hpp, suite_runner.hpp's shards and jobs, suite_merge.hpp,
// cpu_pin.hpp, bench/cli/shard_args.hpp), with stand-in runs: the cost-balanced partition, shards and --jobs 2
// giving a single run's rows, and merge's refusals.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "bench/cli/shard_args.hpp"
#include "bench/lib/cpu_pin.hpp"
#include "bench/lib/run_cost.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_merge.hpp"
#include "bench/lib/suite_pipeline.hpp"
#include "bench/lib/suite_runner.hpp"
#include "tests/bench/stand_in_run.hpp"

namespace tb::suite {
namespace test_shard {
namespace fs = std::filesystem;
using Json = nlohmann::json;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_shard_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A stand-in run: one NLP "(26)" whose objective depends on backend and goal, so that objective_gap has
// something to compare across shards.
RunRecord fake_run(const RunSpec& run) {
  const double f = (run.backend == "ipopt" ? 100.0 : run.backend == "sqp" ? 100.5 : 101.0) + run.goal.value_or(13);
  NlpRecord n = stand_in_run::solved_nlp();
  n.num_variables = 816;
  n.figures = SolveFigures{12, f, 1e-9, 1e-9, 0.25, 0.24, 0.1, 0.05, 13, 13, 14, 13, 12, 1000, 500};
  n.verified = VerifiedFigures{2e-9, 0.0, 3e-8, 0.0, ""};
  RunRecord r = stand_in_run::record_of(run, n);
  sum_over_nlps(r);
  r.motion_cost = f;
  return r;
}

ScenarioInfo fake_describe(const RunSpec&) {
  ScenarioInfo i{2, 13.0};
  i.intervals = 90;
  return i;
}

// 2 backends x 2 goals = 4 runs, slsqp the costly one.
Matrix four_runs() {
  return parse_matrix("name = \"four\"\nscenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"slsqp\"]\n"
                      "goals = [12.5, 13.5]\ntimeout_s = 30\n",
                      "four.toml");
}

SuiteOptions options(const fs::path& out) {
  SuiteOptions o;
  o.out_dir = out.string();
  o.progress = false;
  return o;
}

SuiteTotals run(const Matrix& m, const SuiteOptions& o) {
  return run_suite_matrix(m, o, [](const RunSpec& r, const Matrix&, const std::string&) { return fake_run(r); },
                          fake_describe);
}

// runs.csv's rows without the columns of where they ran, sorted: what two ways of running must agree on.
std::vector<std::vector<std::string>> placeless_rows(const fs::path& dir) {
  CsvTable t = read_csv((dir / "runs.csv").string());
  const int h = t.column("host"), c = t.column("pinned_cpu");
  for (auto& r : t.rows) r[h].clear(), r[c].clear();
  std::sort(t.rows.begin(), t.rows.end());
  return t.rows;
}

Json meta_of(const fs::path& dir) {
  std::ifstream in(dir / "meta.json");
  Json j;
  in >> j;
  return j;
}

void write_meta(const fs::path& dir, const Json& j) { std::ofstream(dir / "meta.json") << j.dump(2); }

std::string merge_error(const MergeOptions& o) {
  try {
    merge_folders(o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ShardPartition, DeterministicBalancedAndComplete) {
  // One run of 100, six of 10, three of 1: longest first onto the lightest shard.
  const std::vector<double> costs = {1, 10, 100, 10, 1, 10, 10, 1, 10, 10};
  const std::vector<int> shard = partition_by_cost(costs, 3);
  EXPECT_EQ(shard, partition_by_cost(costs, 3));  // the same answer every time
  double load[3] = {0, 0, 0};
  for (size_t i = 0; i < costs.size(); ++i) load[shard[i]] += costs[i];
  EXPECT_EQ(shard[2], 0);        // the 100 alone on shard 0
  EXPECT_DOUBLE_EQ(load[0], 100);
  EXPECT_DOUBLE_EQ(load[1], 32);  // 10 + 10 + 10 + 1 + 1: the ones fill the lighter shards, ties to the first
  EXPECT_DOUBLE_EQ(load[2], 31);
  EXPECT_EQ(partition_by_cost({5, 5}, 4), (std::vector<int>{0, 1}));  // more shards than runs: some are empty
  EXPECT_THROW(partition_by_cost(costs, 0), std::invalid_argument);
}

TEST(ShardPartition, ExpectedCostOrdersBackendsAndSizes) {
  RunSpec r;
  r.integrator = "rk4";
  r.hessian = "exact";
  r.tol = TolTier{"default", 1e-6};
  RunSpec sqp = r, slsqp = r, ipopt = r;
  sqp.backend = "sqp";
  slsqp.backend = "slsqp";
  ipopt.backend = "ipopt";
  const RunSize paper{2, 90, 1, 0}, coarse{2, 45, 1, 0};
  // SLSQP at the paper's size ~ 100 SQP runs (60 s and 0.1 s of solves, 0.5 s of the process each); at half
  // the size an eighth of its solves (dense, n^3).
  EXPECT_NEAR(expected_cost(slsqp, paper) / expected_cost(sqp, paper), 60.5 / 0.6, 1e-9);
  EXPECT_NEAR(expected_cost(slsqp, coarse) - 0.5, (expected_cost(slsqp, paper) - 0.5) / 8, 1e-12);
  EXPECT_GT(expected_cost(ipopt, paper), expected_cost(sqp, paper));
  RunSpec cv = ipopt;
  cv.integrator = "cvodes";
  EXPECT_NEAR(expected_cost(cv, paper) - 0.5, 20 * (expected_cost(ipopt, paper) - 0.5), 1e-12);  // sensitivities
}

TEST(ShardPartition, TheQuickMatrixInThreeShards) {
  // The shipped quick matrix as every shard plans it: its one SLSQP run (45 intervals, the costliest) alone
  // on shard 0, the twelve sparse runs split between shards 1 and 2, each run in exactly one shard.
  const Matrix quick = load_matrix("quick");
  const std::vector<PlannedRun> all = plan_suite(quick, 0, describe_scenario);
  ASSERT_EQ(all.size(), 13u);
  std::multiset<std::string> ids;
  for (int k = 0; k < 3; ++k) {
    const std::vector<PlannedRun> mine = shard_of(all, k, 3);
    for (const PlannedRun& p : mine) ids.insert(p.run.run_id);
    if (k == 0) {
      ASSERT_EQ(mine.size(), 1u);
      EXPECT_EQ(mine[0].run.run_id, "paper-a2+delta0.05_slsqp_rk4_qn_default_cold_r1");
      EXPECT_NEAR(mine[0].cost, 60.0 / 8 + 0.5, 1e-12);  // n^3 at half the paper's intervals
    } else {
      EXPECT_EQ(mine.size(), 6u) << k;
    }
  }
  EXPECT_EQ(ids.size(), 13u);
  for (const PlannedRun& p : all) EXPECT_EQ(ids.count(p.run.run_id), 1u) << p.run.run_id;
  // Capped at the run's time limit.
  Matrix tight = quick;
  tight.timeout_s = 2;
  for (const PlannedRun& p : plan_suite(tight, 0, describe_scenario)) EXPECT_LE(p.cost, 2.5) << p.run.run_id;
}

// One single-machine folder and its three shards, run once for the tests below (every run is a forked
// child, the costly part of these tests under the sanitizers): the two slsqp runs on shards 0 and 1, the two
// ipopt runs on shard 2.
class ShardFolders : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fresh_dir("folders");
    ASSERT_EQ(run(four_runs(), options(dir_ / "single")).ran, 4);
    for (int k = 0; k < 3; ++k) {
      shards_[k] = options(dir_ / ("shard-" + std::to_string(k)));
      shards_[k].shard_index = k;
      shards_[k].shard_count = 3;
      ASSERT_EQ(run(four_runs(), shards_[k]).ran, k < 2 ? 1 : 2);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::vector<std::string> folders() {
    return {shards_[0].out_dir, shards_[1].out_dir, shards_[2].out_dir};
  }
  static MergeOptions merge_into(const std::string& name, std::vector<std::string> from) {
    MergeOptions mo;
    mo.out_dir = (dir_ / name).string();
    mo.folders = std::move(from);
    return mo;
  }
  static fs::path dir_;
  static SuiteOptions shards_[3];
};
fs::path ShardFolders::dir_;
SuiteOptions ShardFolders::shards_[3];

TEST_F(ShardFolders, ThreeShardsMergeIntoTheSingleMachinesRows) {
  std::set<std::string> seen;
  for (int k = 0; k < 3; ++k) {
    const Json meta = meta_of(shards_[k].out_dir);
    EXPECT_EQ(meta["shard"]["index"], k);
    EXPECT_EQ(meta["matrix_run_ids"].size(), 4u);
    int slsqp = 0;
    for (const auto& id : meta["run_ids"]) {
      EXPECT_TRUE(seen.insert(id.get<std::string>()).second) << id;
      slsqp += id.get<std::string>().find("_slsqp_") != std::string::npos;
    }
    EXPECT_EQ(slsqp, k < 2 ? 1 : 0) << "shard " << k;  // the costly runs first, one per shard
  }
  EXPECT_EQ(seen.size(), 4u);
  const MergeTotals t = merge_folders(merge_into("merged", folders()));
  EXPECT_EQ(t.runs, 4);
  EXPECT_TRUE(t.missing.empty());
  // Every row, objective_gap included (recomputed over all shards), as the single machine wrote it.
  EXPECT_EQ(placeless_rows(dir_ / "merged"), placeless_rows(dir_ / "single"));
  const CsvTable merged = read_csv((dir_ / "merged" / "runs.csv").string());
  int gaps = 0;
  for (const auto& r : merged.rows) gaps += read_number(r[merged.column("objective_gap")]) > 0;
  EXPECT_EQ(gaps, 4);  // slsqp's (26) and overall rows at 2 goals, above ipopt's, which is on another shard
  const Json meta = meta_of(dir_ / "merged");
  EXPECT_EQ(meta["merge"]["manifests"].size(), 3u);
  EXPECT_EQ(meta["run_ids"].size(), 4u);
  EXPECT_TRUE(fs::exists(dir_ / "merged" / "runs" / "paper-a2+g13.5_slsqp_rk4_qn_default_cold_r1" / "result.json"));
  // A merge into its own earlier output replaces it; a suite's own folder is never overwritten.
  EXPECT_EQ(merge_folders(merge_into("merged", folders())).runs, 4);
  EXPECT_NE(merge_error(merge_into("single", folders())).find("holds the results of a suite"), std::string::npos);
  EXPECT_NE(merge_error(merge_into("shard-0", folders())).find("is one of the folders"), std::string::npos);
}

TEST_F(ShardFolders, TwoJobsGiveTheRowsOfOne) {
  SuiteOptions o = options(dir_ / "two");
  o.jobs = 2;  // not pinned: this test must not depend on the machine's CPUs
  ASSERT_EQ(run(four_runs(), o).ran, 4);
  EXPECT_EQ(placeless_rows(dir_ / "two"), placeless_rows(dir_ / "single"));
  EXPECT_EQ(meta_of(dir_ / "two")["placement"]["jobs"], 2);
}

TEST_F(ShardFolders, MergeRefusesOtherMatricesCommitsDuplicatesAndMissingRuns) {
  // Shard 2 never ran: its runs are named; --allow-missing merges the rest and records them.
  MergeOptions mo = merge_into("partial", {shards_[0].out_dir, shards_[1].out_dir});
  const std::string missing = merge_error(mo);
  EXPECT_NE(missing.find("2 of 4 runs of the matrix have no row"), std::string::npos) << missing;
  const Json meta2 = meta_of(shards_[2].out_dir);
  for (const auto& id : meta2["run_ids"]) EXPECT_NE(missing.find(id.get<std::string>()), std::string::npos) << id;
  mo.allow_missing = true;
  const MergeTotals t = merge_folders(mo);
  EXPECT_EQ(t.missing.size(), 2u);
  EXPECT_EQ(meta_of(dir_ / "partial")["merge"]["missing_run_ids"].size(), 2u);

  const fs::path copy = dir_ / "copy-of-0";  // shard 0 twice
  fs::copy(shards_[0].out_dir, copy, fs::copy_options::recursive);
  std::vector<std::string> f = folders();
  f.push_back(copy.string());
  const std::string dup = merge_error(merge_into("dup", f));
  EXPECT_NE(dup.find("1 runs are in two folders"), std::string::npos) << dup;
  EXPECT_NE(dup.find(meta_of(copy)["run_ids"][0].get<std::string>()), std::string::npos) << dup;

  Json meta = meta_of(copy);
  meta["git"]["commit"] = "0123456789abcdef";
  write_meta(copy, meta);
  const std::string commit = merge_error(merge_into("other", {shards_[1].out_dir, copy.string()}));
  EXPECT_NE(commit.find("from commit 0123456789abcdef"), std::string::npos) << commit;
  meta["matrix"]["name"] = "other";
  write_meta(copy, meta);
  const std::string matrix = merge_error(merge_into("other", {shards_[1].out_dir, copy.string()}));
  EXPECT_NE(matrix.find("ran matrix 'other'"), std::string::npos) << matrix;
  fs::remove_all(copy);
}

TEST_F(ShardFolders, AShardCutOffMidWayIsNamedByMergeAndItsResumeCompletesIt) {
  // Shard 2 as a kill leaves it: its last run's overall row not written (cut off mid-run).
  SuiteOptions cut = shards_[2];
  cut.out_dir = (dir_ / "cut-2").string();
  fs::copy(shards_[2].out_dir, cut.out_dir, fs::copy_options::recursive);
  const fs::path runs = fs::path(cut.out_dir) / "runs.csv";
  CsvTable t = read_csv(runs.string());
  const std::string lost = t.rows.back()[t.column("run_id")];
  ASSERT_EQ(t.rows.back()[t.column("nlp")], "all");
  t.rows.pop_back();
  write_csv_atomic(runs.string(), t);
  const MergeOptions mo = merge_into("after-cut", {shards_[0].out_dir, shards_[1].out_dir, cut.out_dir});
  const std::string e = merge_error(mo);
  EXPECT_NE(e.find("1 of 4 runs of the matrix have no row"), std::string::npos) << e;
  EXPECT_NE(e.find(lost), std::string::npos) << e;
  // Re-running the array task resumes its folder: only the lost run runs again.
  cut.resume = true;
  const SuiteTotals again = run(four_runs(), cut);
  EXPECT_EQ(again.ran, 1);
  EXPECT_EQ(again.skipped, 1);
  EXPECT_EQ(merge_folders(mo).runs, 4);
  EXPECT_EQ(placeless_rows(dir_ / "after-cut"), placeless_rows(dir_ / "single"));
  // The same folder resumed as another shard of another count is refused, not mixed.
  SuiteOptions other = cut;
  other.shard_count = 4;
  EXPECT_THROW(run(four_runs(), other), std::invalid_argument);
}

TEST(ShardPin, TheRunsProcessIsPinnedAndItsRowAndMetaSaySo) {
  const fs::path d = fresh_dir("pin");
  const std::vector<int> allowed = allowed_cpus();
  ASSERT_FALSE(allowed.empty());
  const int cpu = allowed.back();
  SuiteOptions o = options(d / "out");
  o.cpus = {cpu};
  const Matrix one = parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"sqp\"]\ntimeout_s = 30\n", "one.toml");
  // The run writes the CPUs it may use, as the kernel says in the child.
  const SuiteTotals t = run_suite_matrix(
      one, o,
      [](const RunSpec& r, const Matrix&, const std::string& dir) {
        std::ofstream(dir + "/cpus.txt") << cpu_list_text(allowed_cpus());
        return fake_run(r);
      },
      fake_describe);
  ASSERT_EQ(t.ran, 1);
  std::ifstream in(d / "out" / "runs" / "paper-a2_sqp_rk4_exact_default_cold_r1" / "cpus.txt");
  std::string seen;
  std::getline(in, seen);
  EXPECT_EQ(seen, std::to_string(cpu));
  const CsvTable rows = read_csv((d / "out" / "runs.csv").string());
  for (const auto& r : rows.rows) EXPECT_EQ(r[rows.column("pinned_cpu")], std::to_string(cpu));
  const Json meta = meta_of(d / "out");
  EXPECT_EQ(meta["placement"]["pinned_cpus"][0]["cpu"], cpu);
  fs::remove_all(d);
}

TEST(ShardArgs, ShardJobsAndPinAreCheckedNamingTheOption) {
  EXPECT_EQ(cli::parse_shard("2/3", "--shard").index, 2);
  EXPECT_EQ(cli::parse_shard("2/3", "--shard").count, 3);
  for (const char* bad : {"3/3", "1", "a/3", "1/0", "-1/2", "1/2/3"})
    EXPECT_THROW(cli::parse_shard(bad, "--shard"), std::invalid_argument) << bad;
  ::setenv("SLURM_ARRAY_TASK_ID", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "3", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "2", 1);
  EXPECT_EQ(cli::parse_shard("slurm", "--shard").index, 1);
  ::setenv("SLURM_ARRAY_TASK_ID", "5", 1);
  EXPECT_THROW(cli::parse_shard("slurm", "--shard"), std::invalid_argument);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  try {
    cli::parse_shard("slurm", "--shard");
    ADD_FAILURE() << "outside an array";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  }
  EXPECT_EQ(cli::shard_folder_name({1, 3}), "shard-1-of-3");

  const std::vector<int> allowed = allowed_cpus();
  ASSERT_FALSE(allowed.empty());
  EXPECT_EQ(parse_cpu_list(std::to_string(allowed[0]), "--pin"), std::vector<int>{allowed[0]});
  EXPECT_EQ(cpu_list_text({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
  for (const char* bad : {"", "x", "1,,2", "3-1", "0,0", "99999"})
    EXPECT_THROW(parse_cpu_list(bad, "--pin"), std::invalid_argument) << bad;
  EXPECT_THROW(cli::job_cpus("", static_cast<int>(allowed.size()) + 1), std::invalid_argument);
  EXPECT_THROW(cli::job_cpus(std::to_string(allowed[0]), 2), std::invalid_argument);  // one CPU per job
  EXPECT_TRUE(cli::job_cpus("", 1).empty());  // --jobs 1 without --pin: not pinned, as before
  const Json d = cpu_description(allowed[0]);
  EXPECT_EQ(d["cpu"], allowed[0]);
}

}  // namespace test_shard
}  // namespace tb::suite
