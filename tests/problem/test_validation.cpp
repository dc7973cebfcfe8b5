#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "integrators/integrator.hpp"
#include "integrators/rk4.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/robot_dynamics.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/validation.hpp"

namespace tb::test_validation {
namespace {

// Gravity-compensating input at rest: E u = m, so qdd_r = 0 (eq. 5).
Vec3 holding_torques(const RobotParams& p, const Vec6& x, bool loaded) {
  const GroundDynamics<double> gd = ground_dynamics<double>(p, x, Vec3::Zero().eval(), loaded);
  return Vec3(gd.m(0) * p.r_w, gd.m(1), gd.m(2));
}

// The whole paper-a2 motion held at rest at x_init with holding torques (loaded before the release knot).
Trajectory resting_motion(const Scenario& s) {
  Trajectory t;
  const int N = s.N_t() + s.N_s();
  for (int i = 0; i <= N; ++i) {
    t.t.push_back(i * s.delta);
    t.x.push_back(s.x_init);
    if (i < N) t.u.push_back(holding_torques(s.robot, s.x_init, i < s.N_t()));
  }
  return t;
}

// Static margins from the centre of mass alone: at rest the ZMP is below the CoM, lambda_z is the weight,
// lambda_theta = lambda_z (x_com - x_b) (spec section 4).
double static_margin(const Scenario& s, bool loaded) {
  const RobotParams& p = s.robot;
  const double lz = p.total_mass(loaded) * p.g;
  const Vec5 q = full_q<double>(s.x_init.head<3>().eval());
  const double zmp = center_of_mass<double>(p, q, loaded)(0) - s.x_init(0);
  return std::min(lz * (zmp - p.p_r), lz * (p.p_f - zmp));
}

class Validate : public ::testing::Test {
 protected:
  void SetUp() override {
    s = load_scenario("paper-a2");
    // The ball dropped from rest lands below the end effector: make that the goal.
    s.goal = ee_position<double>(s.robot, s.x_init.head<3>().eval())(0);
    traj = resting_motion(s);
  }
  Scenario s;
  Trajectory traj;
  Rk4Integrator rk4{1};  // one RK4 step per fine-grid step (delta / 10): cheap, accurate enough here
};

TEST_F(Validate, RestWithHoldingTorques) {
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  EXPECT_NEAR(v.landing_error_m, 0.0, 1e-12);
  const double expected = std::min(static_margin(s, true), static_margin(s, false));
  EXPECT_GT(expected, 10.0);  // the default robot stands well inside its support
  EXPECT_NEAR(v.min_margin_knots, expected, 1e-9);
  EXPECT_NEAR(v.min_margin_fine, expected, 1e-9);
  const Vec5 q = full_q<double>(s.x_init.head<3>().eval());
  const double zl = center_of_mass<double>(s.robot, q, true)(0) - s.x_init(0);
  const double zu = center_of_mass<double>(s.robot, q, false)(0) - s.x_init(0);
  EXPECT_NEAR(v.zmp_min_knots, std::min(zl, zu), 1e-12);
  EXPECT_NEAR(v.zmp_max_knots, std::max(zl, zu), 1e-12);
  EXPECT_NEAR(v.zmp_min_fine, std::min(zl, zu), 1e-12);
  EXPECT_NEAR(v.zmp_max_fine, std::max(zl, zu), 1e-12);
  EXPECT_EQ(v.max_bound_violation, 0.0);
  EXPECT_NEAR(v.final_speed, 0.0, 1e-12);
  EXPECT_NEAR(v.max_resim_deviation, 0.0, 1e-12);
  EXPECT_TRUE(v.knots_outside_support.empty());
  // Each interval's flow from its knot stays at rest too: no defect, the same margins, nothing outside.
  EXPECT_NEAR(v.max_defect, 0.0, 1e-12);
  EXPECT_NEAR(v.min_margin_interval, expected, 1e-9);
  EXPECT_NEAR(v.min_lambda_z_interval, s.robot.total_mass(false) * s.robot.g, 1e-9);
  EXPECT_NEAR(v.zmp_min_interval, std::min(zl, zu), 1e-12);
  EXPECT_EQ(v.max_rel_bound_violation_interval, 0.0);
  EXPECT_EQ(v.bound_violation_variable, -1);
  EXPECT_NEAR(v.landing_error_exact_m, 0.0, 1e-12);
  EXPECT_NEAR(v.final_speed_exact, 0.0, 1e-12);
  EXPECT_TRUE(v.intervals_outside_support.empty());
  // No second integrator: its accuracy is unknown, so the plan is not consistent.
  EXPECT_TRUE(std::isnan(v.resim_state_diff));
  EXPECT_EQ(plan_inconsistency(v).rfind("re-simulation accuracy (states) nan", 0), 0u) << plan_inconsistency(v);
}

TEST_F(Validate, RestIsConsistentWithASecondIntegrator) {
  Rk4Integrator check{2};
  const Validation v = validate_plan(s, traj, s.N_t(), rk4, &check);
  EXPECT_NEAR(v.resim_state_diff, 0.0, 1e-12);
  EXPECT_NEAR(v.resim_margin_diff, 0.0, 1e-9);
  EXPECT_NEAR(v.resim_landing_diff, 0.0, 1e-12);
  EXPECT_TRUE(plan_consistent(v)) << plan_inconsistency(v);
}

TEST_F(Validate, APerturbedKnotFailsOnItsDefect) {
  // Knot 20's q1 off by 0.05 rad: interval 19 (at rest) ends 0.05 from it; interval 20 starts there and,
  // at rest under the holding torques of x_init, ends about 0.05 from knot 21.
  traj.x[20](1) += 0.05;
  Rk4Integrator check{2};
  const Validation v = validate_plan(s, traj, s.N_t(), rk4, &check);
  EXPECT_NEAR(v.max_defect, 0.05, 5e-3);
  EXPECT_TRUE(v.max_defect_interval == 19 || v.max_defect_interval == 20) << v.max_defect_interval;
  EXPECT_FALSE(plan_consistent(v));
  EXPECT_EQ(plan_inconsistency(v).rfind("max defect", 0), 0u) << plan_inconsistency(v);
  // The open-loop replay never sees knot 20's state, only its deviation from it.
  EXPECT_NEAR(v.max_resim_deviation, 0.05, 1e-12);
}

TEST_F(Validate, TheFineGridIncludesTheIntervalEnd) {
  // One input of the last throwing interval drives the arm hard: the grid reaches the interval's end under
  // that input (its margin counts), and the exact release state (that end) misses the goal.
  const std::size_t i = static_cast<std::size_t>(s.N_t() - 1);
  traj.u[i](1) += 30.0;
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  // Independently: the flow over the whole interval, one RK4 with 10 substeps, its end's margin.
  const RobotDynamics loaded(s.robot, true);
  Rk4Integrator whole{10};
  Vec6 end;
  whole.step(loaded, traj.x[i], traj.u[i], s.delta, end, nullptr);
  const Vec2 b = balance_margins<double>(s.robot, end, traj.u[i], true);
  EXPECT_NEAR(v.max_defect, (end - traj.x[i + 1]).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(v.max_defect_interval, s.N_t() - 1);
  EXPECT_LE(v.min_margin_interval, std::min(b(0), b(1)) + 1e-9);
  EXPECT_NEAR(v.landing_error_exact_m, std::abs(ballistic<double>(s.robot, end).x_land - s.goal), 1e-9);
  EXPECT_GT(v.landing_error_exact_m, 1e-3);
}

TEST_F(Validate, LandingErrorIsOfTheResimulatedReleaseState) {
  s.goal += 0.5;
  // A planned release state that claims a throw: the re-simulation stays at rest and ignores it.
  traj.x[static_cast<std::size_t>(s.N_t())].tail<3>() << 0.5, 2.0, 2.0;
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  EXPECT_NEAR(v.landing_error_m, 0.5, 1e-12);
  EXPECT_NEAR(v.max_resim_deviation, 2.0, 1e-12);
}

TEST_F(Validate, WrongModelBreaksTheRest) {
  // Holding torques of the unloaded robot while the ball is still held: the arm sags, so the
  // re-simulation moves away from the planned (resting) knots and does not end at rest.
  for (int i = 0; i < s.N_t(); ++i) traj.u[static_cast<std::size_t>(i)] = holding_torques(s.robot, s.x_init, false);
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  EXPECT_GT(v.max_resim_deviation, 0.01);
  EXPECT_GT(v.final_speed, 0.01);
  EXPECT_GT(v.landing_error_m, 1e-3);
}

TEST_F(Validate, BoundViolationAndKnotsOutsideTheSupport) {
  traj.u[3](1) = 39.0 + 2.5;                 // u1 above (28c) by 2.5 N m
  traj.x[7](4) = -5.0 - 0.25;                // q1_dot below (28b) by 0.25 rad/s
  traj.u[60](1) = traj.u[60](1) + 300.0;     // a huge shoulder torque tips the base (stopping phase)
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  EXPECT_DOUBLE_EQ(v.max_bound_violation, traj.u[60](1) - 39.0);
  // Independently: which knots have a ZMP outside [p_r, p_f]?
  std::vector<int> outside;
  for (int i = 0; i < static_cast<int>(traj.u.size()); ++i) {
    const auto gd = ground_dynamics<double>(s.robot, traj.x[static_cast<std::size_t>(i)],
                                            traj.u[static_cast<std::size_t>(i)], i < s.N_t());
    const double z = gd.lambda(1) / gd.lambda(0);
    if (gd.lambda(0) <= 0 || z < s.robot.p_r || z > s.robot.p_f) outside.push_back(i);
  }
  ASSERT_FALSE(outside.empty());
  EXPECT_EQ(v.knots_outside_support, outside);
  EXPECT_LT(v.min_margin_knots, 0.0);
}

TEST_F(Validate, TheRelativeBoundViolationNamesItsVariable) {
  traj.u[3](1) = 39.0 + 2.5;  // u1 above (28c) by 2.5 N m: 2.5 / 39 relative
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  EXPECT_DOUBLE_EQ(v.max_rel_bound_violation_interval, 2.5 / 39.0);
  EXPECT_EQ(v.bound_violation_variable, 7);
  EXPECT_EQ(v.bound_violation_interval, 3);
}

// The verdict on given figures: each tolerance decides on its own, NaN fails.
// A moving plan whose knots are the exact flow of their inputs (CVODES at rtol 1e-12): 12 intervals on
// paper-a2's robot, the ball released at knot 6, the arm swung by inputs around the holding torques. From
// each knot the validation's flow reaches the next knot, so there is no defect and no drift; the ball lands
// at the goal (the landing point of knot 6); the plan ends moving, so it is not at rest; the fine grid's
// margins are the balance margins (eqs. 10-11) of states the test integrates itself.
TEST(ValidateExactFlow, KnotsOfTheExactFlowHaveNoDefectAndTheFineGridsOwnMargins) {
  Scenario s = load_scenario("paper-a2");
  const RobotParams& p = s.robot;
  const int N = 12, k = 6;
  const double d = 0.025;
  IntegratorOptions tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  auto flow = create_integrator("cvodes", tight);
  Trajectory t;
  t.t.push_back(0.0);
  t.x.push_back(s.x_init);
  for (int i = 0; i < N; ++i) {
    const bool loaded = i < k;
    const Vec3 u = holding_torques(p, t.x.back(), loaded) + Vec3(0.2, 3.0 * std::cos(0.5 * i), -2.0);
    Vec6 next;
    flow->step(RobotDynamics(p, loaded), t.x.back(), u, d, next, nullptr);
    t.u.push_back(u);
    t.x.push_back(next);
    t.t.push_back((i + 1) * d);
  }
  s.goal = ballistic<double>(p, t.x[k]).x_land;

  IntegratorOptions resim_o, check_o;
  resim_o.rtol = 1e-10;
  resim_o.atol = 1e-12;
  check_o.rtol = 1e-8;
  check_o.atol = 1e-10;
  auto resim = create_integrator("cvodes", resim_o);
  auto check = create_integrator("cvodes", check_o);
  const Validation v = validate_plan(s, t, k, *resim, check.get());

  // The validation integrates at rtol 1e-10: its states agree with the knots to ~1e-8 relative.
  EXPECT_LT(v.max_defect, 1e-6);
  EXPECT_LT(v.max_resim_deviation, 1e-6);
  EXPECT_LT(v.landing_error_exact_m, 1e-6);
  EXPECT_LT(v.landing_error_m, 1e-6);
  const double end_speed = t.x[N].tail<3>().norm();
  EXPECT_GT(end_speed, 0.1);
  EXPECT_NEAR(v.final_speed_exact, end_speed, 1e-6);
  EXPECT_NEAR(v.final_speed, end_speed, 1e-6);

  double margin = INFINITY, lambda_z = INFINITY;
  for (int i = 0; i < N; ++i) {
    const bool loaded = i < k;
    const std::size_t ii = static_cast<std::size_t>(i);
    Vec6 x = t.x[ii];
    for (int j = 0; j <= kFinePerInterval; ++j) {
      if (j > 0) flow->step(RobotDynamics(p, loaded), Vec6(x), t.u[ii], d / kFinePerInterval, x, nullptr);
      const Vec2 b = balance_margins<double>(p, x, t.u[ii], loaded);
      margin = std::min({margin, b(0), b(1)});
      lambda_z = std::min(lambda_z, ground_dynamics<double>(p, x, t.u[ii], loaded).lambda(0));
    }
  }
  EXPECT_NEAR(v.min_margin_interval, margin, 1e-5);  // N m, of margins ~100 N m
  EXPECT_NEAR(v.min_lambda_z_interval, lambda_z, 1e-5);  // N, of ~400 N
  EXPECT_GT(margin, 0.0);  // inside the support throughout: only the end speed is off
  EXPECT_EQ(plan_inconsistency(v).rfind("final speed", 0), 0u) << plan_inconsistency(v);
}

TEST(PlanConsistent, EachToleranceDecides) {
  Validation good;  // zeros, margins and lambda_z positive
  good.min_margin_interval = 5.0;
  good.min_lambda_z_interval = 400.0;
  const PlanTolerances tol;
  ASSERT_TRUE(plan_consistent(good, tol)) << plan_inconsistency(good, tol);
  auto fails = [&](auto change, const char* prefix) {
    Validation v = good;
    change(v);
    const std::string why = plan_inconsistency(v, tol);
    EXPECT_EQ(why.rfind(prefix, 0), 0u) << why;
  };
  fails([&](Validation& v) { v.max_defect = 1.01 * tol.defect; }, "max defect");
  fails([&](Validation& v) { v.max_defect = std::nan(""); }, "max defect");
  fails([&](Validation& v) { v.max_rel_bound_violation_interval = 1.01 * tol.bound; }, "relative bound violation");
  fails([&](Validation& v) { v.min_margin_interval = -1.01 * tol.margin; }, "min margin");
  fails([&](Validation& v) { v.min_lambda_z_interval = 0.0; }, "min lambda_z");
  fails([&](Validation& v) { v.landing_error_exact_m = 0.0201; }, "landing error of the exact release state");
  fails([&](Validation& v) { v.final_speed_exact = 1.01 * tol.rest; }, "final speed");
  fails([&](Validation& v) { v.resim_state_diff = 1.01 * tol.accuracy_fraction * tol.defect; },
        "re-simulation accuracy (states)");
  fails([&](Validation& v) { v.resim_margin_diff = 1.01 * tol.accuracy_fraction * tol.margin; },
        "re-simulation accuracy (margins)");
  fails([&](Validation& v) { v.resim_landing_diff = 1.01 * tol.accuracy_fraction * tol.landing; },
        "re-simulation accuracy (landing)");
  // At the tolerances themselves it holds.
  Validation edge = good;
  edge.max_defect = tol.defect;
  edge.min_margin_interval = -tol.margin;
  edge.landing_error_exact_m = tol.landing;
  EXPECT_TRUE(plan_consistent(edge, tol)) << plan_inconsistency(edge, tol);
  EXPECT_FALSE(plan_consistent(nan_validation(), tol));
}

TEST_F(Validate, RejectsInconsistentInput) {
  EXPECT_THROW(validate_plan(s, traj, -1, rk4), std::invalid_argument);
  EXPECT_THROW(validate_plan(s, traj, 91, rk4), std::invalid_argument);
  traj.u.pop_back();
  EXPECT_THROW(validate_plan(s, traj, 40, rk4), std::invalid_argument);
}

}  // namespace
}  // namespace tb::test_validation
