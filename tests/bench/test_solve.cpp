// `throwbench solve` and the pipeline it runs, on coarse versions of the paper scenarios (few intervals,
// so that every approach solves in seconds under the sanitizers). Paper-scale solves: test_solve_heavy.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cli/commands.hpp"
#include "bench/lib/output_results.hpp"
#include "bench/lib/pipeline.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/robot_dynamics.hpp"

namespace tb::test_solve {
namespace {

namespace fs = std::filesystem;

// A built-in scenario with a coarse grid: delta = 0.125 s (8 throwing, 10 stopping intervals).
Scenario coarse(const std::string& name, double goal) {
  Scenario s = load_scenario(name);
  s.delta = 0.125;
  s.goal = goal;
  return s;
}

// The exact flow of interval i of `motion` from its own knot under its own input and model, by a CVODES of
// the test's own at a tolerance 100x tighter than the validation's.
Vec6 exact_flow(const Scenario& s, const Trajectory& motion, int release, int i) {
  IntegratorOptions o;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  auto cvodes = create_integrator("cvodes", o);
  const RobotDynamics f(s.robot, i < release);
  const std::size_t k = static_cast<std::size_t>(i);
  Vec6 end;
  cvodes->step(f, motion.x[k], motion.u[k], motion.t[k + 1] - motion.t[k], end, nullptr);
  return end;
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("tb_test_solve_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The coarse paper-a2 scenario as a file (delta = 0.125 s).
std::string write_coarse_file(const fs::path& dir, const std::string& name, double goal) {
  std::string text = read(resolve_scenario_path(name));
  text.replace(text.find("delta = 0.025"), 13, "delta = 0.125");
  const auto g = text.find("goal     = ");
  text.replace(g, text.find('\n', g) - g, "goal     = " + std::to_string(goal));
  const fs::path p = dir / (name + "-coarse.toml");
  std::ofstream(p) << text;
  return p.string();
}

int solve_cli(const std::vector<std::string>& args, std::string* err = nullptr) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int rc = cli::run_solve(args);
  (void)::testing::internal::GetCapturedStdout();
  const std::string e = ::testing::internal::GetCapturedStderr();
  if (err) *err = e;
  return rc;
}

TEST(Pipeline, Approach2AssemblesAndValidatesTheMotion) {
  const Scenario s = coarse("paper-a2", 11.5);
  const PipelineResult r = run_pipeline(s, RunConfig{});
  ASSERT_EQ(r.status, Termination::kSuccess) << human_summary(r);
  ASSERT_EQ(r.nlps.size(), 1u);
  EXPECT_EQ(r.nlps[0].nlp, "(26)");
  EXPECT_EQ(r.nlps[0].num_variables, 9 * 18 + 6);
  EXPECT_EQ(r.release_index, 8);
  ASSERT_EQ(r.motion.x.size(), 19u);
  ASSERT_EQ(r.motion.u.size(), 18u);
  EXPECT_DOUBLE_EQ(r.motion.t.back(), 2.25);
  EXPECT_EQ(r.motion.x.front(), s.x_init);
  EXPECT_LT(r.motion.x.back().tail<3>().norm(), 1e-6);  // qd_N = 0
  // The verified KKT figures agree that the point is feasible and stationary.
  EXPECT_LT(r.nlps[0].verified.primal_inf, 1e-6);
  EXPECT_LE(r.nlps[0].verified.dual_inf, kVerifyFactor * 1e-6);
  EXPECT_TRUE(r.nlp_solved);
  // At delta = 0.125 s the RK4 plan is not the exact flow: interval 8 (the first unloaded one) ends 0.08
  // from its next knot (measured 8.2e-2), so the plan is not consistent.
  EXPECT_FALSE(r.plan_consistent);
  EXPECT_GT(r.validation.max_defect, 0.05);
  EXPECT_EQ(r.plan_check.rfind("max defect", 0), 0u) << r.plan_check;
  // The plan-consistency figures are those of each interval's exact flow from its knot, recomputed here:
  // the largest defect, the exact release state's landing error and the exact end speed.
  double defect = 0;
  for (int i = 0; i < 18; ++i)
    defect = std::max(defect, (exact_flow(s, r.motion, 8, i) - r.motion.x[static_cast<std::size_t>(i) + 1])
                                  .cwiseAbs()
                                  .maxCoeff());
  EXPECT_NEAR(r.validation.max_defect, defect, 1e-7);
  const double landing = std::abs(ballistic<double>(s.robot, exact_flow(s, r.motion, 8, 7)).x_land - 11.5);
  EXPECT_NEAR(r.validation.landing_error_exact_m, landing, 1e-7);
  EXPECT_NEAR(r.validation.final_speed_exact, exact_flow(s, r.motion, 8, 17).tail<3>().norm(), 1e-7);
  // Release: the planned release state lands at the goal (22d).
  EXPECT_NEAR(r.release.x_land, 11.5, 1e-6);
  EXPECT_NEAR(r.range, r.release.x_land - r.release.p0(0), 1e-12);
  EXPECT_GT(r.release.t_f, 0);
  // Validation ran with CVODES and sees a balanced plan within its bounds.
  EXPECT_TRUE(r.message.empty()) << r.message;
  EXPECT_TRUE(std::isfinite(r.validation.landing_error_m));
  EXPECT_GE(r.validation.min_margin_knots, -1e-6);
  EXPECT_TRUE(r.validation.knots_outside_support.empty());
  EXPECT_LT(r.validation.max_bound_violation, 1e-6);
  EXPECT_GT(r.motion_cost, 0);
  EXPECT_NEAR(r.motion_cost, r.nlps[0].summary.objective, 1e-6 * r.motion_cost);  // (26a) is the motion cost
  EXPECT_GT(r.nlps[0].integrator_stats.sens_evals, 0);
}

TEST(Pipeline, Approach1HandsTheReleaseStateToTheStoppingPhase) {
  const PipelineResult r = run_pipeline(coarse("paper-a1", 11.5), RunConfig{});
  ASSERT_EQ(r.status, Termination::kSuccess) << human_summary(r);
  ASSERT_EQ(r.nlps.size(), 2u);
  EXPECT_EQ(r.nlps[0].nlp, "(22)");
  EXPECT_EQ(r.nlps[1].nlp, "(24)");
  const Trajectory& t22 = r.nlps[0].trajectory;
  const Trajectory& t24 = r.nlps[1].trajectory;
  EXPECT_EQ(t24.x.front(), t22.x.back());  // x_rel: (24c)
  ASSERT_EQ(r.motion.x.size(), 19u);
  EXPECT_EQ(r.motion.x[8], t22.x.back());   // shared release knot
  EXPECT_EQ(r.motion.x[18], t24.x.back());
  EXPECT_EQ(r.motion.u[8], t24.u.front());
  EXPECT_DOUBLE_EQ(r.motion.t[18], 2.25);
  EXPECT_NEAR(r.release.x_land, 11.5, 1e-6);
}

// The next NLP of an approach follows the one verified rule, not the backend's word: the SQP stopped at its
// iteration limit on (22) at a point the rule calls solved (tol 1e-5: 10 iterations reach 6.5e-07 / 1.8e-06,
// within 10 x tol), so (24) is solved from it and the run is nlp_solved; its status stays the backend's word.
// Stopped earlier (6 iterations, not solved), (24) is not attempted.
TEST(Pipeline, TheNextNlpFollowsTheVerifiedRuleNotTheSolversWord) {
  RunConfig c;
  c.backend = "sqp";
  c.execute = false;
  c.solver.tol = 1e-5;
  c.solver.max_iter = 10;
  const PipelineResult r = run_pipeline(coarse("paper-a1", 11.5), c);
  ASSERT_EQ(r.nlps.size(), 2u) << human_summary(r);
  EXPECT_EQ(r.nlps[0].summary.status, Termination::kIterationLimit);
  EXPECT_TRUE(r.nlps[0].success);
  EXPECT_TRUE(r.nlps[1].success) << human_summary(r);
  EXPECT_TRUE(r.nlp_solved);
  EXPECT_EQ(r.status, Termination::kIterationLimit);
  c.solver.max_iter = 6;
  const PipelineResult early = run_pipeline(coarse("paper-a1", 11.5), c);
  ASSERT_EQ(early.nlps.size(), 1u) << human_summary(early);
  EXPECT_FALSE(early.nlps[0].success);
  EXPECT_FALSE(early.nlp_solved);
  // (26a)'s cost is of the whole motion: none without the stopping phase
  EXPECT_TRUE(std::isfinite(r.motion_cost));
  EXPECT_TRUE(std::isnan(early.motion_cost));
}

TEST(Pipeline, Approach0SolvesThreeNlps) {
  // Approach 0 is fragile (the paper's point): (14)'s kinematic release state ignores the dynamics, and
  // (18) cannot reach every such state in T_t. On this coarse grid 11.1 m is infeasible for (18), 11.2 to
  // 11.4 m solve.
  const PipelineResult r = run_pipeline(coarse("paper-a0", 11.3), RunConfig{});
  ASSERT_EQ(r.status, Termination::kSuccess) << human_summary(r);
  ASSERT_EQ(r.nlps.size(), 3u);
  EXPECT_EQ(r.nlps[0].nlp, "(14)");
  EXPECT_EQ(r.nlps[0].num_variables, 6);
  const Vec6 x_rel = r.nlps[0].trajectory.x.front();
  EXPECT_LE(x_rel(0), 10.0 - 0.3 + 1e-8);  // (14)'s x_b <= 10 - d_b/2
  EXPECT_NEAR(ballistic<double>(r.scenario.robot, x_rel).x_land, 11.3, 1e-6);
  EXPECT_LT((r.nlps[1].trajectory.x.back() - x_rel).norm(), 1e-9);  // (18d)
  EXPECT_EQ(r.nlps[2].trajectory.x.front(), r.nlps[1].trajectory.x.back());
  EXPECT_LT((r.motion.x[8] - x_rel).norm(), 1e-9);
  EXPECT_NEAR(r.release.x_land, 11.3, 1e-6);
}

// The other half of the chain rule: a backend that says success at a point the rule does not call solved (its
// start) does not feed the next NLP.
TEST(Pipeline, AnUnverifiedSuccessDoesNotFeedTheNextNlp) {
  struct SaysSuccessAtTheStart final : Solver {
    std::string name() const override { return "says-success"; }
    std::string linear_solver(const BackendOptions&) const override { return "none"; }
    SolveSummary solve(Nlp& nlp, const SolverOptions& o) override {
      SolveSummary s;
      s.backend = name();
      s.status = Termination::kSuccess;
      s.w.resize(nlp.num_variables());
      if (o.w0.size() == nlp.num_variables()) s.w = o.w0;
      else nlp.initial_point(s.w);
      return s;
    }
  };
  RunConfig c;
  c.make_solver = [] { return std::make_unique<SaysSuccessAtTheStart>(); };
  const PipelineResult r = run_pipeline(coarse("paper-a1", 11.5), c);
  ASSERT_EQ(r.nlps.size(), 1u);
  EXPECT_EQ(r.nlps[0].summary.status, Termination::kSuccess);
  EXPECT_FALSE(r.nlps[0].success);
  EXPECT_FALSE(r.nlp_solved);
  EXPECT_EQ(r.status, Termination::kSuccess);  // the backend's word, beside the verdict
}

// A backend that says success and returns no point solved nothing: the run says so, the status is not
// success, and nothing is judged solved (the start only stands in for the figures).
TEST(Pipeline, ABackendThatReturnsNoPointSolvedNothing) {
  struct NoPoint final : Solver {
    std::string name() const override { return "no-point"; }
    std::string linear_solver(const BackendOptions&) const override { return "none"; }
    SolveSummary solve(Nlp&, const SolverOptions&) override {
      SolveSummary s;
      s.backend = name();
      s.status = Termination::kSuccess;
      return s;
    }
  };
  RunConfig c;
  c.make_solver = [] { return std::make_unique<NoPoint>(); };
  const PipelineResult r = run_pipeline(coarse("paper-a1", 11.5), c);
  ASSERT_EQ(r.nlps.size(), 1u);  // (24) is not built from nothing
  EXPECT_EQ(r.nlps[0].summary.status, Termination::kNumericalTrouble);
  EXPECT_FALSE(r.nlps[0].success);
  EXPECT_FALSE(r.nlp_solved);
  EXPECT_NE(r.message.find("the backend returned no point for (22)"), std::string::npos) << r.message;
}

TEST(Pipeline, WarmStartFromItsOwnSolutionTakesFewIterations) {
  const Scenario s = coarse("paper-a2", 11.5);
  const PipelineResult cold = run_pipeline(s, RunConfig{});
  ASSERT_EQ(cold.status, Termination::kSuccess);
  RunConfig warm;
  warm.warm_start = {cold.nlps[0].summary};
  const PipelineResult w = run_pipeline(s, warm);
  ASSERT_EQ(w.status, Termination::kSuccess);
  EXPECT_LT(w.nlps[0].summary.iterations, cold.nlps[0].summary.iterations);
  EXPECT_NEAR(w.nlps[0].summary.objective, cold.nlps[0].summary.objective, 1e-4 * cold.nlps[0].summary.objective);
  // Wrong sizes are bad input.
  RunConfig bad;
  bad.warm_start = {cold.nlps[0].summary, cold.nlps[0].summary};
  EXPECT_THROW(run_pipeline(s, bad), std::invalid_argument);
}

// The count in the SQP's message "... steering N, ..." (backends/sqp/sqp_run.cpp).
int steering_count(const SolveSummary& s) {
  const std::size_t at = s.message.find("steering ");
  return at == std::string::npos ? -1 : std::stoi(s.message.substr(at + 9));
}

TEST(Pipeline, SqpSteersOnlyWhereTheStepLeavesMoreThanATenthOfThetaElastic) {
  // paper-a2-torque70 at delta 0.125: with steering_fraction = 0 the SQP steers (a feasibility QP, and the QP
  // again at ten times the weight where that is needed) in five iterations, most of whose steps leave under a
  // tenth of theta elastic; at the default it steers once. The paths differ after the first skipped steering
  // and end at the same optimum.
  Scenario s = load_scenario("paper-a2-torque70");
  s.delta = 0.125;
  RunConfig every;
  every.backend = "sqp";
  every.solver.backend = {{"steering_fraction", "0"}};
  RunConfig tenth;
  tenth.backend = "sqp";
  const PipelineResult a = run_pipeline(s, every), b = run_pipeline(s, tenth);
  ASSERT_EQ(a.status, Termination::kSuccess) << human_summary(a);
  ASSERT_EQ(b.status, Termination::kSuccess) << human_summary(b);
  const SolveSummary &sa = a.nlps[0].summary, &sb = b.nlps[0].summary;
  EXPECT_GE(steering_count(sa), 4) << sa.message;
  EXPECT_LE(steering_count(sb), 1) << sb.message;
  EXPECT_NEAR(sb.objective, sa.objective, 1e-8 * sa.objective);
}

TEST(Pipeline, BadConfigurationThrowsAndFailedSolvesAreStatuses) {
  const Scenario s = coarse("paper-a2", 11.5);
  RunConfig c;
  c.backend = "nope";
  EXPECT_THROW(run_pipeline(s, c), std::invalid_argument);
  c = RunConfig{};
  c.integrator = "euler";
  EXPECT_THROW(run_pipeline(s, c), std::invalid_argument);
  c = RunConfig{};
  c.solver.tol = -1;
  EXPECT_THROW(run_pipeline(s, c), std::invalid_argument);
  c = RunConfig{};
  c.goal = 5.0;  // behind the robot
  EXPECT_THROW(run_pipeline(s, c), std::invalid_argument);

  c = RunConfig{};
  c.solver.max_iter = 2;
  const PipelineResult r = run_pipeline(s, c);
  EXPECT_EQ(r.status, Termination::kIterationLimit);
  EXPECT_EQ(r.motion.x.size(), 19u);  // the returned point is still the motion
}

TEST(Pipeline, CvodesUsesAQuasiNewtonHessian) {
  RunConfig c;
  c.integrator = "cvodes";
  const PipelineResult r = run_pipeline(coarse("paper-a2", 11.0), c);
  EXPECT_EQ(r.hessian_given, HessianMode::kExact);   // asked for
  EXPECT_EQ(r.hessian_used, HessianMode::kQuasiNewton);  // CVODES gives no second derivatives
  EXPECT_EQ(r.nlps[0].summary.evals.hess, 0);
  EXPECT_EQ(r.status, Termination::kSuccess) << human_summary(r);
}

TEST(SolveCli, HelpAndBadInput) {
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(cli::run_solve({"--help"}), 0);
  const std::string help = ::testing::internal::GetCapturedStdout();
  for (const char* opt : {"--scenario", "--goal", "--backend", "--integrator", "--hessian", "--tol", "--max-iter",
                          "--time-limit", "--out"})
    EXPECT_NE(help.find(opt), std::string::npos) << opt;
  EXPECT_NE(help.find("1e-06"), std::string::npos) << "documents the default tolerance";

  std::string err;
  EXPECT_EQ(solve_cli({}, &err), 2);
  EXPECT_NE(err.find("--scenario"), std::string::npos) << err;
  EXPECT_EQ(solve_cli({"--scenario", "no-such-scenario"}, &err), 2);
  EXPECT_NE(err.find("no-such-scenario: no such scenario"), std::string::npos) << err;
  EXPECT_EQ(solve_cli({"--scenario", "paper-a2", "--backend", "cplex"}, &err), 2);
  EXPECT_NE(err.find("--backend"), std::string::npos) << err;
  EXPECT_EQ(solve_cli({"--scenario", "paper-a2", "--tol", "-1"}, &err), 2);
  EXPECT_NE(err.find("--tol"), std::string::npos) << err;
  EXPECT_EQ(solve_cli({"--scenario", "paper-a2", "--goal", "3"}, &err), 2);
  EXPECT_NE(err.find("--goal: 3 m is behind the robot"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;

  TempDir dir("bad");
  const fs::path bad = dir.path() / "broken.toml";
  std::string text = read(resolve_scenario_path("paper-a2"));
  text.replace(text.find("rho "), 4, "rhoo ");
  std::ofstream(bad) << text;
  EXPECT_EQ(solve_cli({"--scenario", bad.string()}, &err), 2);
  EXPECT_EQ(err.rfind("throwbench solve: " + bad.string() + ": rhoo: unknown key", 0), 0u) << err;
}

TEST(SolveCli, WritesTheThreeFilesWithTheDocumentedColumns) {
  TempDir dir("files");
  const std::string scenario = write_coarse_file(dir.path(), "paper-a2", 11.5);
  const fs::path out = dir.path() / "out";
  // Solved, but the coarse plan is not consistent (Pipeline.Approach2AssemblesAndValidatesTheMotion): exit 3.
  ASSERT_EQ(solve_cli({"--scenario", scenario, "--out", out.string()}), 3);

  const std::vector<std::string> traj = lines(read(out / "trajectory.csv"));
  ASSERT_EQ(traj.size(), 1u + 19u);
  EXPECT_EQ(traj[0], "t,phase,x_b,q1,q2,x_b_dot,q1_dot,q2_dot,u_w,u1,u2,lambda_z,lambda_theta,mu_r,mu_f,zmp");
  for (std::size_t i = 1; i < traj.size(); ++i) ASSERT_EQ(split(traj[i]).size(), 16u) << traj[i];
  EXPECT_EQ(split(traj[1])[1], "throwing");
  EXPECT_EQ(split(traj[9])[1], "stopping");  // knot 8 = the release knot: unloaded from here on
  const std::vector<std::string> last = split(traj.back());
  EXPECT_EQ(last[0], "2.25");
  for (std::size_t c = 8; c < 16; ++c) EXPECT_EQ(last[c], "") << c;
  // lambda_z at the first knot: close to the loaded weight (the robot starts at rest).
  EXPECT_NEAR(std::stod(split(traj[1])[11]), 58.0 * 9.81, 0.2 * 58.0 * 9.81);

  const nlohmann::json j = nlohmann::json::parse(read(out / "summary.json"));
  for (const char* key : {"scenario", "goal", "backend", "integrator", "hessian", "status", "objective", "iterations",
                          "wall_s", "cpu_s", "f_evals", "grad_evals", "con_evals", "jac_evals", "hess_evals",
                          "release_index", "release_position", "release_velocity", "flight_time", "landing_x", "range",
                          "validation", "nlps"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"landing_error_m", "min_margin_knots", "min_margin_fine", "zmp_min_knots", "zmp_max_knots",
                          "zmp_min_fine", "zmp_max_fine", "max_bound_violation", "final_speed",
                          "knots_outside_support", "max_defect", "min_margin_interval", "min_lambda_z_interval",
                          "landing_error_exact_m", "final_speed_exact", "intervals_outside_support",
                          "resim_state_diff", "resim_margin_diff", "resim_landing_diff"})
    EXPECT_TRUE(j["validation"].contains(key)) << key;
  EXPECT_EQ(j["scenario"], "paper-a2-coarse");
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["nlps"][0]["status"], "success");
  // nlp_solved: the pipeline's own measurement within 10 x tol; success needs plan_consistent too
  EXPECT_EQ(j["nlp_solved"], true);
  EXPECT_EQ(j["plan_consistent"], false);
  EXPECT_EQ(j["success"], false);
  // Solved, so executed in MuJoCo (--execute on by default): the verdict and its figures are recorded.
  ASSERT_TRUE(j["executable"].is_boolean());
  for (const char* key : {"check", "landing_error_m", "min_support_force", "tracking_torque_max", "end_speed", "sensitivity"})
    EXPECT_TRUE(j["execution"].contains(key)) << key;
  EXPECT_GT(j["execution"]["sensitivity"].get<double>(), 1.0);  // the landing point moves with every knot's state
  EXPECT_EQ(j["plan_check"].get<std::string>().rfind("max defect", 0), 0u);
  EXPECT_EQ(j["nlps"][0]["success"], true);
  EXPECT_LE(j["nlps"][0]["verified"]["primal_inf"].get<double>(), kVerifyFactor * 1e-6);
  EXPECT_LE(j["nlps"][0]["verified"]["dual_inf"].get<double>(), kVerifyFactor * 1e-6);
  EXPECT_EQ(j["backend"], "ipopt");
  EXPECT_EQ(j["integrator"], "rk4");
  EXPECT_EQ(j["hessian"], "exact");
  EXPECT_EQ(j["release_index"], 8);
  EXPECT_NEAR(j["landing_x"].get<double>(), 11.5, 1e-6);
  EXPECT_DOUBLE_EQ(j["goal"].get<double>(), 11.5);

  const std::vector<std::string> hist = lines(read(out / "history.csv"));
  ASSERT_GE(hist.size(), 3u);
  EXPECT_EQ(hist[0],
            "nlp,iter,objective,primal_inf,dual_inf,step_length,step_norm,barrier_mu,penalty,qp_iterations,wall_s,cpu_s,"
            "kkt_primal_inf,kkt_dual_inf");
  EXPECT_EQ(split(hist[1])[0], "(26)");
  EXPECT_EQ(split(hist[1]).size(), 14u);
  // Every iterate measured by the verified rule, in time order; the last one is the returned point.
  double last_wall = 0;
  for (std::size_t k = 1; k < hist.size(); ++k) {
    const std::vector<std::string> f = split(hist[k]);
    ASSERT_EQ(f.size(), 14u) << hist[k];
    EXPECT_GE(std::stod(f[10]), last_wall);
    last_wall = std::stod(f[10]);
    EXPECT_GE(std::stod(f[11]), 0.0);
    EXPECT_NE(f[12], "") << hist[k];
    EXPECT_NE(f[13], "") << hist[k];
  }
  // The last iterate passes the rule nlp_solved applied to the returned point (Ipopt's returned point is that
  // iterate projected into the original bounds, so the two measures differ in their last digits).
  EXPECT_LE(std::stod(split(hist.back())[12]), kVerifyFactor * 1e-6);
  EXPECT_LE(std::stod(split(hist.back())[13]), kVerifyFactor * 1e-6);
  EXPECT_GT(std::stod(split(hist[1])[12]), kVerifyFactor * 1e-6);  // the start point is not a solution
  // Ipopt: a step length, a barrier parameter and the step norm of its iterates mapped back; no penalty.
  EXPECT_NE(split(hist[2])[5], "");
  EXPECT_GT(std::stod(split(hist[2])[6]), 0.0);
  EXPECT_GT(std::stod(split(hist[2])[7]), 0.0);
  EXPECT_EQ(split(hist[2])[8], "");
}

TEST(SolveCli, AFailedSolveExitsOneAndStillWritesFiles) {
  TempDir dir("fail");
  const std::string scenario = write_coarse_file(dir.path(), "paper-a2", 11.5);
  const fs::path out = dir.path() / "out";
  ASSERT_EQ(solve_cli({"--scenario", scenario, "--out", out.string(), "--max-iter", "1", "--goal", "11.6"}), 1);
  const nlohmann::json j = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(j["status"], "iteration_limit");
  EXPECT_EQ(j["success"], false);  // one iteration from rest: neither feasible nor stationary
  EXPECT_DOUBLE_EQ(j["goal"].get<double>(), 11.6);
  EXPECT_EQ(lines(read(out / "trajectory.csv")).size(), 20u);
  EXPECT_TRUE(fs::exists(out / "history.csv"));
}

}  // namespace
}  // namespace tb::test_solve
