#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "integrators/rk4.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/validation.hpp"

namespace tb {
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
  Rk4Integrator rk4{4};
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

TEST_F(Validate, RejectsInconsistentInput) {
  EXPECT_THROW(validate_plan(s, traj, -1, rk4), std::invalid_argument);
  EXPECT_THROW(validate_plan(s, traj, 91, rk4), std::invalid_argument);
  traj.u.pop_back();
  EXPECT_THROW(validate_plan(s, traj, 40, rk4), std::invalid_argument);
}

}  // namespace
}  // namespace tb
