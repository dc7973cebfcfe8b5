// The suite's scheduler and files (bench/lib/suite_*.cpp, csv.cpp, run_record.cpp) with stand-in runs: columns of runs.csv,
// --resume, the hard timeout, crashes, objective_gap, malformed matrices.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_pipeline.hpp"
#include "bench/lib/suite_runner.hpp"
#include "tests/bench/stand_in_run.hpp"

namespace tb::suite {
namespace test_suite {
namespace fs = std::filesystem;
using Json = nlohmann::json;

// The documented columns (README "runs.csv"), spelled out here independently of the code.
const std::vector<std::string> kDocumented = {
    "run_id", "scenario", "base_scenario", "variant", "delta_s", "T_t_s", "rk4_substeps", "rtol", "atol",
    "constraints_at_interval_end", "constraints_at_subpoints", "approach", "nlp", "n", "m", "nnz_jac", "nnz_hess",
    "goal_m", "backend", "integrator", "hessian", "tol", "warm_start", "options",
    "repeat", "status", "success", "iterations", "objective", "primal_inf", "dual_inf", "wall_s", "cpu_s",
    "setup_wall_s", "setup_cpu_s", "check_wall_s", "check_cpu_s", "validate_wall_s", "validate_cpu_s", "exec_wall_s",
    "exec_cpu_s",
    "f_evals", "grad_evals", "con_evals", "jac_evals", "hess_evals", "landing_error_m", "min_margin_knots_Nm",
    "min_margin_fine_Nm", "max_bound_violation", "final_qdot_norm", "t_eval_s", "t_linalg_s", "rhs_evals",
    "sens_evals", "objective_gap", "solver_says_success", "nlp_solved", "plan_consistent", "executable",
    "plan_check", "max_defect", "max_rel_bound_violation_interval", "min_margin_interval_Nm",
    "min_lambda_z_interval_N", "landing_error_exact_m", "final_qdot_norm_exact", "intervals_outside_support",
    "knots_outside_support", "resim_accuracy", "exec_check", "exec_landing_error_m", "exec_min_support_force_N",
    "exec_tracking_torque_max_Nm", "exec_end_qdot_norm", "landing_sensitivity", "host", "pinned_cpu"};

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_suite_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A stand-in for pipeline_run: the run record of one NLP "(26)". The objective depends on the backend;
// "slsqp" returns a point whose verified primal infeasibility is 1e-3 although it says success (the case
// verified success exists for); its verdict is tb::verified_success's, as run_pipeline's is.
RunRecord fake_result(const RunSpec& run, const std::string& marker_file) {
  if (!marker_file.empty()) {
    std::ofstream(marker_file, std::ios::app) << run.run_id << "\n";
  }
  const bool bad = run.backend == "slsqp";
  const double f = run.backend == "ipopt" ? 100.0 : run.backend == "sqp" ? 100.5 : 90.0;
  NlpRecord n = stand_in_run::solved_nlp();
  n.num_variables = 816;
  n.num_constraints = 724;
  n.nnz_jacobian = 5000;
  n.nnz_hessian = 3000;
  n.figures = SolveFigures{12, f, 1e-9, 1e-9, 0.25, 0.24, 0.1, 0.05, 13, 13, 14, 13, 12, 1000, 500};
  n.verified = VerifiedFigures{bad ? 1e-3 : 2e-9, 0.0, 3e-8, 0.0, ""};
  n.success = verified_success(n.verified.primal_inf, n.verified.dual_inf, f, run.tol.tol);
  RunRecord r = stand_in_run::record_of(run, n);  // nlp_solved: the pipeline's one NLP's
  sum_over_nlps(r);
  r.motion_cost = f;
  r.validation.landing_error_m = 0.004;
  r.validation.min_margin_knots = 12.5;
  r.validation.min_margin_fine = 11.0;
  r.validation.max_bound_violation = 0.0;
  r.validation.final_speed = 1e-6;
  r.validation.max_defect = 7e-5;
  r.validation.min_margin_interval = 10.5;
  r.validation.intervals_outside_support = {3, 4};
  r.discretization = {{"delta", 0.025}, {"N_t", 40},          {"N_s", 50},
                      {"rk4_substeps", 1}, {"rtol", 1e-8},    {"atol", 1e-10},
                      {"constraints_at_interval_end", false}, {"constraints_at_subpoints", 0}};
  r.history = {{"(26)", IterationRecord{0, 120, 1, 10, 0}}, {"(26)", IterationRecord{1, 110, 0.1, 1, 1}}};
  return r;
}

ScenarioInfo fake_describe(const RunSpec&) { return ScenarioInfo{2, 13.0}; }

Matrix two_run_matrix() {
  return parse_matrix(
      "scenarios = [\"paper-a2\"]\n"
      "backends = [\"ipopt\", \"sqp\"]\n"
      "timeout_s = 30\n",
      "two.toml");
}

SuiteOptions quiet_options(const fs::path& out) {
  SuiteOptions o;
  o.out_dir = out.string();
  o.progress = false;
  return o;
}

TEST(SuiteCsv, TwoRunMatrixWritesExactlyTheDocumentedColumns) {
  const fs::path out = fresh_dir("columns");
  const Matrix m = two_run_matrix();
  ASSERT_EQ(expand_runs(m).size(), 2u);
  const SuiteTotals t = run_suite_matrix(
      m, quiet_options(out), [](const RunSpec& r, const Matrix&, const std::string&) { return fake_result(r, ""); },
      fake_describe);
  EXPECT_EQ(t.ran, 2);
  EXPECT_EQ(t.succeeded, 2);

  std::ifstream in(out / "runs.csv");
  std::string header;
  std::getline(in, header);
  std::string expected;
  for (const auto& c : kDocumented) expected += (expected.empty() ? "" : ",") + c;
  EXPECT_EQ(header, expected);

  const CsvTable runs = read_csv((out / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 4u);  // per run: the NLP "(26)" and the overall row
  for (const auto& r : runs.rows) EXPECT_EQ(r.size(), kDocumented.size());
  EXPECT_EQ(runs.rows[0][runs.column("nlp")], "(26)");
  EXPECT_EQ(runs.rows[1][runs.column("nlp")], "all");
  EXPECT_EQ(runs.rows[1][runs.column("run_id")], "paper-a2_ipopt_rk4_exact_default_cold_r1");
  EXPECT_EQ(runs.rows[3][runs.column("run_id")], "paper-a2_sqp_rk4_exact_default_cold_r1");
  EXPECT_EQ(runs.rows[1][runs.column("success")], "1");
  EXPECT_EQ(runs.rows[1][runs.column("status")], "success");
  EXPECT_EQ(runs.rows[1][runs.column("landing_error_m")], "0.004");
  EXPECT_EQ(runs.rows[1][runs.column("nlp_solved")], "1");
  EXPECT_EQ(runs.rows[1][runs.column("plan_consistent")], "1");
  EXPECT_EQ(runs.rows[1][runs.column("executable")], "");  // not run
  EXPECT_EQ(runs.rows[1][runs.column("max_defect")], "7e-05");
  EXPECT_EQ(runs.rows[1][runs.column("min_margin_interval_Nm")], "10.5");
  // The variant's parameters in their own columns (none here: the scenario as its file states it).
  EXPECT_EQ(runs.rows[1][runs.column("scenario")], "paper-a2");
  EXPECT_EQ(runs.rows[1][runs.column("base_scenario")], "paper-a2");
  EXPECT_EQ(runs.rows[1][runs.column("variant")], "");
  EXPECT_EQ(runs.rows[1][runs.column("delta_s")], "0.025");
  EXPECT_EQ(runs.rows[1][runs.column("T_t_s")], "1");
  EXPECT_EQ(runs.rows[1][runs.column("constraints_at_interval_end")], "0");
  // The NLP's size on its row and, summed over the run's one NLP, on the overall row.
  for (int i : {0, 1}) {
    EXPECT_EQ(runs.rows[i][runs.column("n")], "816");
    EXPECT_EQ(runs.rows[i][runs.column("m")], "724");
    EXPECT_EQ(runs.rows[i][runs.column("nnz_jac")], "5000");
    EXPECT_EQ(runs.rows[i][runs.column("nnz_hess")], "3000");
  }
  EXPECT_EQ(runs.rows[1][runs.column("intervals_outside_support")], "2");
  EXPECT_EQ(runs.rows[0][runs.column("plan_consistent")], "");  // an NLP's row has no plan
  EXPECT_EQ(runs.rows[0][runs.column("nlp_solved")], "1");
  EXPECT_EQ(runs.rows[0][runs.column("primal_inf")], "2e-09");  // the verified figure, not the solver's 1e-9
  EXPECT_EQ(runs.rows[1][runs.column("tol")], "1e-06");
  // objective_gap against the best verified objective (ipopt's 100): sqp's 100.5 is 0.5 / 100 off.
  EXPECT_EQ(runs.rows[1][runs.column("objective_gap")], "0");
  EXPECT_EQ(runs.rows[3][runs.column("objective_gap")], "0.005");

  const CsvTable hist = read_csv((out / "history.csv").string());
  EXPECT_EQ(hist.header, suite_history_columns());
  ASSERT_EQ(hist.rows.size(), 4u);
  EXPECT_EQ(hist.rows[0][0], "paper-a2_ipopt_rk4_exact_default_cold_r1");
  EXPECT_EQ(hist.rows[1][hist.column("primal_inf")], "0.1");
  EXPECT_EQ(hist.rows[1][hist.column("step_length")], "1");
  EXPECT_EQ(hist.rows[1][hist.column("step_norm")], "");  // not reported: empty, not a number

  // COLUMNS.md lists every column written to runs.csv and history.csv, each once, with a unit and meaning.
  std::ifstream md_in(out / "COLUMNS.md");
  std::stringstream md;
  md << md_in.rdbuf();
  auto listed = [&](const std::string& section) {
    std::vector<std::string> names;
    const std::string text = md.str();
    const size_t start = text.find("## " + section), end = text.find("\n## ", start + 1);
    std::istringstream lines(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    for (std::string l; std::getline(lines, l);)
      if (l.rfind("| `", 0) == 0) names.push_back(l.substr(3, l.find('`', 3) - 3));
    return names;
  };
  std::vector<std::string> runs_header = runs.header;
  EXPECT_EQ(listed("runs.csv"), runs_header);
  EXPECT_EQ(listed("history.csv"), hist.header);

  EXPECT_TRUE(fs::exists(out / "meta.json"));
  Json meta;
  std::ifstream(out / "meta.json") >> meta;
  EXPECT_EQ(meta["matrix"]["backends"], Json::array({"ipopt", "sqp"}));
  EXPECT_GT(meta["cores"].get<int>(), 0);
  EXPECT_FALSE(meta["libraries"]["ipopt"].get<std::string>().empty());
  fs::remove_all(out);
}

TEST(SuiteCsv, VerifiedSuccessIgnoresTheSolversWord) {
  const fs::path out = fresh_dir("verified");
  const Matrix m = parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"slsqp\"]\n", "m.toml");
  run_suite_matrix(
      m, quiet_options(out), [](const RunSpec& r, const Matrix&, const std::string&) { return fake_result(r, ""); },
      fake_describe);
  const CsvTable runs = read_csv((out / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 4u);
  const auto& slsqp_all = runs.rows[3];
  EXPECT_EQ(slsqp_all[runs.column("backend")], "slsqp");
  EXPECT_EQ(slsqp_all[runs.column("hessian")], "quasi-newton");  // SLSQP's own BFGS, whatever the matrix says
  EXPECT_EQ(slsqp_all[runs.column("solver_says_success")], "1");
  EXPECT_EQ(slsqp_all[runs.column("success")], "0");
  // Its lower objective (90) is not verified, so the best stays ipopt's 100: gap 0.1.
  EXPECT_EQ(slsqp_all[runs.column("objective_gap")], "0.1");
  fs::remove_all(out);
}

TEST(SuiteRunner, ResumeSkipsCompletedRuns) {
  const fs::path out = fresh_dir("resume");
  const std::string marker = (out / "calls.txt").string();
  const Matrix m = two_run_matrix();
  auto fn = [&](const RunSpec& r, const Matrix&, const std::string&) { return fake_result(r, marker); };
  run_suite_matrix(m, quiet_options(out), fn, fake_describe);

  // Without --resume an existing runs.csv is refused.
  EXPECT_THROW(run_suite_matrix(m, quiet_options(out), fn, fake_describe), std::invalid_argument);

  // Simulate an interruption during the second run: its overall row never made it, half a line did.
  CsvTable runs = read_csv((out / "runs.csv").string());
  runs.rows.pop_back();
  write_csv_atomic((out / "runs.csv").string(), runs);
  std::ofstream(out / "runs.csv", std::ios::app) << "paper-a2_sqp_rk4_exact_defa";

  SuiteOptions o = quiet_options(out);
  o.resume = true;
  const SuiteTotals t = run_suite_matrix(m, o, fn, fake_describe);
  EXPECT_EQ(t.skipped, 1);
  EXPECT_EQ(t.ran, 1);

  std::ifstream calls(marker);
  std::vector<std::string> ids;
  for (std::string l; std::getline(calls, l);) ids.push_back(l);
  ASSERT_EQ(ids.size(), 3u);  // two runs, then only the interrupted one again
  EXPECT_EQ(ids[2], "paper-a2_sqp_rk4_exact_default_cold_r1");

  const CsvTable after = read_csv((out / "runs.csv").string());
  ASSERT_EQ(after.rows.size(), 4u);  // no duplicate, no cut-off line
  EXPECT_EQ(completed_run_ids(after).size(), 2u);
  const CsvTable hist = read_csv((out / "history.csv").string());
  EXPECT_EQ(hist.rows.size(), 4u);  // the interrupted run's history was written once more, the old copy dropped

  // Resuming a finished suite runs nothing.
  const SuiteTotals again = run_suite_matrix(m, o, fn, fake_describe);
  EXPECT_EQ(again.ran, 0);
  EXPECT_EQ(again.skipped, 2);
  fs::remove_all(out);
}

TEST(SuiteRunner, ARunStoppedByItsTimeoutIsARowWithStatusTimeout) {
  const fs::path out = fresh_dir("timeout");
  const Matrix m = two_run_matrix();
  SuiteOptions o = quiet_options(out);
  // The other run (a fake that returns at once) must end well inside the same limit on a loaded machine
  // (the sanitized tests run two per core): a second, killed at 1.25 x 1 + 0.5 s.
  o.timeout_s = 1.0;
  o.kill_grace_s = 0.5;
  const SuiteTotals t = run_suite_matrix(
      m, o,
      [](const RunSpec& r, const Matrix&, const std::string&) {
        // A hanging solver: blocks until a signal. Were the kill to fail, the alarm would end the child
        // after 60 s as a crash, and the row's status would say so.
        if (r.backend == "ipopt") {
          ::alarm(60);
          ::pause();
        }
        return fake_result(r, "");
      },
      fake_describe);
  EXPECT_EQ(t.timeouts, 1);
  EXPECT_EQ(t.errors, 0);
  const CsvTable runs = read_csv((out / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 3u);  // timeout: one overall row; the next run: two rows
  EXPECT_EQ(runs.rows[0][runs.column("status")], "timeout");
  EXPECT_EQ(runs.rows[0][runs.column("nlp")], "all");
  EXPECT_EQ(runs.rows[0][runs.column("success")], "0");
  EXPECT_EQ(runs.rows[0][runs.column("approach")], "2");
  // The child's lifetime as recorded: it was killed once the timeout had passed, never before.
  EXPECT_GE(std::stod(runs.rows[0][runs.column("wall_s")]), 1.0);
  EXPECT_EQ(runs.rows[2][runs.column("status")], "success");
  fs::remove_all(out);
}

TEST(SuiteRunner, CrashesAndExceptionsAreRows) {
  const fs::path out = fresh_dir("crash");
  const Matrix m = parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"sqp\", \"slsqp\"]\n", "m.toml");
  const SuiteTotals t = run_suite_matrix(
      m, quiet_options(out),
      [](const RunSpec& r, const Matrix&, const std::string&) -> RunRecord {
        if (r.backend == "ipopt") std::_Exit(7);  // dies without a result
        if (r.backend == "sqp") throw std::runtime_error("integration failed");
        return fake_result(r, "");
      },
      fake_describe);
  EXPECT_EQ(t.ran, 3);
  EXPECT_EQ(t.errors, 2);
  const CsvTable runs = read_csv((out / "runs.csv").string());
  ASSERT_EQ(runs.rows.size(), 4u);
  EXPECT_EQ(runs.rows[0][runs.column("status")], "crash");
  EXPECT_EQ(runs.rows[1][runs.column("status")], "error");
  fs::remove_all(out);
}

TEST(SuiteRunner, IsolatedChildReturnsItsJsonAndCpuTime) {
  const fs::path out = fresh_dir("isolated");
  const ChildResult r = run_isolated(
      [] {
        volatile double s = 0;
        for (int i = 0; i < 20000000; ++i) s = s + 1e-9 * i;
        return Json{{"answer", 42}};
      },
      60, (out / "r.json").string());
  ASSERT_EQ(r.kind, ChildResult::Kind::kOk) << r.message;
  EXPECT_EQ(r.value["answer"], 42);
  EXPECT_GT(r.cpu_s, 0.0);
  EXPECT_GE(r.wall_s, 0.0);
  fs::remove_all(out);
}

// ---- matrices ----

std::string error_of(const std::string& text) {
  try {
    parse_matrix(text, "bad.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SuiteMatrix, MalformedMatrixIsRejectedNamingTheKey) {
  const std::string ok = "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n";
  EXPECT_EQ(error_of(ok), "");
  EXPECT_NE(error_of(ok + "backend = [\"sqp\"]\n").find("bad.toml: backend: unknown key"), std::string::npos);
  EXPECT_NE(error_of("backends = [\"ipopt\"]\n").find("bad.toml: scenarios: missing"), std::string::npos);
  EXPECT_NE(error_of("scenarios = [\"paper-a2\"]\nbackends = [\"ipop\"]\n").find("backends: unknown value 'ipop'"),
            std::string::npos);
  EXPECT_NE(error_of(ok + "tol = [\"medium\"]\n").find("tol: unknown tolerance tier 'medium'"), std::string::npos);
  EXPECT_NE(error_of(ok + "tol = [-1e-6]\n").find("tol:"), std::string::npos);
  EXPECT_NE(error_of(ok + "integrators = [\"euler\"]\n").find("integrators: unknown value 'euler'"),
            std::string::npos);
  EXPECT_NE(error_of(ok + "warm_start = \"warm\"\n").find("warm_start: must be an array"), std::string::npos);
  EXPECT_NE(error_of(ok + "repeat = 0\n").find("repeat:"), std::string::npos);
  EXPECT_NE(error_of(ok + "timeout_s = -5\n").find("timeout_s:"), std::string::npos);
  EXPECT_NE(error_of(ok + "[sweep]\ndelta = [0.05, -1]\n").find("sweep.delta:"), std::string::npos);
  EXPECT_NE(error_of(ok + "[sweep]\nN = [10]\n").find("sweep.N: unknown key"), std::string::npos);
  EXPECT_NE(error_of(ok + "[[exclude]]\nbackend = \"ipopt\"\n").find("exclude: the matrix expands to no run"),
            std::string::npos);
  EXPECT_NE(error_of(ok + "[[exclude]]\nsolver = \"ipopt\"\n").find("exclude.solver: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of("scenarios = [\"a\"\n").find("bad.toml:1: TOML syntax error"), std::string::npos);
}

// The discretization as sweep axes: rk4_substeps, rtol, atol and constraints_at_interval_end.
TEST(SuiteMatrix, DiscretizationSweepAxes) {
  const Matrix m = parse_matrix(
      "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\nintegrators = [\"cvodes\"]\n"
      "[sweep]\nrk4_substeps = [1, 2]\nrtol = [1e-8, 1e-10]\natol = [1e-12]\n"
      "constraints_at_interval_end = [false, true]\n",
      "m.toml");
  const std::vector<RunSpec> runs = expand_runs(m);
  ASSERT_EQ(runs.size(), 2u * 2u * 2u);
  EXPECT_EQ(runs.front().scenario_label(),
            "paper-a2@rk4_substeps=1,rtol=1e-08,atol=1e-12,constraints_at_interval_end=false");
  EXPECT_EQ(runs.front().run_id, "paper-a2+M1+rtol1e-08+atol1e-12+noend_ipopt_cvodes_qn_default_cold_r1");
  EXPECT_EQ(runs.back().run_id, "paper-a2+M2+rtol1e-10+atol1e-12+end_ipopt_cvodes_qn_default_cold_r1");
  EXPECT_EQ(*runs.back().variant.rk4_substeps, 2);
  EXPECT_EQ(*runs.back().variant.rtol, 1e-10);
  EXPECT_TRUE(*runs.back().variant.constraints_at_interval_end);
  // The run's scenario carries the variant's values (what the pipeline uses).
  const Scenario s = scenario_for(runs.back());
  EXPECT_EQ(s.integrator_options.rk4_substeps, 2);
  EXPECT_EQ(s.integrator_options.rtol, 1e-10);
  EXPECT_EQ(s.integrator_options.atol, 1e-12);
  EXPECT_TRUE(s.constraints_at_interval_end);
  EXPECT_FALSE(scenario_for(runs.front()).constraints_at_interval_end);
  // A command-line override sets every variant.
  Matrix o = m;
  override_variants(o, "rtol", 1e-9, "--rtol");
  for (const Variant& v : o.variants) EXPECT_EQ(*v.rtol, 1e-9);
  EXPECT_THROW(override_variants(o, "rtol", -1, "--rtol"), std::invalid_argument);

  const std::string ok = "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n";
  EXPECT_EQ(error_of(ok + "[sweep]\nrk4_substeps = [0]\n"),
            "bad.toml: sweep.rk4_substeps: each value must be a positive number (got 0)");
  EXPECT_EQ(error_of(ok + "[sweep]\nrk4_substeps = [1.5]\n"),
            "bad.toml: sweep.rk4_substeps: each value must be an integer >= 1 (got 1.5)");
  EXPECT_NE(error_of(ok + "[sweep]\nrtol = [\"tight\"]\n").find("sweep.rtol"), std::string::npos);
  EXPECT_NE(error_of(ok + "[sweep]\nconstraints_at_interval_end = [1]\n")
                .find("sweep.constraints_at_interval_end: must be an array of booleans"),
            std::string::npos);
  EXPECT_NE(error_of(ok + "[sweep]\natol = [0.0]\n").find("sweep.atol: each value must be a positive number"),
            std::string::npos);
  // Balance off: the scenario refuses the end rows, naming the key.
  RunSpec r = runs.back();
  r.scenario = "paper-a2-torque70-nobalance";
  try {
    scenario_for(r);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sweep.constraints_at_interval_end"), std::string::npos) << e.what();
  }
}

// constraints_at_subpoints as a sweep axis: integers in [0, 64], 0 included (the knots only).
TEST(SuiteMatrixSubpoints, SweepAxis) {
  const Matrix m = parse_matrix(
      "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n[sweep]\nrk4_substeps = [2]\n"
      "constraints_at_subpoints = [0, 1]\n",
      "m.toml");
  const std::vector<RunSpec> runs = expand_runs(m);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs.front().scenario_label(), "paper-a2@rk4_substeps=2,constraints_at_subpoints=0");
  EXPECT_EQ(runs.back().run_id, "paper-a2+M2+P1_ipopt_rk4_exact_default_cold_r1");
  EXPECT_EQ(scenario_for(runs.front()).constraints_at_subpoints, 0);
  EXPECT_EQ(scenario_for(runs.back()).constraints_at_subpoints, 1);
  Matrix o = m;
  override_variants(o, "constraints_at_subpoints", 3, "--constraints-at-subpoints");
  for (const Variant& v : o.variants) EXPECT_EQ(*v.constraints_at_subpoints, 3);
  const std::string ok = "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\"]\n";
  EXPECT_EQ(error_of(ok + "[sweep]\nconstraints_at_subpoints = [-1]\n"),
            "bad.toml: sweep.constraints_at_subpoints: each value must be an integer in [0, 64] (got -1)");
  EXPECT_EQ(error_of(ok + "[sweep]\nconstraints_at_subpoints = [0.5]\n"),
            "bad.toml: sweep.constraints_at_subpoints: each value must be an integer in [0, 64] (got 0.5)");
}

TEST(SuiteMatrix, ExpansionInterleavesRepeatsAndNormalisesHessians) {
  const Matrix m = parse_matrix(
      "scenarios = [\"paper-a2\"]\n"
      "backends = [\"ipopt\", \"slsqp\"]\n"
      "integrators = [\"rk4\", \"cvodes\"]\n"
      "hessian = [\"exact\", \"quasi-newton\"]\n"
      "tol = [\"low\", 1e-8]\n"
      "repeat = 2\n"
      "[sweep]\n"
      "delta = [0.05, 0.025]\n",
      "m.toml");
  const std::vector<RunSpec> runs = expand_runs(m);
  // per delta and tol: ipopt rk4 exact, slsqp rk4 qn, ipopt rk4 qn, ipopt cvodes qn, slsqp cvodes qn = 5
  ASSERT_EQ(runs.size(), 2u * 2u * 5u * 2u);
  EXPECT_EQ(runs.front().repeat, 1);
  EXPECT_EQ(runs[runs.size() / 2].repeat, 2);  // repetition 2 starts after every configuration's first
  EXPECT_EQ(runs.front().run_id, "paper-a2+delta0.05_ipopt_rk4_exact_low_cold_r1");
  EXPECT_EQ(runs.front().scenario_label(), "paper-a2@delta=0.05");
  for (const RunSpec& r : runs) {
    if (r.integrator == "cvodes" || r.backend == "slsqp") {
      EXPECT_EQ(r.hessian, "quasi-newton") << r.run_id;
    }
  }
  EXPECT_EQ(runs[0].tol.name, "low");
  EXPECT_EQ(runs[2].tol.name, "1e-08");
  bool saw_1e8 = false;
  for (const RunSpec& r : runs) saw_1e8 = saw_1e8 || (r.tol.tol == 1e-8 && r.tol.name == "1e-08");
  EXPECT_TRUE(saw_1e8);
  EXPECT_EQ(expand_runs(m, 1).size(), runs.size() / 2);  // --repeat overrides
}

// Distinct numbers are distinct runs: tolerances and goals are named by their shortest text, not rounded
// (2e-8 and 2.4e-8 were one run "2e-08"); exclude.tol takes a number as written; two scenario files of one
// stem are refused (their runs would share ids).
TEST(SuiteMatrix, DistinctNumbersAndFilesAreDistinctRuns) {
  const std::string base = "scenarios = [\"paper-a2\"]\nbackends = [\"sqp\"]\n";
  const Matrix m = parse_matrix(base + "tol = [2e-8, 2.4e-8, 2.5e-7]\ngoals = [12.9512345, 12.9512346]\n", "m.toml");
  std::vector<std::string> ids;
  for (const RunSpec& r : expand_runs(m)) ids.push_back(r.run_id);
  EXPECT_EQ(ids, (std::vector<std::string>{
                     "paper-a2+g12.9512345_sqp_rk4_exact_2e-08_cold_r1", "paper-a2+g12.9512345_sqp_rk4_exact_2.4e-08_cold_r1",
                     "paper-a2+g12.9512345_sqp_rk4_exact_2.5e-07_cold_r1", "paper-a2+g12.9512346_sqp_rk4_exact_2e-08_cold_r1",
                     "paper-a2+g12.9512346_sqp_rk4_exact_2.4e-08_cold_r1", "paper-a2+g12.9512346_sqp_rk4_exact_2.5e-07_cold_r1"}));
  // %g where it reads back exactly: the ids of earlier folders (rtol 1e-4 is still "0.0001")
  const Matrix sw = parse_matrix(base + "[sweep]\nrtol = [1e-4]\n", "m.toml");
  EXPECT_EQ(expand_runs(sw).front().scenario_label(), "paper-a2@rtol=0.0001");
  const Matrix ex = parse_matrix(base + "tol = [1e-8, 2.4e-8]\n[[exclude]]\ntol = \"1e-8\"\n", "m.toml");
  const std::vector<RunSpec> left = expand_runs(ex);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].tol.tol, 2.4e-8);
  EXPECT_EQ(error_of(base + "tol = [1e-8]\n[[exclude]]\ntol = \"3e-8\"\n"),
            "bad.toml: exclude.tol: unknown value '3e-08' (known: 1e-08)");
  EXPECT_EQ(error_of("scenarios = [\"a/far-goal.toml\", \"b/far-goal.toml\"]\nbackends = [\"sqp\"]\n"),
            "bad.toml: scenarios: 'a/far-goal.toml' and 'b/far-goal.toml' have the same name 'far-goal' (run ids use "
            "it): rename one");
}

TEST(SuiteRunner, ASweepValueEqualToTheScenariosOwnIsNoVariant) {
  const fs::path out = fresh_dir("variant");
  const Matrix m = parse_matrix(
      "scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"slsqp\"]\n"
      "[sweep]\ndelta = [0.05, 0.025]\n"
      "[[exclude]]\nbackend = \"slsqp\"\nvariant = \"delta=0.025\"\n",
      "m.toml");
  ASSERT_EQ(expand_runs(m).size(), 3u);  // ipopt x 2 deltas, slsqp at 0.05 only
  const SuiteTotals t = run_suite_matrix(
      m, quiet_options(out), [](const RunSpec& r, const Matrix&, const std::string&) { return fake_result(r, ""); },
      [](const RunSpec&) { return ScenarioInfo{2, 13.0, 0.025, 1.0}; });
  EXPECT_EQ(t.ran, 3);
  const CsvTable runs = read_csv((out / "runs.csv").string());
  std::vector<std::string> ids, labels;
  for (const auto& r : runs.rows)
    if (r[runs.column("nlp")] == "all") {
      ids.push_back(r[runs.column("run_id")]);
      labels.push_back(r[runs.column("scenario")]);
    }
  EXPECT_EQ(ids, (std::vector<std::string>{"paper-a2+delta0.05_ipopt_rk4_exact_default_cold_r1",
                                           "paper-a2+delta0.05_slsqp_rk4_qn_default_cold_r1",
                                           "paper-a2_ipopt_rk4_exact_default_cold_r1"}));
  EXPECT_EQ(labels, (std::vector<std::string>{"paper-a2@delta=0.05", "paper-a2@delta=0.05", "paper-a2"}));
  fs::remove_all(out);
}

TEST(SuiteCsv, ReadsQuotedFieldsAndDropsACutOffLine) {
  const fs::path out = fresh_dir("csv");
  const std::string path = (out / "t.csv").string();
  std::ofstream(path) << "a,b\n\"x, \"\"y\"\"\",2\n3,4\n5,";
  const CsvTable t = read_csv(path);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][0], "x, \"y\"");
  EXPECT_EQ(csv_escape(t.rows[0][0]), "\"x, \"\"y\"\"\"");
  EXPECT_EQ(t.rows[1][1], "4");
  fs::remove_all(out);
}

TEST(SuiteCsv, NumbersReadBackAsTheSameDouble) {
  for (double v : {0.1, 1e-6, 95536.59199098128, 1.0 / 3.0, -2.5e-300, 13.0, 0.0})
    EXPECT_EQ(read_number(format_number(v)), v) << format_number(v);
  EXPECT_EQ(format_number(1e-6), "1e-06");
  EXPECT_EQ(format_number(13.0), "13");
  EXPECT_EQ(format_number(std::nan("")), "nan");
  EXPECT_EQ(format_number(-INFINITY), "-inf");
  EXPECT_EQ(read_number("inf"), INFINITY);
  EXPECT_TRUE(std::isnan(read_number("")));
  EXPECT_EQ(csv_line({"(26)", "a,b", "1e-06"}), "(26),\"a,b\",1e-06");
}

TEST(RunRecord, JsonRoundTripKeepsTheFiguresAndTheVerdict) {
  RunSpec run = expand_runs(two_run_matrix()).front();
  RunRecord r = fake_result(run, "");
  r.hessian_given = HessianMode::kExact;
  r.hessian_used = HessianMode::kQuasiNewton;
  r.nlps[0].verified.dual_inf = INFINITY;  // measure_kkt's value for a point it cannot measure
  r.nlps[0].success = false;
  r.nlp_solved = false;
  r.plan_consistent = true;
  r.plan_check = "";
  r.executable = false;
  sum_over_nlps(r);
  r.history[1].it.step_norm = INFINITY;
  r.history[1].it.barrier_mu = 0.1;
  r.warm_source = WarmSource{12.9, "success", true};
  const RunRecord back = run_record_from_json(to_json(r, RecordJson::kResult));
  ASSERT_EQ(back.nlps.size(), 1u);
  EXPECT_EQ(back.nlps[0].figures.objective, 100.0);
  EXPECT_EQ(back.nlps[0].figures.rhs_evals, 1000);
  EXPECT_EQ(back.nlps[0].verified.primal_inf, 2e-9);
  EXPECT_EQ(back.nlps[0].verified.dual_inf, INFINITY);
  EXPECT_EQ(back.verified.dual_inf, INFINITY);
  EXPECT_FALSE(back.nlp_solved);
  EXPECT_TRUE(back.plan_consistent);
  EXPECT_FALSE(back.success());
  ASSERT_TRUE(back.executable.has_value());
  EXPECT_FALSE(*back.executable);
  EXPECT_EQ(back.validation.intervals_outside_support, (std::vector<int>{3, 4}));
  EXPECT_EQ(back.validation.max_defect, 7e-5);
  EXPECT_TRUE(back.solver_says_success);
  EXPECT_EQ(back.total.iterations, 12);
  EXPECT_EQ(back.hessian_given, HessianMode::kExact);
  EXPECT_EQ(back.hessian_used, HessianMode::kQuasiNewton);
  EXPECT_EQ(back.validation.landing_error_m, 0.004);
  ASSERT_EQ(back.history.size(), 2u);
  EXPECT_EQ(back.history[1].it.primal_inf, 0.1);
  EXPECT_EQ(back.history[1].it.step_norm, INFINITY);
  EXPECT_EQ(back.history[1].it.step_length, 1.0);
  EXPECT_EQ(back.history[1].it.barrier_mu, 0.1);
  EXPECT_TRUE(std::isnan(back.history[1].it.penalty));
  ASSERT_EQ(back.nlps.size(), 1u);
  EXPECT_EQ(back.nlps[0].nnz_jacobian, 5000);
  EXPECT_EQ(back.nlps[0].nnz_hessian, 3000);
  ASSERT_TRUE(back.warm_source.has_value());
  EXPECT_EQ(back.warm_source->goal, 12.9);
  // summary.json's fields leave out what only result.json holds.
  EXPECT_FALSE(to_json(r).contains("history"));
  EXPECT_FALSE(to_json(r).contains("warm_source"));
}

// The summary's clock is the report's, CPU time: a backend that waits (wall 10 s, CPU 0.2 s) is not the
// slower one, and the table prints CPU seconds.
TEST(SuiteSummary, RatiosAndTableInCpuTime) {
  CsvTable t;
  t.header = runs_columns();
  auto row = [&](const std::string& be, const std::string& wall, const std::string& cpu) {
    CsvRow r(&runs_columns());
    r.set("nlp", "all").set("scenario", "paper-a2").set("goal_m", "13").set("backend", be).set("wall_s", wall);
    r.set("cpu_s", cpu).set("integrator", "rk4").set("tol", "1e-06").set("warm_start", "cold");
    r.set("status", "success").set("hessian", "exact").set("nlp_solved", "1").set("iterations", "10");
    t.rows.push_back(r.values());
  };
  row("ipopt", "10.0", "0.2");
  row("sqp", "1.0", "0.8");
  const std::vector<SummaryCell> cells = summarize(t);
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0].solver, "ipopt");
  EXPECT_EQ(cells[0].x_best, 1.0);
  EXPECT_EQ(cells[1].x_best, 4.0);   // 0.8 / 0.2, not 1.0 / 10.0
  EXPECT_EQ(cells[1].x_ipopt, 4.0);
  EXPECT_EQ(cells[0].median_s, 10.0);  // wall kept beside it
  const std::string text = summary_table(t);
  EXPECT_NE(text.find("cpu_med_s"), std::string::npos) << text;
  EXPECT_NE(text.find("0.2000"), std::string::npos) << text;
  EXPECT_EQ(text.find("10.0000"), std::string::npos) << text;
}

