// The record and meta writers (bench/lib/run_record.hpp, suite_meta.hpp): the record made from a
// pipeline result built here by hand (sums over its NLPs, maxima of the verified measures, the release
// figures), the keys summary.json and result.json carry (the documented list, spelled out here), a value
// round trip through JSON, the records of runs that returned nothing, history.csv's fields, and meta.json's keys.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "bench/lib/run_record.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_meta.hpp"

namespace tb {
namespace test_run_record {

using Json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::set<std::string> keys(const Json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

/// One NLP of a pipeline with distinct figures.
NlpRun nlp_run(const std::string& name, int iterations, double objective, double verified_primal,
               double verified_dual, bool says_success) {
  NlpRun r;
  r.nlp = name;
  r.num_variables = 10 * iterations;
  r.num_constraints = 7 * iterations;
  r.summary.status = says_success ? Termination::kSuccess : Termination::kIterationLimit;
  r.summary.native_status = says_success ? "Solve_Succeeded" : "Maximum_Iterations_Exceeded";
  r.summary.iterations = iterations;
  r.summary.objective = objective;
  r.summary.primal_inf = 1e-3 / iterations;
  r.summary.dual_inf = 1e-2 / iterations;
  r.summary.wall_s = 0.5 * iterations;
  r.summary.cpu_s = 0.4 * iterations;
  r.summary.t_eval_s = 0.1 * iterations;
  r.summary.t_linalg_s = 0.2 * iterations;
  r.summary.evals = EvalCounts{iterations + 1, iterations + 2, iterations + 3, iterations + 4, iterations};
  for (int k = 0; k <= 1; ++k)
    r.summary.history.push_back(IterationRecord{k, objective + 1 - k, 0.5 / (k + 1), 0.25, 0.5 * k});
  r.verified.primal_inf = verified_primal;
  r.verified.dual_inf = verified_dual;
  r.verified.bound_violation = 1e-12;
  r.verified.complementarity = 2e-9;
  r.success = verified_success(verified_primal, verified_dual, objective, 1e-6);
  r.integrator_stats.rhs_evals = 100 * iterations;
  r.integrator_stats.sens_evals = 10 * iterations;
  r.setup_wall_s = 0.01 * iterations;
  r.setup_cpu_s = 0.008 * iterations;
  r.check_wall_s = 0.03 * iterations;
  r.check_cpu_s = 0.02 * iterations;
  return r;
}

/// An Approach 1 pipeline: (22) solved, (24) verified but stopped by its iteration limit.
PipelineResult approach1_result() {
  PipelineResult p;
  p.scenario.name = "paper-a1";
  p.scenario.source = "problem/scenarios/paper-a1.toml";
  p.scenario.approach = 1;
  p.scenario.goal = 12.5;
  p.scenario.delta = 0.125;
  p.config.backend = "sqp";
  p.config.integrator = "rk4";
  p.config.solver.tol = 1e-6;
  p.config.solver.max_iter = 77;
  p.config.solver.time_limit_s = 42;
  p.hessian_given = HessianMode::kExact;
  p.hessian_used = HessianMode::kQuasiNewton;
  p.nlps = {nlp_run("(22)", 10, 120.0, 3e-7, 4e-6, true), nlp_run("(24)", 4, 30.0, 6e-6, 1e-7, false)};
  p.status = Termination::kIterationLimit;
  p.nlp_solved = true;
  p.plan_consistent = false;
  p.plan_check = "landing error 0.1 m > 0.01 m";
  p.motion.t = {0.0, 0.125, 0.25, 0.375};
  p.release_index = 2;
  p.release.p0 = Vec2(9.9, 1.6);
  p.release.v0 = Vec2(4.5, 0.3);
  p.release.t_f = 0.6;
  p.release.x_land = 12.6;
  p.range = 2.7;
  p.validation = nan_validation();
  p.validation.landing_error_m = 0.1;
  p.validation.intervals_outside_support = {5};
  p.motion_cost = 150.5;
  p.validate_wall_s = 0.75;
  p.validate_cpu_s = 0.5;
  p.config.solver.backend = {{"backtrack", "0.25"}};
  p.message = "";
  return p;
}

TEST(RunRecordWriters, RecordOfAPipelineSumsItsNlps) {
  const RunRecord r = make_run_record(approach1_result());
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.scenario, "paper-a1");
  EXPECT_EQ(r.approach, 1);
  EXPECT_EQ(r.backend, "sqp");
  EXPECT_EQ(r.hessian_given, HessianMode::kExact);
  EXPECT_EQ(r.hessian_used, HessianMode::kQuasiNewton);
  EXPECT_EQ(r.max_iter, 77);
  EXPECT_EQ(r.time_limit_s, 42.0);
  EXPECT_EQ(r.discretization["delta"], 0.125);
  EXPECT_EQ(r.discretization["N_t"], 8);   // T_t = 1 s
  EXPECT_EQ(r.discretization["N_s"], 10);  // T_s = 1.25 s
  EXPECT_EQ(r.status, "iteration_limit");
  EXPECT_TRUE(r.nlp_solved);
  EXPECT_FALSE(r.success());
  EXPECT_FALSE(r.solver_says_success);  // (24) hit its iteration limit
  ASSERT_EQ(r.nlps.size(), 2u);
  EXPECT_EQ(r.nlps[1].status, "iteration_limit");
  EXPECT_EQ(r.nlps[1].figures.con_evals, 7);
  EXPECT_EQ(r.nlps[1].figures.rhs_evals, 400);
  // Sums over the NLPs: 10 + 4 iterations, 11 + 5 objective evaluations, 120 + 30 objective, ...
  EXPECT_EQ(r.total.iterations, 14);
  EXPECT_EQ(r.total.f_evals, 16);
  EXPECT_EQ(r.total.hess_evals, 14);
  EXPECT_EQ(r.total.sens_evals, 140);
  EXPECT_DOUBLE_EQ(r.total.objective, 150.0);
  EXPECT_DOUBLE_EQ(r.total.wall_s, 7.0);
  // Set-up and checks apart from the solve, summed the same way; the validation once for the run.
  EXPECT_DOUBLE_EQ(r.total.setup_wall_s, 0.14);
  EXPECT_DOUBLE_EQ(r.total.check_cpu_s, 0.28);
  EXPECT_EQ(r.validate_wall_s, 0.75);
  EXPECT_EQ(r.exec_wall_s, 0.0);
  EXPECT_EQ(r.options, "backtrack=0.25");
  // ... the solver's infeasibilities and the verified measures as maxima.
  EXPECT_DOUBLE_EQ(r.total.primal_inf, 2.5e-4);
  EXPECT_DOUBLE_EQ(r.total.dual_inf, 2.5e-3);
  EXPECT_EQ(r.verified.primal_inf, 6e-6);
  EXPECT_EQ(r.verified.dual_inf, 4e-6);
  // The release: its knot's time, position and velocity.
  EXPECT_EQ(r.release_time, 0.25);
  EXPECT_EQ(r.release_velocity[0], 4.5);
  EXPECT_EQ(r.landing_x, 12.6);
  // Every NLP's history, labelled with its NLP.
  ASSERT_EQ(r.history.size(), 4u);
  EXPECT_EQ(r.history[2].nlp, "(24)");
  EXPECT_EQ(r.history[3].it.objective, 30.0);
}

TEST(RunRecordWriters, SummaryJsonCarriesTheDocumentedKeysAndReadsBack) {
  RunRecord r = make_run_record(approach1_result());
  const Json j = to_json(r);
  // The keys run_record.hpp documents for summary.json (no executable run: no "execution").
  EXPECT_EQ(keys(j), (std::set<std::string>{
                         "scenario", "source", "approach", "goal", "backend", "integrator", "hessian", "hessian_given",
                         "tol", "max_iter", "options", "time_limit_s", "discretization", "status", "success", "nlp_solved",
                         "plan_consistent", "plan_check", "executable", "solver_says_success", "nlps", "iterations",
                         "objective", "primal_inf", "dual_inf", "wall_s", "cpu_s", "t_eval_s", "t_linalg_s", "f_evals",
                         "grad_evals", "con_evals", "jac_evals", "hess_evals", "rhs_evals", "sens_evals", "setup_wall_s",
                         "setup_cpu_s", "check_wall_s", "check_cpu_s", "verified",
                         "motion_cost", "release_index", "release_time", "release_position", "release_velocity",
                         "flight_time", "landing_x", "range", "validation", "validate_wall_s", "validate_cpu_s",
                         "exec_wall_s", "exec_cpu_s", "plan_tolerances", "message"}));
  EXPECT_EQ(keys(j["nlps"][0]),
            (std::set<std::string>{"nlp", "num_variables", "num_constraints", "nnz_jacobian", "nnz_hessian", "status", "native_status", "message",
                                   "solver_says_success", "success", "iterations", "objective", "primal_inf",
                                   "dual_inf", "wall_s", "cpu_s", "t_eval_s", "t_linalg_s", "f_evals", "grad_evals",
                                   "con_evals", "jac_evals", "hess_evals", "rhs_evals", "sens_evals", "setup_wall_s",
                                   "setup_cpu_s", "check_wall_s", "check_cpu_s", "verified"}));
  EXPECT_EQ(keys(j["nlps"][0]["verified"]),
            (std::set<std::string>{"primal_inf", "bound_violation", "dual_inf", "complementarity", "message"}));
  EXPECT_EQ(keys(j["verified"]), (std::set<std::string>{"primal_inf", "dual_inf"}));
  EXPECT_EQ(keys(j["discretization"]), (std::set<std::string>{"delta", "N_t", "N_s", "rk4_substeps", "rtol", "atol",
                                                              "constraints_at_interval_end",
                                                              "constraints_at_subpoints"}));
  EXPECT_EQ(keys(j["plan_tolerances"]),
            (std::set<std::string>{"defect", "bound", "margin", "landing", "rest", "accuracy_fraction"}));
  EXPECT_EQ(j["hessian"], "quasi-newton");
  EXPECT_EQ(j["hessian_given"], "exact");
  EXPECT_EQ(j["success"], false);
  EXPECT_TRUE(j["executable"].is_null());
  EXPECT_TRUE(j["validation"]["max_defect"].is_null());  // NaN is written as null
  EXPECT_EQ(j["release_position"], Json::array({9.9, 1.6}));

  // result.json adds the history (rows of history_fields) and, for a warm run, its source.
  r.warm_source = WarmSource{12.4, "success", true};
  const Json full = to_json(r, RecordJson::kResult);
  std::set<std::string> added;
  for (const std::string& k : keys(full))
    if (!j.contains(k)) added.insert(k);
  EXPECT_EQ(added, (std::set<std::string>{"history", "warm_source"}));
  ASSERT_EQ(full["history"].size(), 4u);
  EXPECT_EQ(full["history"][2], Json::array({"(24)", "0", "31", "0.5", "0.25", "0", "", "", "", "0", "", "", "", ""}));

  // Values back, through the JSON text as the files hold it.
  const RunRecord back = run_record_from_json(Json::parse(full.dump()));
  EXPECT_EQ(back.scenario, r.scenario);
  EXPECT_EQ(back.source, r.source);
  EXPECT_EQ(back.goal, 12.5);
  EXPECT_EQ(back.tol, 1e-6);
  EXPECT_EQ(back.status, "iteration_limit");
  EXPECT_TRUE(back.nlp_solved);
  EXPECT_FALSE(back.plan_consistent);
  EXPECT_EQ(back.plan_check, r.plan_check);
  EXPECT_EQ(back.options, "backtrack=0.25");
  EXPECT_EQ(back.validate_wall_s, 0.75);
  EXPECT_DOUBLE_EQ(back.total.setup_wall_s, 0.14);
  EXPECT_DOUBLE_EQ(back.nlps[1].figures.check_wall_s, 0.12);
  EXPECT_FALSE(back.executable.has_value());
  ASSERT_EQ(back.nlps.size(), 2u);
  EXPECT_EQ(back.nlps[0].native_status, "Solve_Succeeded");
  EXPECT_EQ(back.nlps[0].num_constraints, 70);
  EXPECT_EQ(back.nlps[1].verified.complementarity, 2e-9);
  EXPECT_EQ(back.nlps[1].figures.t_linalg_s, r.nlps[1].figures.t_linalg_s);
  EXPECT_EQ(back.total.jac_evals, r.total.jac_evals);
  EXPECT_EQ(back.verified.primal_inf, 6e-6);
  EXPECT_EQ(back.release_position[1], 1.6);
  EXPECT_EQ(back.flight_time, 0.6);
  EXPECT_EQ(back.range, 2.7);
  EXPECT_EQ(back.motion_cost, 150.5);
  EXPECT_EQ(back.validation.landing_error_m, 0.1);
  EXPECT_TRUE(std::isnan(back.validation.max_defect));
  EXPECT_EQ(back.validation.intervals_outside_support, (std::vector<int>{5}));
  EXPECT_EQ(back.discretization, r.discretization);
  ASSERT_EQ(back.history.size(), 4u);
  EXPECT_EQ(back.history[1].it.primal_inf, 0.25);
  ASSERT_TRUE(back.warm_source.has_value());
  EXPECT_EQ(back.warm_source->status, "success");
}

TEST(RunRecordWriters, RunsThatReturnedNothing) {
  ChildResult timeout;
  timeout.kind = ChildResult::Kind::kTimeout;
  timeout.message = "killed after 5 s";
  timeout.wall_s = 5.25;
  timeout.cpu_s = 4.5;
  const RunRecord t = record_of_child(timeout);
  EXPECT_FALSE(t.completed);
  EXPECT_EQ(t.status, "timeout");
  EXPECT_EQ(t.message, "killed after 5 s");
  EXPECT_EQ(t.total.wall_s, 5.25);
  EXPECT_EQ(t.total.cpu_s, 4.5);
  EXPECT_FALSE(t.nlp_solved);
  EXPECT_EQ(t.plan_check, "no plan: timeout");
  const Json j = to_json(t);
  EXPECT_TRUE(j["objective"].is_null());
  EXPECT_TRUE(j["goal"].is_null());
  EXPECT_TRUE(j["nlps"].empty());
  EXPECT_FALSE(j.contains("discretization"));  // unknown for a run that returned nothing

  // A child that returned JSON which is no record: a crash, saying why.
  ChildResult junk;
  junk.kind = ChildResult::Kind::kOk;
  junk.value = Json{{"answer", 42}};
  const RunRecord c = record_of_child(junk);
  EXPECT_EQ(c.status, "crash");
  EXPECT_NE(c.message.find("unreadable result"), std::string::npos) << c.message;
  EXPECT_EQ(record_of_child(ChildResult{ChildResult::Kind::kCrash, {}, "signal 11", 1, 1}).status, "crash");
  EXPECT_EQ(record_of_child(ChildResult{ChildResult::Kind::kError, {}, "bad", 1, 1}).status, "error");
  EXPECT_THROW(run_record_from_json(Json::array()), std::invalid_argument);
}

TEST(RunRecordWriters, HistoryFieldsInTheirColumnOrder) {
  EXPECT_EQ(history_columns(),
            (std::vector<std::string>{"nlp", "iter", "objective", "primal_inf", "dual_inf", "step_length",
                                      "step_norm", "barrier_mu", "penalty", "qp_iterations", "wall_s", "cpu_s",
                                      "kkt_primal_inf", "kkt_dual_inf"}));
  // A figure the backend does not report (NaN) is an empty field; one meaning per column.
  const HistoryRow h{"(26)", IterationRecord{3, 123.25, 1e-7, kNaN, 0.5, 0.03, kNaN, 10.0, 4, 0.25, 0.125, 2e-7,
                                             kNaN, {}}};
  EXPECT_EQ(history_fields(h), (std::vector<std::string>{"(26)", "3", "123.25", "1e-07", "", "0.5", "0.03", "", "10",
                                                         "4", "0.25", "0.125", "2e-07", ""}));
  const HistoryRow inf{"(14)", IterationRecord{0, -2.0, kInfinity, 0.0, 0.0}};
  EXPECT_EQ(history_fields(inf)[3], "inf");
}

TEST(SuiteMetaJson, MetaCarriesTheMachineTheBuildAndTheMatrix) {
  const suite::Matrix m = suite::parse_matrix(
      "name = \"meta-test\"\nscenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"sqp\"]\ntimeout_s = 30\nrepeat = 2\n",
      "meta-test.toml");
  const Json j = suite::collect_meta(m, "throwbench suite meta-test.toml");
  for (const char* k : {"date", "command", "host", "cpu", "cores", "os", "compiler", "build", "libraries",
                        "debian_packages", "git", "matrix"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["command"], "throwbench suite meta-test.toml");
  // The build names its instruction set (cmake/Isa.cmake), and it is the one this code was compiled for.
  const std::string build = j["build"].get<std::string>();
  const std::size_t at = build.find(", instruction set ");
  ASSERT_NE(at, std::string::npos) << build;
  const std::string isa = build.substr(at + 18);
  EXPECT_TRUE(isa == "baseline" || isa == "x86-64-v3" || isa == "native") << build;
#if defined(__AVX2__) && defined(__FMA__)
  const bool compiled_for_v3 = true;
#else
  const bool compiled_for_v3 = false;
#endif
  if (isa != "native") {
    EXPECT_EQ(compiled_for_v3, isa == "x86-64-v3") << build;
  }
  EXPECT_GE(j["cores"].get<int>(), 1);
  EXPECT_EQ(j["date"].get<std::string>().size(), 20u) << j["date"];  // 2026-01-02T03:04:05Z
  EXPECT_EQ(j["date"].get<std::string>().back(), 'Z');
  const Json& mat = j["matrix"];
  EXPECT_EQ(mat["name"], "meta-test");
  EXPECT_EQ(mat["file"], "meta-test.toml");
  EXPECT_EQ(mat["text"], m.text);
  EXPECT_EQ(mat["backends"], Json::array({"ipopt", "sqp"}));
  EXPECT_EQ(mat["repeat"], 2);
  EXPECT_EQ(mat["timeout_s"], 30.0);
  EXPECT_EQ(mat["max_iter"], 3000);
  EXPECT_EQ(suite::command_output("printf 'a \\nb\\n'"), "a");
  EXPECT_EQ(suite::command_output("printf 'a\\nb\\n'", true), "a\nb\n");
  EXPECT_EQ(suite::command_output("exit 3"), "");
}

}  // namespace test_run_record
}  // namespace tb
