// A backend's own options (backends/nlp/backend_options.hpp, Solver::check_options): declared names, types
// and ranges for sqp and slsqp, Ipopt's own registry for ipopt; refused by name, recorded in canonical text,
// applied in the solve, and the settings that differ from the solver's default.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "backends/factory/factory.hpp"
#include "classic_problems.hpp"

namespace tb::test_backend_options {

// The message of the std::invalid_argument that check_options throws ("" when it throws none).
std::string refusal(const std::string& backend, const BackendOptions& options) {
  try {
    (void)create_solver(backend)->check_options(options);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BackendOptions, CanonicalTextInKeyOrder) {
  EXPECT_EQ(options_text({}), "");
  EXPECT_EQ(options_text({{"b", "2"}, {"a", "x"}}), "a=x;b=2");
  EXPECT_EQ(format_number(1e-3), "0.001");
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(1e-10), "1e-10");
  const BackendOptions sqp = create_solver("sqp")->check_options({{"backtrack", "2.5e-1"}, {"steering", "no"}});
  EXPECT_EQ(options_text(sqp), "backtrack=0.25;steering=false");
  const BackendOptions slsqp = create_solver("slsqp")->check_options({{"max_restarts", "2"}, {"restart_scaling", "off"}});
  EXPECT_EQ(options_text(slsqp), "max_restarts=2;restart_scaling=off");
}

TEST(BackendOptions, DeclaredOptionsRefuseUnknownNamesAndBadValuesByName) {
  EXPECT_EQ(refusal("sqp", {{"backtrack", "0.25"}}), "");
  std::string e = refusal("sqp", {{"no_such", "1"}});
  EXPECT_EQ(e.rfind("sqp.no_such: unknown option (known: backtrack,", 0), 0u) << e;
  e = refusal("sqp", {{"backtrack", "2"}});
  EXPECT_EQ(e, "sqp.backtrack: must be a number in [0.01, 0.99] (got '2')");
  e = refusal("sqp", {{"qp_max_iter", "1.5"}});
  EXPECT_EQ(e, "sqp.qp_max_iter: must be an integer in [1, 10000] (got '1.5')");
  e = refusal("sqp", {{"steering", "maybe"}});
  EXPECT_EQ(e, "sqp.steering: must be true or false (got 'maybe')");
  // above 0.4 an unsteered step could be a sign of inconsistency (sqp::kSteeringFractionMax)
  e = refusal("sqp", {{"steering_fraction", "0.5"}});
  EXPECT_EQ(e, "sqp.steering_fraction: must be a number in [0, 0.4] (got '0.5')");
  e = refusal("slsqp", {{"restart_scaling", "bb"}});
  EXPECT_EQ(e, "slsqp.restart_scaling: must be one of off, rayleigh, shanno_phua (got 'bb')");
  e = refusal("slsqp", {{"ftol", "nan"}});
  EXPECT_EQ(e, "slsqp.ftol: must be a number in [0, 0.01] (got 'nan')");
  e = refusal("sqp", {{"nu_qp_factor", "1e13"}});
  EXPECT_EQ(e, "sqp.nu_qp_factor: must be a number in [1, 1e+12] (got '1e13')");
}

TEST(BackendOptions, IpoptChecksByItsOwnRegistry) {
  const BackendOptions ok =
      create_solver("ipopt")->check_options({{"mu_strategy", "monotone"}, {"bound_push", "1e-1"}, {"acceptable_iter", "5"}});
  EXPECT_EQ(options_text(ok), "acceptable_iter=5;bound_push=0.1;mu_strategy=monotone");
  EXPECT_EQ(refusal("ipopt", {{"no_such_option", "1"}}), "ipopt.no_such_option: unknown Ipopt option (Ipopt 3.11.9)");
  std::string e = refusal("ipopt", {{"mu_strategy", "fast"}});
  EXPECT_EQ(e.rfind("ipopt.mu_strategy: must be one of ", 0), 0u) << e;
  EXPECT_NE(e.find("monotone"), std::string::npos) << e;
  e = refusal("ipopt", {{"bound_push", "-1"}});
  EXPECT_EQ(e.rfind("ipopt.bound_push: must be a number > 0", 0), 0u) << e;
  e = refusal("ipopt", {{"acceptable_iter", "x"}});
  EXPECT_EQ(e.rfind("ipopt.acceptable_iter: must be an integer >= 0", 0), 0u) << e;
  // What the common options set is not an Ipopt option here.
  for (const char* k : {"tol", "max_iter", "hessian_approximation", "print_level"}) {
    e = refusal("ipopt", {{k, "1"}});
    EXPECT_EQ(e.rfind(std::string("ipopt.") + k + ": set by", 0), 0u) << e;
  }
}

// An option refused inside a solve (a caller that skipped the check) ends it as invalid input, naming it.
TEST(BackendOptions, RefusedInTheSolveAsInvalidInput) {
  for (const std::string b : {"ipopt", "sqp", "slsqp"}) {
    auto p = testing::hs035();
    SolverOptions o;
    o.backend = {{"no_such", "1"}};
    const SolveSummary s = create_solver(b)->solve(*p, o);
    EXPECT_EQ(s.status, Termination::kInvalidInput) << b;
    EXPECT_NE(s.message.find(b + ".no_such"), std::string::npos) << s.message;
  }
}

// The options take effect: Ipopt's iterate 0 is the start point pushed bound_push inside its bounds, so
// the first recorded objective is f(bound_push, bound_push, bound_push) of hs035 started at its bounds.
TEST(BackendOptions, IpoptOptionTakesEffect) {
  auto p = testing::hs035();
  p->w0.setZero();
  for (const double push : {0.01, 0.1}) {
    SolverOptions o;
    o.backend = {{"bound_push", format_number(push)}};
    const SolveSummary s = create_solver("ipopt")->solve(*p, o);
    ASSERT_FALSE(s.history.empty());
    const Eigen::VectorXd x = Eigen::VectorXd::Constant(3, push);
    EXPECT_NEAR(s.history.front().objective, p->f(x), 1e-6) << push;
    EXPECT_EQ(s.status, Termination::kSuccess);
  }
}

// The SQP's options take effect: one QP iteration is too few for hs035's first QP.
TEST(BackendOptions, SqpOptionTakesEffect) {
  auto p = testing::hs035();
  SolverOptions o;
  EXPECT_EQ(create_solver("sqp")->solve(*p, o).status, Termination::kSuccess);
  o.backend = {{"qp_max_iter", "1"}, {"qp_predict_active_set", "false"}};
  const SolveSummary s = create_solver("sqp")->solve(*p, o);
  // the QP stops at its one iteration (and at each of its 3 retries): the step cannot be computed
  EXPECT_EQ(s.status, Termination::kNumericalTrouble) << s.message;
  EXPECT_EQ(s.native_status, "qp_failure");
  EXPECT_EQ(s.message.rfind("QP subproblem: iteration_limit, QP iteration limit;", 0), 0u) << s.message;
  EXPECT_NE(s.message.find("qp iterations 4,"), std::string::npos) << s.message;
}

// Every iteration record goes to SolverOptions::on_iteration as well as to the history.
TEST(BackendOptions, EveryIterationReachesTheObserver) {
  for (const std::string b : {"ipopt", "sqp", "slsqp"}) {
    auto p = testing::hs035();
    SolverOptions o;
    int calls = 0;
    double last_objective = 0;
    o.on_iteration = [&](const IterationRecord& r) {
      ++calls;
      last_objective = r.objective;
    };
    const SolveSummary s = create_solver(b)->solve(*p, o);
    ASSERT_FALSE(s.history.empty()) << b;
    EXPECT_EQ(calls, static_cast<int>(s.history.size())) << b;
    EXPECT_EQ(last_objective, s.history.back().objective) << b;
  }
}

const OptionSetting* find(const std::vector<OptionSetting>& v, const std::string& name) {
  const auto it = std::find_if(v.begin(), v.end(), [&](const OptionSetting& s) { return s.name == name; });
  return it == v.end() ? nullptr : &*it;
}

TEST(BackendOptions, SettingsThatDifferFromTheSolversDefault) {
  SolverOptions o;
  o.backend = {{"mu_strategy", "monotone"}, {"bound_push", "0.1"}};
  const std::vector<OptionSetting> ip = create_solver("ipopt")->non_default_settings(o);
  // Ipopt's own defaults: tol 1e-8, mu_strategy monotone, bound_push 0.01, acceptable_iter 15.
  const OptionSetting* tol = find(ip, "tol");
  ASSERT_NE(tol, nullptr);
  EXPECT_EQ(tol->value, "1e-06");
  EXPECT_EQ(tol->set_by, "throwbench");
  EXPECT_EQ(find(ip, "mu_strategy"), nullptr);  // the user's monotone is Ipopt's default
  const OptionSetting* push = find(ip, "bound_push");
  ASSERT_NE(push, nullptr);
  EXPECT_EQ(push->value, "0.1");
  EXPECT_EQ(push->set_by, "user");
  EXPECT_NE(find(ip, "acceptable_iter"), nullptr);
  EXPECT_EQ(find(ip, "print_level"), nullptr);  // output only
  EXPECT_EQ(find(ip, "hessian_approximation"), nullptr);
  o.hessian = HessianMode::kQuasiNewton;
  EXPECT_NE(find(create_solver("ipopt")->non_default_settings(o), "hessian_approximation"), nullptr);

  SolverOptions s;
  s.backend = {{"backtrack", "0.25"}, {"steering", "true"}};
  const std::vector<OptionSetting> sq = create_solver("sqp")->non_default_settings(s);
  ASSERT_EQ(sq.size(), 1u);  // steering = true is the default
  EXPECT_EQ(sq[0].name, "backtrack");
  EXPECT_EQ(sq[0].default_value, "0.5");
  EXPECT_EQ(create_solver("ipopt")->linear_solver({}), "MUMPS (Ipopt's linear_solver = mumps)");
  EXPECT_NE(create_solver("sqp")->linear_solver({}).find("LDL"), std::string::npos);
}

}  // namespace tb::test_backend_options
