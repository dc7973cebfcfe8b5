#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "integrators/cvodes.hpp"
#include "integrators/rk4.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/robot_dynamics.hpp"
#include "tests/derivative_check.hpp"
#include "tests/integrators/test_systems.hpp"

namespace tb {
namespace test_cvodes {

using test::rel_err;

constexpr double kDelta = 0.025;  // the paper's interval

IntegratorOptions tight(double rtol, double atol) {
  IntegratorOptions o;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}

// A few robot states within the bounds (28), both models.
struct RobotCase {
  Vec6 x;
  Vec3 u;
  bool loaded;
};
std::vector<RobotCase> robot_cases() {
  std::vector<RobotCase> cases;
  cases.push_back({test::robot_state(), test::robot_input(), true});
  cases.push_back({test::robot_state(), test::robot_input(), false});
  Vec6 x;
  x << 9.8, -0.5, 1.4, -0.9, 4.5, -4.0;
  cases.push_back({x, Vec3(-6.0, 39.0, -39.0), true});
  x << 9.3647, 1.4062, 1.5707963, 0.0, 0.0, 0.0;  // the paper's initial state at rest
  cases.push_back({x, Vec3::Zero(), true});
  return cases;
}

TEST(Cvodes, MatchesTheExactFlowOfALinearSystem) {
  const test::LinearDynamics lin;
  const Vec6 x = test::robot_state();
  const Vec3 u = test::robot_input();
  for (double delta : {kDelta, 0.5}) {
    Vec6 exact;
    Mat69 J_exact;
    lin.exact(x, u, delta, exact, J_exact);
    for (double rtol : {1e-6, 1e-8, 1e-10}) {
      CvodesIntegrator cv(tight(rtol, rtol * 1e-2));
      Vec6 xn, xv;
      Mat69 J;
      cv.step(lin, x, u, delta, xn, &J);
      cv.step(lin, x, u, delta, xv, nullptr);
      const double ex = rel_err(xn, exact), ej = rel_err(J, J_exact), ev = rel_err(xv, exact);
      std::printf("cvodes linear delta=%.3f rtol=%.0e: x+ %.2e (no sens %.2e), jac %.2e\n", delta, rtol, ex, ev,
                  ej);
      // BDF's global error is a small multiple of the local tolerance.
      EXPECT_LT(ex, 20 * rtol);
      EXPECT_LT(ev, 20 * rtol);
      EXPECT_LT(ej, 20 * rtol);
    }
  }
}

TEST(Cvodes, RobotSensitivitiesMatchFiniteDifferences) {
  for (const auto& c : robot_cases()) {
    const RobotDynamics robot(paper_robot(), c.loaded);
    CvodesIntegrator cv(tight(1e-12, 1e-14));
    Vec6 xn;
    Mat69 J;
    cv.step(robot, c.x, c.u, kDelta, xn, &J);
    Vec9 z;
    z << c.x, c.u;
    Mat69 Jfd;
    const double h = 1e-5;  // balances truncation (h^2) against integration noise (rtol / h)
    for (int j = 0; j < kNz; ++j) {
      Vec9 zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      Vec6 xp, xm;
      cv.step(robot, zp.head<kNx>(), zp.tail<kNu>(), kDelta, xp, nullptr);
      cv.step(robot, zm.head<kNx>(), zm.tail<kNu>(), kDelta, xm, nullptr);
      Jfd.col(j) = (xp - xm) / (2 * h);
    }
    const double err = rel_err(J, Jfd);
    std::printf("cvodes robot loaded=%d: |J_sens - J_fd| / |J| = %.2e\n", c.loaded, err);
    EXPECT_LT(err, 1e-6);
  }
}

TEST(Cvodes, RobotFlowAndSensitivitiesMatchRk4WithManySubsteps) {
  for (const auto& c : robot_cases()) {
    const RobotDynamics robot(paper_robot(), c.loaded);
    CvodesIntegrator cv(tight(1e-10, 1e-12));
    Rk4Integrator rk4_50(50), rk4_200(200);
    Vec6 x_cv, x_rk, x_rk200;
    Mat69 J_cv, J_rk;
    cv.step(robot, c.x, c.u, kDelta, x_cv, &J_cv);
    rk4_50.step(robot, c.x, c.u, kDelta, x_rk, nullptr);
    rk4_200.step(robot, c.x, c.u, kDelta, x_rk200, &J_rk);
    // Componentwise relative difference (absolute below 1): velocities reach ~8 rad/s in 25 ms here.
    const Vec6 scale = x_rk.cwiseAbs().cwiseMax(1.0);
    const double dx = (x_cv - x_rk).cwiseAbs().cwiseQuotient(scale).maxCoeff();
    const double dx_sens_off = [&] {
      Vec6 xv;
      cv.step(robot, c.x, c.u, kDelta, xv, nullptr);
      return (xv - x_rk).cwiseAbs().cwiseQuotient(scale).maxCoeff();
    }();
    const derivative_check::Report rj = derivative_check::compare(J_cv, J_rk);  // entry by entry
    const double dj = rj.worst;
    std::printf("cvodes vs rk4 loaded=%d: |x_cv - x_rk4(50)|_rel = %.2e (no sens %.2e), "
                "J_cv vs J_rk4(200): worst relative entry %.2e\n",
                c.loaded, dx, dx_sens_off, dj);
    EXPECT_LT(dx, 1e-8);
    EXPECT_LT(dx_sens_off, 1e-8);
    EXPECT_LT(dj, 1e-6) << rj.describe();
    EXPECT_GT((x_cv - c.x).cwiseAbs().maxCoeff(), 1e-4);  // the state moved: the comparison means something
  }
}

TEST(Cvodes, StepWithoutJacobianComputesNoSensitivitiesAndCallsAreIndependent) {
  const RobotDynamics robot(paper_robot(), true);
  CvodesIntegrator cv;
  const Vec6 x = test::robot_state();
  const Vec3 u = test::robot_input();
  Vec6 a, b, c, d;
  Mat69 Ja, Jc;
  cv.step(robot, x, u, kDelta, a, &Ja);
  EXPECT_EQ(cv.stats().sens_evals, 1);
  const long rhs_with_sens = cv.stats().rhs_evals;
  cv.step(robot, x, u, kDelta, b, nullptr);
  EXPECT_EQ(cv.stats().sens_evals, 1);
  EXPECT_GT(cv.stats().rhs_evals, rhs_with_sens);
  // Another state in between, then the same calls again: the reused memory carries nothing over.
  Vec6 other;
  cv.step(robot, Vec6::Zero(), Vec3(1, 2, 3), 0.1, other, nullptr);
  cv.step(robot, x, u, kDelta, c, &Jc);
  cv.step(robot, x, u, kDelta, d, nullptr);
  EXPECT_EQ(a, c);
  EXPECT_EQ(Ja, Jc);
  EXPECT_EQ(b, d);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(cv.stats().sens_evals, 2);
}

TEST(Cvodes, HasNoSecondDerivatives) {
  const RobotDynamics robot(paper_robot(), true);
  CvodesIntegrator cv;
  EXPECT_EQ(cv.name(), "cvodes");
  EXPECT_FALSE(cv.has_second_derivatives());
  Mat9 H;
  EXPECT_THROW(cv.step_hessian(robot, test::robot_state(), test::robot_input(), kDelta, Vec6::Ones(), H),
               std::logic_error);
}

std::string invalid_option_message(const IntegratorOptions& o) {
  try {
    CvodesIntegrator cv(o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Cvodes, RejectsBadOptionsAndInput) {
  IntegratorOptions o;
  o.rtol = 0;
  EXPECT_NE(invalid_option_message(o).find("rtol"), std::string::npos);
  o = {};
  o.atol = -1e-9;
  EXPECT_NE(invalid_option_message(o).find("atol"), std::string::npos);
  o = {};
  o.max_steps = 0;
  EXPECT_NE(invalid_option_message(o).find("max_steps"), std::string::npos);

  const RobotDynamics robot(paper_robot(), true);
  CvodesIntegrator cv;
  Vec6 xn;
  EXPECT_THROW(cv.step(robot, test::robot_state(), test::robot_input(), 0.0, xn, nullptr), std::invalid_argument);
}

// Runs one step expecting std::runtime_error; returns its message.
std::string failure_message(CvodesIntegrator& cv, const ContinuousDynamics& f, const Vec6& x, double delta,
                            bool with_jac) {
  Vec6 xn;
  Mat69 J;
  try {
    cv.step(f, x, Vec3::Zero(), delta, xn, with_jac ? &J : nullptr);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Cvodes, FailedIntegrationsThrowAndTheIntegratorRecovers) {
  const RobotDynamics robot(paper_robot(), true);
  CvodesIntegrator cv;
  for (bool with_jac : {false, true}) {
    const std::string nan_msg = failure_message(cv, test::NanDynamics(), test::robot_state(), kDelta, with_jac);
    std::printf("NaN dynamics: %s\n", nan_msg.c_str());
    EXPECT_NE(nan_msg.find("cvodes"), std::string::npos);
    EXPECT_NE(nan_msg.find("flag"), std::string::npos);
    EXPECT_NE(nan_msg.find("t="), std::string::npos);

    Vec6 x1 = Vec6::Zero();
    x1(0) = 1.0;  // blows up at t = 1
    const std::string blow_msg = failure_message(cv, test::BlowUpDynamics(), x1, 2.0, with_jac);
    std::printf("finite-time blow-up: %s\n", blow_msg.c_str());
    EXPECT_NE(blow_msg.find("cvodes"), std::string::npos);

    Vec6 xnan = test::robot_state();
    xnan(1) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NE(failure_message(cv, robot, xnan, kDelta, with_jac).find("cvodes"), std::string::npos);
  }

  IntegratorOptions few;
  few.max_steps = 2;
  CvodesIntegrator limited(few);
  const std::string work_msg = failure_message(limited, robot, test::robot_state(), kDelta, true);
  std::printf("max_steps = 2: %s\n", work_msg.c_str());
  EXPECT_NE(work_msg.find("CV_TOO_MUCH_WORK"), std::string::npos);

  // An exception of the model reaches the caller unchanged.
  Vec6 xn;
  EXPECT_THROW(cv.step(test::ThrowingDynamics(), test::robot_state(), test::robot_input(), kDelta, xn, nullptr),
               std::domain_error);

  // After all that the same integrator still integrates correctly.
  const test::LinearDynamics lin;
  Vec6 exact;
  Mat69 J_exact, J;
  lin.exact(test::robot_state(), test::robot_input(), kDelta, exact, J_exact);
  cv.step(lin, test::robot_state(), test::robot_input(), kDelta, xn, &J);
  EXPECT_LT(rel_err(xn, exact), 1e-6);
  EXPECT_LT(rel_err(J, J_exact), 1e-6);
}

// Right-hand-side evaluations per call, printed for the record; the cost of a call in time is measured by
// bench/micro (integrator_step/cvodes_value, cvodes_sensitivities), not here.
TEST(Cvodes, CountsTheEvaluationsOfOneCall) {
  const RobotDynamics robot(paper_robot(), true);
  for (double rtol : {1e-8, 1e-10}) {
    CvodesIntegrator cv(tight(rtol, rtol * 1e-2));
    const int n = 10;
    Vec6 xn;
    Mat69 J;
    for (bool with_jac : {false, true}) {
      cv.reset_stats();
      for (int i = 0; i < n; ++i)
        cv.step(robot, test::robot_state(), test::robot_input(), kDelta, xn, with_jac ? &J : nullptr);
      std::printf("cvodes rtol=%.0e %s: %.1f rhs evals/call\n", rtol, with_jac ? "with sens" : "no sens",
                  double(cv.stats().rhs_evals) / n);
      EXPECT_EQ(cv.stats().sens_evals, with_jac ? n : 0);
      EXPECT_GE(cv.stats().rhs_evals, 2 * n);  // a variable-step method: several evaluations per interval
    }
  }
}

}  // namespace test_cvodes
}  // namespace tb
