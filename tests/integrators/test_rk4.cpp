#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "integrators/rk4.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/robot_dynamics.hpp"
#include "tests/derivative_check.hpp"
#include "tests/integrators/test_systems.hpp"

namespace tb {
namespace test_rk4 {

using test::rel_err;

constexpr double kDelta = 0.025;  // the paper's interval

// Central differences of z = (x, u) -> Phi(z), columns = dPhi/dz_j.
Mat69 fd_jacobian(Integrator& integ, const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta,
                  double h) {
  Vec9 z;
  z << x, u;
  Mat69 J;
  for (int j = 0; j < kNz; ++j) {
    Vec9 zp = z, zm = z;
    zp(j) += h;
    zm(j) -= h;
    Vec6 xp, xm;
    integ.step(f, zp.head<kNx>(), zp.tail<kNu>(), delta, xp, nullptr);
    integ.step(f, zm.head<kNx>(), zm.tail<kNu>(), delta, xm, nullptr);
    J.col(j) = (xp - xm) / (2 * h);
  }
  return J;
}

TEST(Rk4, JacobianMatchesCentralDifferencesOnTheRobot) {
  for (bool loaded : {true, false}) {
    for (int substeps : {1, 3}) {
      const RobotDynamics robot(paper_robot(), loaded);
      Rk4Integrator rk4(substeps);
      Vec6 xn, xv;
      Mat69 J;
      rk4.step(robot, test::robot_state(), test::robot_input(), kDelta, xn, &J);
      rk4.step(robot, test::robot_state(), test::robot_input(), kDelta, xv, nullptr);
      EXPECT_LT((xn - xv).cwiseAbs().maxCoeff(), 1e-13);  // AD and double paths give the same value
      const Mat69 Jfd = fd_jacobian(rk4, robot, test::robot_state(), test::robot_input(), kDelta, 1e-6);
      const double err = rel_err(J, Jfd);
      std::printf("rk4 loaded=%d M=%d: |J_ad - J_fd| / |J| = %.2e\n", loaded, substeps, err);
      EXPECT_LT(err, 1e-6) << "loaded=" << loaded << " substeps=" << substeps;
      // Every entry relative to itself (tests/derivative_check.hpp), the O(delta^2) input columns included.
      Vec9 z;
      z << test::robot_state(), test::robot_input();
      const derivative_check::Fn phi = [&](const Eigen::VectorXd& y) {
        Vec6 x1;
        rk4.step(robot, y.head<kNx>(), y.tail<kNu>(), kDelta, x1, nullptr);
        return Eigen::VectorXd(x1);
      };
      const Eigen::MatrixXd A = J;
      const derivative_check::Report r =
          derivative_check::check_dense(phi, z, A, [&](int i, int j) { return A(i, j) != 0.0; });
      std::printf("rk4 loaded=%d M=%d: %s\n", loaded, substeps, r.describe().c_str());
      EXPECT_LT(r.worst, 1e-6) << r.describe();
      EXPECT_EQ(r.nonzero_outside, 0) << r.describe();
    }
  }
}

TEST(Rk4, HessianMatchesDifferencesOfTheContractedJacobian) {
  const RobotDynamics robot(paper_robot(), true);
  Vec6 mu;
  mu << 0.7, -1.3, 0.4, 2.0, -0.5, 1.1;
  for (int substeps : {1, 2}) {
    Rk4Integrator rk4(substeps);
    Vec9 z;
    z << test::robot_state(), test::robot_input();
    Mat9 H;
    rk4.step_hessian(robot, z.head<kNx>(), z.tail<kNu>(), kDelta, mu, H);
    // Row j of H = d/dz_j of mu^T dPhi/dz.
    Mat9 Hfd;
    const double h = 1e-6;
    for (int j = 0; j < kNz; ++j) {
      Vec9 zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      Vec6 xn;
      Mat69 Jp, Jm;
      rk4.step(robot, zp.head<kNx>(), zp.tail<kNu>(), kDelta, xn, &Jp);
      rk4.step(robot, zm.head<kNx>(), zm.tail<kNu>(), kDelta, xn, &Jm);
      Hfd.row(j) = ((Jp - Jm).transpose() * mu / (2 * h)).transpose();
    }
    const double err = rel_err(H, Hfd);
    std::printf("rk4 M=%d: |H_ad - H_fd| / |H| = %.2e, |H| = %.3e\n", substeps, err, H.cwiseAbs().maxCoeff());
    EXPECT_LT(err, 1e-6);
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-12 * H.cwiseAbs().maxCoeff());
    EXPECT_GT(H.cwiseAbs().maxCoeff(), 1e-6);  // the robot's flow is nonlinear: H is not zero
    // Every entry relative to itself (tests/derivative_check.hpp): H = d/dz (dPhi/dz^T mu).
    const derivative_check::Fn contracted = [&](const Eigen::VectorXd& y) {
      Vec6 xn;
      Mat69 Jy;
      rk4.step(robot, y.head<kNx>(), y.tail<kNu>(), kDelta, xn, &Jy);
      return Eigen::VectorXd(Jy.transpose() * mu);
    };
    const Eigen::MatrixXd A = H;
    const derivative_check::Report r =
        derivative_check::check_dense(contracted, z, A, [&](int i, int j) { return A(i, j) != 0.0; });
    std::printf("rk4 M=%d: Hessian %s\n", substeps, r.describe().c_str());
    EXPECT_LT(r.worst, 1e-6) << r.describe();
    EXPECT_EQ(r.nonzero_outside, 0) << r.describe();
  }
}

TEST(Rk4, LinearSystemHasZeroHessian) {
  const test::LinearDynamics lin;
  Rk4Integrator rk4(2);
  Mat9 H;
  rk4.step_hessian(lin, test::robot_state(), test::robot_input(), 0.1, Vec6::Ones(), H);
  EXPECT_LT(H.cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Rk4, SubstepsEqualRepeatedSingleSteps) {
  const RobotDynamics robot(paper_robot(), true);
  const int M = 4;
  Rk4Integrator multi(M), single(1);
  Vec6 x_multi;
  Mat69 J_multi;
  multi.step(robot, test::robot_state(), test::robot_input(), kDelta, x_multi, &J_multi);

  // Chain rule through M single steps of delta / M: dx_{s+1}/dz = A_s dx_s/dz + [0, B_s].
  Vec6 x = test::robot_state();
  Mat69 J_chain = Mat69::Zero();
  J_chain.leftCols<kNx>().setIdentity();
  for (int s = 0; s < M; ++s) {
    Vec6 xn;
    Mat69 Js;
    single.step(robot, x, test::robot_input(), kDelta / M, xn, &Js);
    Mat69 next = Js.leftCols<kNx>() * J_chain;
    next.rightCols<kNu>() += Js.rightCols<kNu>();
    J_chain = next;
    x = xn;
  }
  EXPECT_LT((x_multi - x).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(rel_err(J_multi, J_chain), 1e-12);
  // ... and more substeps move the result (it is not ignored).
  Vec6 x_one;
  single.step(robot, test::robot_state(), test::robot_input(), kDelta, x_one, nullptr);
  EXPECT_GT((x_multi - x_one).cwiseAbs().maxCoeff(), 1e-12);

  EXPECT_EQ(multi.substeps(), M);
  EXPECT_THROW(Rk4Integrator(0), std::invalid_argument);
}

TEST(Rk4, StatsCountEvaluations) {
  const RobotDynamics robot(paper_robot(), true);
  Rk4Integrator rk4(3);
  Vec6 xn;
  Mat69 J;
  Mat9 H;
  rk4.step(robot, test::robot_state(), test::robot_input(), kDelta, xn, nullptr);
  EXPECT_EQ(rk4.stats().rhs_evals, 12);
  EXPECT_EQ(rk4.stats().sens_evals, 0);
  rk4.step(robot, test::robot_state(), test::robot_input(), kDelta, xn, &J);
  rk4.step_hessian(robot, test::robot_state(), test::robot_input(), kDelta, Vec6::Ones(), H);
  EXPECT_EQ(rk4.stats().sens_evals, 2);
  rk4.reset_stats();
  EXPECT_EQ(rk4.stats().rhs_evals, 0);
}

TEST(Rk4, FourthOrderConvergenceOnTheLinearSystem) {
  const test::LinearDynamics lin;
  const Vec6 x = test::robot_state();
  const Vec3 u = test::robot_input();
  const double delta = 0.5;  // long enough that the error stays far above round-off at M = 64
  Vec6 exact;
  Mat69 J_exact;
  lin.exact(x, u, delta, exact, J_exact);
  double prev = 0;
  for (int M : {8, 16, 32, 64}) {  // M = 2, 4 are not yet in the asymptotic range
    Rk4Integrator rk4(M);
    Vec6 xn;
    Mat69 J;
    rk4.step(lin, x, u, delta, xn, &J);
    const double err = (xn - exact).norm();
    if (prev > 0) {
      std::printf("rk4 linear: M=%d error %.3e, ratio %.2f\n", M, err, prev / err);
      EXPECT_GT(prev / err, 14.5) << "M=" << M;  // 2^4 = 16 for a fourth-order method
      EXPECT_LT(prev / err, 17.5) << "M=" << M;
    }
    prev = err;
  }
  EXPECT_LT(prev, 1e-6);  // and it converges to the exact flow, not to something else
}

}  // namespace test_rk4
}  // namespace tb
