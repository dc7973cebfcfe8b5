#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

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

// A base without bounds (x_b in (-inf, inf), which scenario files allow) leaves the other variables' violations
// measured: its relative violation is -inf, not -inf / inf = NaN, which hid every other variable's.
TEST_F(Validate, AnUnboundedBaseHidesNoOtherViolation) {
  traj.u[3](1) = 39.0 + 2.5;
  s.bounds.x_min(0) = -std::numeric_limits<double>::infinity();
  s.bounds.x_max(0) = std::numeric_limits<double>::infinity();
  const Validation v = validate_plan(s, traj, s.N_t(), rk4);
  EXPECT_DOUBLE_EQ(v.max_rel_bound_violation_interval, 2.5 / 39.0);
  EXPECT_EQ(v.bound_violation_variable, 7);
  EXPECT_NE(plan_inconsistency(v), "");
}

// A knot or input that is not finite is no consistent plan (a NaN last knot dropped out of the defect's max).
TEST_F(Validate, ANonFiniteKnotOrInputIsNotConsistent) {
  const int N = static_cast<int>(traj.u.size());
  for (const int knot : {N, 0, 7}) {
    SCOPED_TRACE(knot);
    Trajectory t = traj;
    t.x[static_cast<std::size_t>(knot)](3) = std::nan("");
    const Validation v = validate_plan(s, t, s.N_t(), rk4);
    EXPECT_EQ(v.nonfinite_knot, knot);
    EXPECT_EQ(plan_inconsistency(v), "knot " + std::to_string(knot) + " of the plan is not finite (its state or input)");
    EXPECT_TRUE(std::isnan(v.max_defect));
  }
  Trajectory t = traj;
  t.u[5](2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(plan_inconsistency(validate_plan(s, t, s.N_t(), rk4)),
            "knot 5 of the plan is not finite (its state or input)");
  Rk4Integrator second{2};
  EXPECT_EQ(plan_inconsistency(validate_plan(s, traj, s.N_t(), rk4, &second)), "");  // the plan itself is consistent
}

// CVODES at rtol 1e-12: the tests' own exact flow.
std::unique_ptr<Integrator> tight_flow() {
  IntegratorOptions tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  return create_integrator("cvodes", tight);
}

// A plan whose knots are the exact flow of its inputs u_i = input(i, x_i): N intervals of d from x0, loaded
// before knot k.
Trajectory exact_flow_plan(const RobotParams& p, const Vec6& x0, int N, int k, double d, Integrator& flow,
                           const std::function<Vec3(int, const Vec6&)>& input) {
  Trajectory t;
  t.t.push_back(0.0);
  t.x.push_back(x0);
  for (int i = 0; i < N; ++i) {
    const Vec3 u = input(i, t.x.back());
    Vec6 next;
    flow.step(RobotDynamics(p, i < k), t.x.back(), u, d, next, nullptr);
    t.u.push_back(u);
    t.x.push_back(next);
    t.t.push_back((i + 1) * d);
  }
  return t;
}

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
  auto flow = tight_flow();
  const Trajectory t = exact_flow_plan(p, s.x_init, N, k, d, *flow, [&](int i, const Vec6& x) -> Vec3 {
    return holding_torques(p, x, i < k) + Vec3(0.2, 3.0 * std::cos(0.5 * i), -2.0);
  });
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

// Between the grid points. A plan of 8 long intervals (0.1 s; the fine grid's step is 10 ms) whose knots are
// the exact flow of an input too weak to hold the arm, which falls and swings through, so that the margin,
// lambda_z and q1_dot have extrema inside the grid's steps (the base tips; the validation measures it all the
// same). The test's own reference is each interval's flow on a grid 20 times finer, refined again around its
// smallest sample (CVODES at rtol 1e-12): the validation's minima and maxima are those of the continuous
// flow, below (above) what its own grid samples; a bound that only the flow between two grid points crosses
// is found, with its interval and variable; and the support test decides on the same minima.
TEST(ValidateBetweenGridPoints, ExtremaAreTheFlowsNotTheGrids) {
  Scenario s = load_scenario("paper-a2");
  const RobotParams& p = s.robot;
  const int N = 8, k = 8;  // loaded throughout (no release inside the plan)
  const double d = 0.1;
  auto flow = tight_flow();
  // the arm held by 30 % of its holding torques at x_init: it falls and swings through
  const Trajectory t = exact_flow_plan(p, s.x_init, N, k, d, *flow,
                                       [&](int, const Vec6&) -> Vec3 { return 0.3 * holding_torques(p, s.x_init, true); });
  s.goal = ee_position<double>(p, t.x[N].head<3>().eval())(0);

  // The reference: margins, lambda_z and q1_dot (as -q1_dot, so that all three are minima) on the fine grid,
  // and on one 20 times finer: per interval and figure its smallest sample, where, and the state before it.
  constexpr int kDense = 20 * kFinePerInterval, kFigures = 3;
  auto figures = [&](const Vec6& x, const Vec3& u) -> std::array<double, kFigures> {
    return {balance_margins<double>(p, x, u, true).minCoeff(), ground_dynamics<double>(p, x, u, true).lambda(0), -x(4)};
  };
  struct DenseMin {
    double value = INFINITY;
    int j = 0;
    Vec6 x_before;
  };
  std::vector<std::array<DenseMin, kFigures>> dense(static_cast<std::size_t>(N));
  std::array<double, kFigures> grid;
  grid.fill(INFINITY);
  for (int i = 0; i < N; ++i) {
    const std::size_t ii = static_cast<std::size_t>(i);
    Vec6 x = t.x[ii], prev = x;
    for (int j = 0; j <= kDense; ++j) {
      if (j > 0) prev = x, flow->step(RobotDynamics(p, true), prev, t.u[ii], d / kDense, x, nullptr);
      const std::array<double, kFigures> f = figures(x, t.u[ii]);
      for (int q = 0; q < kFigures; ++q) {
        if (f[q] < dense[ii][q].value) dense[ii][q] = {f[q], j, prev};
        if (j % (kDense / kFinePerInterval) == 0) grid[q] = std::min(grid[q], f[q]);
      }
    }
  }
  // Figure q's minimum over the intervals: its smallest dense sample, then the smallest of a grid 200 times
  // finer again between that sample's neighbours (at a sharp minimum the dense grid alone is 1e-4 off).
  auto reference = [&](int q, int* where) {
    std::size_t ib = 0;
    for (std::size_t i = 0; i < dense.size(); ++i)
      if (dense[i][q].value < dense[ib][q].value) ib = i;
    *where = static_cast<int>(ib);
    const DenseMin& m = dense[ib][q];
    double best = m.value;
    if (m.j == 0) return best;
    constexpr int kLocal = 400;  // over two dense steps
    Vec6 y = m.x_before;
    for (int j = 1; j <= kLocal && m.j - 1 + 2.0 * j / kLocal <= kDense; ++j) {
      flow->step(RobotDynamics(p, true), Vec6(y), t.u[ib], 2 * d / kDense / kLocal, y, nullptr);
      best = std::min(best, figures(y, t.u[ib])[q]);
    }
    return best;
  };
  int where = -1, dense_qd1_interval = -1;
  const double dense_margin = reference(0, &where), dense_lz = reference(1, &where);
  const double dense_qd1 = -reference(2, &dense_qd1_interval);
  const double grid_margin = grid[0], grid_lz = grid[1], grid_qd1 = -grid[2];
  // The grid alone under-reads each of them (else this plan would not test the search between its points):
  // by about 15 N m, 0.3 N and 1 rad/s.
  ASSERT_GT(grid_margin - dense_margin, 1.0);
  ASSERT_GT(grid_lz - dense_lz, 0.1);
  ASSERT_GT(dense_qd1 - grid_qd1, 0.1);

  IntegratorOptions resim_o;
  resim_o.rtol = 1e-10;
  resim_o.atol = 1e-12;
  auto resim = create_integrator("cvodes", resim_o);
  // q1_dot's upper bound at the grid's largest sample: only the flow between two grid points crosses it.
  // (every other state bound out of reach)
  s.bounds.x_min.setConstant(-1e3);
  s.bounds.x_max.setConstant(1e3);
  s.bounds.x_max(4) = grid_qd1;
  const Validation v = validate_plan(s, t, k, *resim);
  EXPECT_NEAR(v.min_margin_interval, dense_margin, 1e-5);  // N m, of margins ~100 N m
  EXPECT_NEAR(v.min_lambda_z_interval, dense_lz, 1e-5);    // N, of ~400 N
  EXPECT_NEAR(v.max_rel_bound_violation_interval, (dense_qd1 - grid_qd1) / std::max(1.0, std::abs(grid_qd1)), 1e-8);
  EXPECT_EQ(v.bound_violation_variable, 4);
  EXPECT_EQ(v.bound_violation_interval, dense_qd1_interval);
  // The support test decides on the same minima: with the margin's tolerance just above the flow's minimum
  // and below the grid's, the interval counts as outside the support.
  const double tol_between = -0.5 * (dense_margin + grid_margin);
  ASSERT_GT(tol_between, 0.0);  // the margins dip below zero (the base tips)
  const Validation w = validate_plan(s, t, k, *resim, nullptr, tol_between);
  std::vector<int> dense_outside;  // the intervals whose dense minimum is below -tol_between (each far from it)
  for (int i = 0; i < N; ++i) {
    const double m = dense[static_cast<std::size_t>(i)][0].value;
    ASSERT_GT(std::abs(m + tol_between), 1.0) << "interval " << i;
    if (m < -tol_between) dense_outside.push_back(i);
  }
  ASSERT_FALSE(dense_outside.empty());
  EXPECT_EQ(w.intervals_outside_support, dense_outside);
}

// The verdict on given figures: each tolerance decides on its own, NaN fails.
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