TEST(SuiteSummary, VerifiedRunsOnlyInTheReportsOrderWithoutNan) {
  CsvTable t;
  t.header = runs_columns();
  auto row = [&](const std::string& sc, const std::string& be, const std::string& wall, bool solved,
                 const std::string& hessian = "exact") {
    CsvRow r(&runs_columns());
    r.set("nlp", "all").set("scenario", sc).set("goal_m", "13").set("backend", be).set("wall_s", wall).set("cpu_s", wall);
    r.set("integrator", "rk4").set("tol", "1e-06").set("warm_start", "cold").set("status", "success");
    r.set("hessian", hessian).set("nlp_solved", solved ? "1" : "0").set("iterations", solved ? "10" : "99");
    t.rows.push_back(r.values());
  };
  row("paper-a2", "slsqp", "40", true, "quasi-newton");  // the same NLP: one group, one ratio to Ipopt
  row("paper-a2", "sqp", "0.5", true);
  row("paper-a2", "ipopt", "1.0", true);
  row("paper-a2", "ipopt", "3.0", true);
  row("paper-a2", "ipopt", "2.0", true);
  row("paper-a2", "ipopt", "0.1", false);  // not nlp_solved: not in the median (3 of 4 solved: 2.0)
  row("paper-a0", "ipopt", "25", false);   // ipopt 0/1: not solved, no time, no ratio
  row("paper-a0", "sqp", "1", true);
  const std::vector<SummaryCell> cells = summarize(t);
  ASSERT_EQ(cells.size(), 5u);
  // The report's order: problems by their text, then ipopt, sqp, slsqp.
  EXPECT_EQ(cells[0].problem, "paper-a0 (goal 13, rk4, tol 1e-06, cold)");
  EXPECT_EQ(cells[0].solver, "ipopt");
  EXPECT_EQ(cells[1].solver, "sqp");
  EXPECT_EQ(cells[2].solver, "ipopt");
  EXPECT_EQ(cells[3].solver, "sqp");
  EXPECT_EQ(cells[4].solver, "slsqp");
  EXPECT_FALSE(cells[0].solved);
  EXPECT_TRUE(std::isnan(cells[0].median_s));
  EXPECT_TRUE(std::isnan(cells[0].x_best));
  EXPECT_EQ(cells[1].x_best, 1.0);
  EXPECT_TRUE(std::isnan(cells[1].x_ipopt));  // ipopt did not solve paper-a0
  EXPECT_EQ(cells[2].runs, 4);
  EXPECT_EQ(cells[2].nlp_solved, 3);
  EXPECT_EQ(cells[2].median_s, 2.0);
  EXPECT_EQ(cells[2].min_s, 1.0);
  EXPECT_EQ(cells[2].iterations, 10);
  EXPECT_EQ(cells[2].x_best, 4.0);   // over sqp's 0.5
  EXPECT_EQ(cells[3].x_ipopt, 0.25);
  EXPECT_EQ(cells[4].x_best, 80.0);
  EXPECT_EQ(cells[4].x_ipopt, 20.0);
  const std::string s = summary_table(t);
  EXPECT_EQ(s.find("nan"), std::string::npos) << s;
  EXPECT_NE(s.find("  ipopt            1        0/1          —          —          —      —       —       — (not solved)"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("  ipopt            4        3/4     2.0000     1.0000     3.0000     10    4.00    1.00"),
            std::string::npos)
      << s;
  EXPECT_LT(s.find("paper-a0"), s.find("paper-a2")) << s;
}

}  // namespace test_suite
}  // namespace tb::suite

namespace tb::suite {
namespace test_suite {

// Every matrix shipped in bench/matrices/ parses and expands (its scenarios are checked when it runs).
TEST(SuiteMatrix, ShippedMatricesParse) {
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(THROWBENCH_SOURCE_DIR) + "/bench/matrices")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    const Matrix m = load_matrix(e.path().string());
    EXPECT_FALSE(expand_runs(m).empty());
    EXPECT_EQ(m.name, e.path().stem().string());
    ++count;
  }
  EXPECT_GE(count, 3);
  EXPECT_EQ(load_matrix("quick").name, "quick");  // by name, from bench/matrices/
  // `backends` names a matrix even where a folder of that name is at hand (the source tree's backends/).
  std::filesystem::current_path(THROWBENCH_SOURCE_DIR);
  ASSERT_TRUE(std::filesystem::is_directory("backends"));
  EXPECT_EQ(load_matrix("backends").name, "backends");
  const Matrix scaling = load_matrix("scaling");
  EXPECT_EQ(scaling.variants.size(), 4u);
}

}  // namespace test_suite
}  // namespace tb::suite
