// Backend options as data in the suite: a matrix's [options.<backend>] tables and --option, checked by the
// backends before anything runs, carried by every run of the backend, recorded in runs.csv's `options`, in
// meta.json (run_settings and backends) and holding --resume to the same options.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_meta.hpp"
#include "bench/lib/suite_pipeline.hpp"
#include "bench/lib/suite_runner.hpp"
#include "tests/bench/stand_in_run.hpp"

namespace tb::suite {
namespace test_options_matrix {
namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kBase = "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"sqp\"]\ntimeout_s = 30\n";

std::string error_of(const std::string& text) {
  try {
    (void)parse_matrix(text, "m.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MatrixOptions, TablesPerBackendReachEveryRunOfIt) {
  const Matrix m = parse_matrix(kBase +
                                    "[options.ipopt]\nmu_strategy = \"monotone\"\nbound_push = 1e-1\nacceptable_iter = 5\n"
                                    "[options.sqp]\nsecond_order_correction = false\n",
                                "m.toml");
  ASSERT_EQ(m.options.size(), 2u);
  EXPECT_EQ(options_text(m.options.at("ipopt")), "acceptable_iter=5;bound_push=0.1;mu_strategy=monotone");
  const std::vector<RunSpec> runs = expand_runs(m);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(options_text(runs[0].options), "acceptable_iter=5;bound_push=0.1;mu_strategy=monotone");
  EXPECT_EQ(options_text(runs[1].options), "second_order_correction=false");
  EXPECT_EQ(options_text(config_for(runs[1], m).solver.backend), "second_order_correction=false");
}

TEST(MatrixOptions, RefusedByName) {
  EXPECT_EQ(error_of(kBase + "[options.ipopt]\nno_such = 1\n"),
            "m.toml: options.ipopt.no_such: unknown Ipopt option (Ipopt 3.11.9)");
  EXPECT_EQ(error_of(kBase + "[options.sqp]\nbacktrack = 2\n"),
            "m.toml: options.sqp.backtrack: must be a number in [0.01, 0.99] (got '2')");
  EXPECT_EQ(error_of(kBase + "[options.slsqp]\nftol = 0\n"),
            "m.toml: options.slsqp: not one of the matrix's backends (ipopt, sqp)");
  EXPECT_EQ(error_of(kBase + "[options.ipopt]\ntol = 1e-8\n").rfind("m.toml: options.ipopt.tol: set by", 0), 0u);
  EXPECT_EQ(error_of(kBase + "[options]\nipopt = 1\n"), "m.toml: options.ipopt: must be a table of option = value");
  EXPECT_EQ(error_of(kBase + "[options.sqp]\nbacktrack = [0.5]\n"),
            "m.toml: options.sqp.backtrack: must be a string, number or boolean");
}

TEST(MatrixOptions, CommandLineOptionsOverTheMatrixs) {
  Matrix m = parse_matrix(kBase + "[options.sqp]\nbacktrack = 0.25\nsteering = false\n", "m.toml");
  OptionsByBackend given;
  add_option_assignment(given, "sqp.backtrack=0.75", "--option");
  add_option_assignment(given, "ipopt.mu_strategy=monotone", "--option");
  set_backend_options(m, given, "--option");
  EXPECT_EQ(options_text(m.options.at("sqp")), "backtrack=0.75;steering=false");
  EXPECT_EQ(options_text(m.options.at("ipopt")), "mu_strategy=monotone");

  auto refusal = [&](const std::string& text) -> std::string {
    try {
      Matrix copy = m;
      OptionsByBackend g;
      add_option_assignment(g, text, "--option");
      set_backend_options(copy, g, "--option");
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(refusal("sqp.backtrack"), "--option: expected backend.key=value (got 'sqp.backtrack')");
  EXPECT_EQ(refusal("backtrack=1"), "--option: expected backend.key=value (got 'backtrack=1')");
  EXPECT_EQ(refusal("nosuch.x=1"), "--option nosuch.x: unknown backend 'nosuch' (known: ipopt, slsqp, sqp)");
  EXPECT_EQ(refusal("slsqp.ftol=0"), "--option slsqp.ftol: the matrix has no backend slsqp (its backends: ipopt, sqp)");
  EXPECT_EQ(refusal("sqp.qp_tol=1"), "--option sqp.qp_tol: must be a number in [1e-16, 1e-04] (got '1')");
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_options_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A stand-in run: one NLP, solved.
RunRecord stand_in(const RunSpec& run) {
  NlpRecord n = stand_in_run::solved_nlp();
  n.figures.objective = 100;
  RunRecord r = stand_in_run::record_of(run, n);
  sum_over_nlps(r);
  return r;
}

TEST(MatrixOptions, RecordedInRunsCsvAndMetaAndHeldByResume) {
  const fs::path out = fresh_dir("resume");
  const Matrix m = parse_matrix(kBase + "[options.sqp]\nbacktrack = 0.25\n", "m.toml");
  SuiteOptions o;
  o.out_dir = out.string();
  o.progress = false;
  auto fn = [](const RunSpec& r, const Matrix&, const std::string&) { return stand_in(r); };
  auto describe = [](const RunSpec&) { return ScenarioInfo{2, 13.0}; };
  run_suite_matrix(m, o, fn, describe);

  const CsvTable runs = read_csv((out / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 4u);
  EXPECT_EQ(runs.rows[1][runs.column("backend")], "ipopt");
  EXPECT_EQ(runs.rows[1][runs.column("options")], "");
  EXPECT_EQ(runs.rows[3][runs.column("backend")], "sqp");
  EXPECT_EQ(runs.rows[3][runs.column("options")], "backtrack=0.25");

  Json meta;
  std::ifstream(out / "meta.json") >> meta;
  EXPECT_EQ(meta["run_settings"]["backend_options"]["sqp"], "backtrack=0.25");
  EXPECT_EQ(meta["run_settings"]["backend_options"]["ipopt"], "");
  // each scenario's own goal, read from its file (paper-a2.toml: goal = 13.0), for the report
  EXPECT_EQ(meta["scenario_goals"], Json({{"paper-a2", 13.0}})) << meta.dump();
  EXPECT_EQ(meta["history_qp_iterations"], "since_previous_row") << "what history.csv's qp_iterations count";
  // a scenario given by its path is keyed by its stem, as runs.csv's base_scenario names it
  const fs::path by_path = fresh_dir("by_path");
  const std::string file = std::string(THROWBENCH_SOURCE_DIR) + "/problem/scenarios/paper-a0.toml";
  SuiteOptions o2 = o;
  o2.out_dir = by_path.string();
  run_suite_matrix(parse_matrix("scenarios = [\"" + file + "\"]\nbackends = [\"ipopt\"]\ntimeout_s = 30\n", "m.toml"), o2,
                   fn, describe);
  Json meta2;
  std::ifstream(by_path / "meta.json") >> meta2;
  EXPECT_EQ(meta2["scenario_goals"], Json({{"paper-a0", 11.9}})) << meta2.dump();
  const Json& sqp = meta["backends"]["sqp"];
  EXPECT_EQ(sqp["options"], "backtrack=0.25");
  ASSERT_EQ(sqp["non_default"].size(), 1u);
  EXPECT_EQ(sqp["non_default"][0]["option"], "backtrack");
  EXPECT_EQ(sqp["non_default"][0]["default"], "0.5");
  EXPECT_EQ(sqp["hessian"], Json::array({"exact"}));
  EXPECT_EQ(meta["backends"]["ipopt"]["linear_solver"], "MUMPS (Ipopt's linear_solver = mumps)");
  EXPECT_NE(meta["backends"]["ipopt"]["blas"].get<std::string>().find("libblas"), std::string::npos);

  // A resumed suite with other options is other work: refused, naming the setting.
  o.resume = true;
  Matrix other = m;
  OptionsByBackend g;
  add_option_assignment(g, "sqp.backtrack=0.5", "--option");
  set_backend_options(other, g, "--option");
  try {
    run_suite_matrix(other, o, fn, describe);
    ADD_FAILURE() << "a resume with other options ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("backend_options"), std::string::npos) << e.what();
  }
  fs::remove_all(out);
}

}  // namespace test_options_matrix
}  // namespace tb::suite
