// Execution in MuJoCo with contacts (bench/execute): the contact forces against the model's reaction
// lambda (eq. 6) at rest and along a motion, the landing sensitivity against finite differences through
// the composed flow, and bad input.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bench/cli/commands.hpp"
#include "bench/execute/execute.hpp"

#include "bench/execute/mj_sim.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::test_execute {
namespace {

Vec3 hold(const RobotParams& r, const Vec6& x, bool loaded) {
  Vec3 u = ground_dynamics<double>(r, x, Vec3::Zero().eval(), loaded).m;
  u(0) *= r.r_w;
  return u;
}

// The test's own RK4 of the model (eq. 5), 10 steps per interval as landing_sensitivities takes.
Vec6 flow(const RobotParams& r, Vec6 x, const Vec3& u, double delta, bool loaded, int n = 10) {
  const double h = delta / n;
  for (int s = 0; s < n; ++s) {
    auto f = [&](const Vec6& y) { return state_derivative<double>(r, y, u, loaded); };
    const Vec6 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

// A plan of N intervals from paper-a2's initial state: holding torques plus `offset`, states from the flow.
Plan synthetic_plan(int N, int release, const Vec3& offset) {
  const Scenario sc = load_scenario("paper-a2");
  Plan p;
  p.robot = sc.robot;
  p.bounds = sc.bounds;
  p.release_index = release;
  const double delta = 0.025;
  p.motion.t.push_back(0);
  p.motion.x.push_back(sc.x_init);
  for (int i = 0; i < N; ++i) {
    const bool loaded = i < release;
    const Vec3 u = hold(p.robot, p.motion.x[i], loaded) + offset;
    p.motion.u.push_back(u);
    p.motion.x.push_back(flow(p.robot, p.motion.x[i], u, delta, loaded));
    p.motion.t.push_back((i + 1) * delta);
  }
  p.goal = ballistic<double>(p.robot, p.motion.x[release]).x_land;
  return p;
}

// An execution that could not run is not executable, says why, and measured nothing (no figure reads as 0).
TEST(Execute, AFailedExecutionIsNotExecutableAndMeasuredNothing) {
  const ExecutionResult r = failed_execution("MuJoCo could not load the model");
  EXPECT_FALSE(r.executable);
  EXPECT_EQ(r.reasons, "execution failed: MuJoCo could not load the model");
  for (const double v : {r.landing_error, r.min_f_wheel, r.min_f_rear, r.min_f_front, r.end_speed, r.sensitivity,
                         r.max_tracking_error, r.du_max.maxCoeff()})
    EXPECT_TRUE(std::isnan(v));
}

TEST(Execute, MjcfHasTheSpecMassesAndTheContacts) {
  const RobotParams r = paper_robot();
  const MjcfOptions o;
  MjSim sim(r, o);
  double total = 0;
  for (int b = 0; b < sim.model()->nbody; ++b) total += sim.model()->body_mass[b];
  EXPECT_NEAR(total, r.total_mass(true) + o.wheel_mass, 1e-12);
  sim.set_state((Vec5() << 9.0, 0, 0, 1.4062, M_PI / 2).finished(), Vec5::Zero());
  const Vec2 ee = sim.ee_position(), ball = sim.ball_position();
  const Vec2 pe = ee_position<double>(r, Vec3(9.0, 1.4062, M_PI / 2));
  EXPECT_NEAR(ee(0), pe(0), 1e-12);
  EXPECT_NEAR(ee(1), pe(1), 1e-12);
  EXPECT_NEAR(ball(0), pe(0), 1e-12);
  EXPECT_NEAR(ball(1), pe(1), 1e-12);
}

// At rest, held: the normal forces of the three supports sum to lambda_z (the whole weight with the ball)
// and their moment about the wheel's contact is lambda_theta (eq. 6).
TEST(Execute, SupportForcesAtRestMatchTheModelsLambda) {
  Plan p = synthetic_plan(8, 8, Vec3::Zero());
  const ExecutionResult r = execute_plan(p);
  ASSERT_FALSE(r.samples.empty());
  const Vec2 lam = ground_dynamics<double>(p.robot, p.motion.x[0], p.motion.u[0], true).lambda;
  EXPECT_NEAR(lam(0), p.robot.total_mass(true) * p.robot.g, 1e-9);
  double worst_z = 0, worst_m = 0;
  for (const ExecutionSample& s : r.samples) {
    worst_z = std::max(worst_z, std::abs(s.f_wheel + s.f_rear + s.f_front - lam(0)));
    worst_m = std::max(worst_m, std::abs(s.moment_supports - lam(1)));
    EXPECT_GT(std::min({s.f_wheel, s.f_rear, s.f_front}), 50.0);
  }
  std::printf("at rest: lambda = (%.4f N, %.4f N m); largest differences %.3g N, %.3g N m\n", lam(0), lam(1), worst_z,
              worst_m);
  EXPECT_LT(worst_z, 0.05);   // the wheel body's 1 g is 0.01 N
  EXPECT_LT(worst_m, 0.05);
  EXPECT_LT(r.max_tracking_error, 1e-5);
  EXPECT_LT(r.max_tilt, 1e-5);
}

// Along a motion (base driven, arm accelerated, ball released at knot 6, every support loaded): the contact
// forces follow the model's lambda at the executed state and torque.
TEST(Execute, SupportForcesAlongAMotionMatchTheModelsLambda) {
  Plan p = synthetic_plan(12, 6, Vec3(4.0, 3.0, -2.0));
  const ExecutionResult r = execute_plan(p);
  double worst_z = 0, worst_m = 0, span = 0;
  for (const ExecutionSample& s : r.samples) {
    if (s.t < 0.02) continue;  // the first steps: the contacts take up the new torques
    worst_z = std::max(worst_z, std::abs(s.f_wheel + s.f_rear + s.f_front - s.lambda_z));
    worst_m = std::max(worst_m, std::abs(s.moment_supports - s.lambda_theta));
    span = std::max(span, std::abs(s.lambda_theta - r.samples.front().lambda_theta));
  }
  std::printf("along the motion: largest differences %.3g N, %.3g N m (lambda_theta moves by %.3g N m)\n", worst_z,
              worst_m, span);
  EXPECT_GT(span, 5.0);  // the motion does move the reaction
  EXPECT_LT(worst_z, 0.2);
  EXPECT_LT(worst_m, 0.1);
  EXPECT_GT(std::min({r.min_f_wheel, r.min_f_rear, r.min_f_front}), 0.0);  // on the ground: eq. 6 holds
  EXPECT_LT(std::abs(r.landing_error), 2e-3) << r.reasons;
  EXPECT_EQ(r.warnings, 0);
}

// ||d x_land / d x_i|| from the product of interval Jacobians equals central differences of the landing
// point through the composed flow from knot i, at every knot up to the release (5).
TEST(Execute, LandingSensitivityMatchesFiniteDifferencesThroughTheFlow) {
  const Plan p = synthetic_plan(5, 5, Vec3(2.0, 10.0, 5.0));
  const std::vector<double> s = landing_sensitivities(p);
  ASSERT_EQ(s.size(), 6u);
  for (int i = 0; i <= 5; ++i) {
    SCOPED_TRACE(i);
    auto land = [&](Vec6 x) {
      for (int k = i; k < 5; ++k) x = flow(p.robot, x, p.motion.u[k], 0.025, true);
      return ballistic<double>(p.robot, x).x_land;
    };
    Eigen::Matrix<double, 1, 6> g;
    for (int j = 0; j < 6; ++j) {
      Vec6 a = p.motion.x[i], b = p.motion.x[i];
      const double h = 1e-5 * (1 + std::abs(a(j)));
      a(j) += h;
      b(j) -= h;
      g(j) = (land(a) - land(b)) / (2 * h);
    }
    EXPECT_NEAR(s[i], g.norm(), 1e-5 * g.norm());
  }
  EXPECT_GT(s[0], 1.0);
}

TEST(Execute, MalformedPlanIsAnError) {
  Plan p = synthetic_plan(3, 2, Vec3::Zero());
  p.motion.u.pop_back();
  EXPECT_THROW(execute_plan(p), std::invalid_argument);
  p = synthetic_plan(3, 2, Vec3::Zero());
  p.release_index = 4;
  EXPECT_THROW(execute_plan(p), std::invalid_argument);
}

TEST(Execute, CommandRejectsAFolderWithoutARun) {
  EXPECT_EQ(cli::run_execute({"/nonexistent/run"}), 2);
  EXPECT_EQ(cli::run_execute({"/nonexistent/run", "--omega", "-1"}), 2);
}

}  // namespace
}  // namespace tb::test_execute
