// The model (problem/model/model.hpp) against the spec (sections 2-5) by value: B symmetric positive
// definite, n from the Lagrangian, the ground dynamics satisfy the full equations of motion,
// statics (weight and ZMP), energy conservation, kinematics and the ballistic formulas.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <iostream>

#include "problem/model/model.hpp"
#include "tests/problem/test_model_fixtures.hpp"

namespace tb::test_model {
namespace {

Vec2 e(double a) { return Vec2(std::cos(a), std::sin(a)); }
Vec2 e_perp(double a) { return Vec2(-std::sin(a), std::cos(a)); }

// The spec's section 2, written out independently of model.hpp: CoM positions and velocities of the
// bodies (base, link 1, link 2, payload) at full coordinates q and rates qd.
struct RefBodies {
  std::array<Vec2, 4> p, v;
  std::array<double, 4> m, I, w;
  RefBodies(const RobotParams& P, const Vec5& q, const Vec5& qd) {
    const double th = q(2), a1 = q(2) + q(3), a2 = q(2) + q(3) + q(4);
    const double w0 = qd(2), w1 = qd(2) + qd(3), w2 = qd(2) + qd(3) + qd(4);
    const Vec2 p0(q(0), q(1)), v0(qd(0), qd(1));
    // base CoM: p0 + R(th)(c_bx, c_bz) = p0 + c_bx e(th) + c_bz e_perp(th)
    p[0] = p0 + P.c_bx * e(th) + P.c_bz * e_perp(th);
    v[0] = v0 + w0 * (P.c_bx * e_perp(th) - P.c_bz * e(th));
    const Vec2 ps = p0 + P.a3 * e(th + P.psi), vs = v0 + w0 * P.a3 * e_perp(th + P.psi);
    p[1] = ps + P.c1 * e(a1);
    v[1] = vs + w1 * P.c1 * e_perp(a1);
    const Vec2 p2 = ps + P.h1 * e(a1), v2 = vs + w1 * P.h1 * e_perp(a1);
    p[2] = p2 + P.c2 * e(a2);
    v[2] = v2 + w2 * P.c2 * e_perp(a2);
    p[3] = p2 + P.h2 * e(a2);
    v[3] = v2 + w2 * P.h2 * e_perp(a2);
    m = {P.m_b, P.m1, P.m2, P.m_p};
    I = {P.I_b, P.I1, P.I2, 0.0};
    w = {w0, w1, w2, w2};
  }
  int count(bool loaded) const { return loaded ? 4 : 3; }
  double T(bool loaded) const {
    double t = 0;
    for (int j = 0; j < count(loaded); ++j) t += 0.5 * (m[j] * v[j].squaredNorm() + I[j] * w[j] * w[j]);
    return t;
  }
  double V(const RobotParams& P, bool loaded) const {
    double s = 0;
    for (int j = 0; j < count(loaded); ++j) s += P.g * m[j] * p[j](1);
    return s;
  }
  Vec2 com(bool loaded) const {
    Vec2 c = Vec2::Zero();
    double M = 0;
    for (int j = 0; j < count(loaded); ++j) {
      c += m[j] * p[j];
      M += m[j];
    }
    return c / M;
  }
};

double T_ref(const RobotParams& P, const Vec5& q, const Vec5& qd, bool loaded) {
  return RefBodies(P, q, qd).T(loaded);
}
double V_ref(const RobotParams& P, const Vec5& q, bool loaded) {
  return RefBodies(P, q, Vec5::Zero()).V(P, loaded);
}

Vec5 full(const Vec3& r) { return full_q<double>(r); }

TEST(Model, MassMatrixIsSymmetricPositiveDefiniteAtRandomStates) {
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng;
    for (bool loaded : {false, true}) {
      for (int k = 0; k < 200; ++k) {
        const Vec5 q = rng.full_q();
        const Mat5 B = mass_matrix<double>(p, q, loaded);
        EXPECT_LE((B - B.transpose()).cwiseAbs().maxCoeff(), 1e-14 * B.cwiseAbs().maxCoeff());
        Eigen::SelfAdjointEigenSolver<Mat5> eig(B);
        // Positive definite, and not by a rounding margin: the smallest eigenvalue is a physical
        // quantity (order 1e-2 kg m^2 here), far above eps * ||B||.
        EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-3) << p.name << " q=" << q.transpose();
        // The total mass sits on the two translational coordinates (the payload only when loaded).
        EXPECT_NEAR(B(0, 0), p.total_mass(loaded), 1e-12);
        EXPECT_NEAR(B(1, 1), p.total_mass(loaded), 1e-12);
        EXPECT_NEAR(B(0, 1), 0.0, 1e-12);
      }
    }
  }
}

// 1/2 qd^T B qd equals the kinetic energy summed body by body from the spec's geometry, and
// potential_energy / center_of_mass equal the spec's sums: B itself is the spec's.
TEST(Model, EnergiesAndCenterOfMassEqualTheSpecsBodySums) {
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng(3);
    for (bool loaded : {false, true}) {
      for (int k = 0; k < 100; ++k) {
        const Vec5 q = rng.full_q(), qd = rng.full_qd();
        const RefBodies ref(p, q, qd);
        const double T = kinetic_energy<double>(p, q, qd, loaded);
        EXPECT_NEAR(T, ref.T(loaded), 1e-12 * ref.T(loaded));
        EXPECT_NEAR(potential_energy<double>(p, q, loaded), ref.V(p, loaded), 1e-12 * std::abs(ref.V(p, loaded)) + 1e-12);
        const Vec2 c = center_of_mass<double>(p, q, loaded);
        EXPECT_NEAR(c(0), ref.com(loaded)(0), 1e-12 * (1 + std::abs(c(0))));
        EXPECT_NEAR(c(1), ref.com(loaded)(1), 1e-12);
      }
    }
  }
}

// n = d/dt(B qd)|_{qdd=0} - dT/dq + dV/dq (Euler-Lagrange, paper eq. 3), every term by central
// differences: d/dt(B qd) along the motion q + s qd, dT/dq and dV/dq of the independent body sums.
TEST(Model, BiasForcesFollowFromTheLagrangian) {
  double worst = 0;
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng(5);
    for (bool loaded : {false, true}) {
      for (int k = 0; k < 100; ++k) {
        const Vec5 q = rng.full_q(), qd = rng.full_qd();
        const double h = 1e-5;
        const Vec5 dBqd = (mass_matrix<double>(p, (q + h * qd).eval(), loaded) * qd -
                           mass_matrix<double>(p, (q - h * qd).eval(), loaded) * qd) /
                          (2 * h);
        Vec5 dT, dV;
        for (int i = 0; i < 5; ++i) {
          Vec5 dq = Vec5::Zero();
          dq(i) = h;
          dT(i) = (T_ref(p, q + dq, qd, loaded) - T_ref(p, q - dq, qd, loaded)) / (2 * h);
          dV(i) = (V_ref(p, q + dq, loaded) - V_ref(p, q - dq, loaded)) / (2 * h);
        }
        const Vec5 n_fd = dBqd - dT + dV;
        const Vec5 n = bias_forces<double>(p, q, qd, loaded);
        const double err = (n - n_fd).cwiseAbs().maxCoeff() / n.cwiseAbs().maxCoeff();
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-8) << p.name << " loaded=" << loaded << "\n n    " << n.transpose() << "\n n_fd "
                             << n_fd.transpose();
        // The gravity part alone: n(q, 0) = dV/dq.
        const Vec5 g = bias_forces<double>(p, q, Vec5::Zero().eval(), loaded);
        EXPECT_LT((g - dV).cwiseAbs().maxCoeff(), 1e-8 * g.cwiseAbs().maxCoeff());
      }
    }
  }
  RecordProperty("max_rel_diff_n_lagrangian", test::sci(worst));
}

// The ground dynamics (eqs. 5, 6) solve the full 5-row equations of motion
// B Q_r^T qdd_r + n = S u + A lambda with S = [1/r_w 0 0; 0 0 0; 0 0 0; 0 1 0; 0 0 1], A = [e_2 e_3].
TEST(Model, GroundDynamicsSatisfyTheFullEquationsOfMotion) {
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng(9);
    for (bool loaded : {false, true}) {
      for (int k = 0; k < 100; ++k) {
        const Vec6 x = rng.state();
        const Vec3 u = rng.input();
        const auto gd = ground_dynamics<double>(p, x, u, loaded);
        const Vec5 q = full(x.head<3>()), qd = full(x.tail<3>()), qdd = full(gd.qdd_r);
        Mat5 B;
        Vec5 n;
        mass_matrix_and_bias<double>(p, q, qd, loaded, &B, &n);
        Vec5 rhs;
        rhs << u(0) / p.r_w, gd.lambda(0), gd.lambda(1), u(1), u(2);
        const Vec5 lhs = B * qdd + n;
        EXPECT_LT((lhs - rhs).cwiseAbs().maxCoeff(), 1e-11 * (1 + rhs.cwiseAbs().maxCoeff()));
        // M and m are the Q_r blocks of B and n; qdd_r agrees with a library solve.
        const int r[3] = {0, 3, 4};
        for (int i = 0; i < 3; ++i) {
          EXPECT_EQ(gd.m(i), n(r[i]));
          for (int j = 0; j < 3; ++j) EXPECT_EQ(gd.M(i, j), B(r[i], r[j]));
        }
        const Vec3 Eu(u(0) / p.r_w, u(1), u(2));
        const Vec3 qdd_llt = gd.M.llt().solve(Eu - gd.m);
        EXPECT_LT((gd.qdd_r - qdd_llt).cwiseAbs().maxCoeff(), 1e-11 * (1 + qdd_llt.cwiseAbs().maxCoeff()));
        const Vec6 xd = state_derivative<double>(p, x, u, loaded);
        EXPECT_EQ(xd.head<3>(), x.tail<3>());
        EXPECT_EQ(xd.tail<3>(), gd.qdd_r);
        // Balance margins (eq. 10) and ZMP (eq. 13) from lambda.
        const Vec2 b = balance_margins<double>(p, x, u, loaded);
        EXPECT_NEAR(b(0), gd.lambda(1) - p.p_r * gd.lambda(0), 1e-9);
        EXPECT_NEAR(b(1), p.p_f * gd.lambda(0) - gd.lambda(1), 1e-9);
        EXPECT_DOUBLE_EQ(zmp<double>(gd.lambda), gd.lambda(1) / gd.lambda(0));
      }
    }
  }
}

// The wheel torque enters the x_b row only (the spec's S): it does not move lambda_theta directly,
// only through the accelerations it causes.
TEST(Model, WheelTorqueActsThroughTheBaseRowOnly) {
  const RobotParams p = paper_robot();
  test::Rng rng(13);
  const Vec6 x = rng.state();
  Vec3 u = rng.input();
  const auto a = ground_dynamics<double>(p, x, u, true);
  u(0) += 1.0;
  const auto b = ground_dynamics<double>(p, x, u, true);
  const Vec3 dqdd = b.qdd_r - a.qdd_r;
  EXPECT_LT((a.M * dqdd - Vec3(1.0 / p.r_w, 0, 0)).cwiseAbs().maxCoeff(), 1e-12);
}

struct Statics {
  Vec3 u;
  GroundDynamics<double> gd;
  Vec2 com;
};

// At rest with the arm torques that hold it (u1, u2 = the q1, q2 entries of n at rest, u_w = 0).
Statics at_rest_compensated(const RobotParams& p, const Vec3& q_r, bool loaded) {
  Statics s;
  const Vec5 q = full(q_r);
  const Vec5 n = bias_forces<double>(p, q, Vec5::Zero().eval(), loaded);
  s.u << 0.0, n(3), n(4);
  Vec6 x;
  x << q_r, Vec3::Zero();
  s.gd = ground_dynamics<double>(p, x, s.u, loaded);
  s.com = center_of_mass<double>(p, q, loaded);
  return s;
}

// Statics: lambda_z = total weight, lambda_theta = weight * (x_com - x_b), ZMP = x_com - x_b.
TEST(Model, StaticsGiveTheWeightAndTheCenterOfMassAsZmp) {
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng(17);
    for (bool loaded : {false, true}) {
      for (int k = 0; k < 50; ++k) {
        const Vec3 q_r = rng.state().head<3>();
        const Statics s = at_rest_compensated(p, q_r, loaded);
        const double W = p.total_mass(loaded) * p.g;
        const Vec2 com = RefBodies(p, full(q_r), Vec5::Zero()).com(loaded);
        EXPECT_LT(s.gd.qdd_r.cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_NEAR(s.gd.lambda(0), W, 1e-12 * W);
        EXPECT_NEAR(s.gd.lambda(1), W * (com(0) - q_r(0)), 1e-11);
        EXPECT_NEAR(zmp<double>(s.gd.lambda), com(0) - q_r(0), 1e-12);
        EXPECT_NEAR(zmp<double>(s.gd.lambda), s.com(0) - q_r(0), 1e-12);
      }
    }
  }
}

// The paper's initial state q_r = (9.3647, 1.4062, pi/2), at rest, loaded, arm gravity-compensated,
// on the paper robot. The CoM x relative to the contact, by hand from spec section 6 (c_bx = 0):
//   shoulder x = a3 cos psi; link-1 CoM and elbow along q1 = psi; link 2 along q1 + q2 = psi + pi/2.
TEST(Model, PaperInitialStateStatics) {
  const RobotParams p = paper_robot();
  const Vec3 q_r(9.3647, 1.4062, M_PI / 2);
  const Statics s = at_rest_compensated(p, q_r, true);
  const double xs = p.a3 * std::cos(p.psi), x1 = xs + p.c1 * std::cos(q_r(1)), xe = xs + p.h1 * std::cos(q_r(1));
  const double x2 = xe + p.c2 * std::cos(q_r(1) + q_r(2)), xp = xe + p.h2 * std::cos(q_r(1) + q_r(2));
  const double moment = p.m1 * x1 + p.m2 * x2 + p.m_p * xp;  // kg m, base term is m_b c_bx = 0
  EXPECT_NEAR(s.gd.lambda(0), 58.0 * 9.81, 1e-10);
  EXPECT_NEAR(s.gd.lambda(1), 9.81 * moment, 1e-12);
  EXPECT_NEAR(zmp<double>(s.gd.lambda), moment / 58.0, 1e-14);
  EXPECT_GT(zmp<double>(s.gd.lambda), p.p_r);  // balanced at the start
  EXPECT_LT(zmp<double>(s.gd.lambda), p.p_f);
  const Vec2 b = balance_margins_from_lambda<double>(p, s.gd.lambda);
  std::cout.precision(10);
  std::cout << "paper initial state (loaded, at rest, arm compensated): lambda_z = " << s.gd.lambda(0)
            << " N, lambda_theta = " << s.gd.lambda(1) << " N m, zmp = " << zmp<double>(s.gd.lambda)
            << " m, mu_r = " << b(0) << ", mu_f = " << b(1) << ", u = " << s.u.transpose() << std::endl;
  RecordProperty("lambda_z", test::sci(s.gd.lambda(0)));
  RecordProperty("lambda_theta", test::sci(s.gd.lambda(1)));
  RecordProperty("zmp", test::sci(zmp<double>(s.gd.lambda)));
}

// With u = 0 the reduced system is conservative (the ground constraint does no work, nothing
// dissipates): fixed-step RK4 with h = 1e-4 s keeps T + V constant to 1e-8 over 2 s.
TEST(Model, EnergyIsConservedWithoutInputs) {
  struct Case {
    RobotParams p;
    bool loaded;
  };
  const Case cases[] = {{paper_robot(), true}, {paper_robot(), false}, {test::generic_robot(), true}};
  for (const Case& c : cases) {
    Vec6 x;
    x << 9.3647, 1.4062, M_PI / 2, 0.3, 2.0, -3.0;
    const Vec3 u = Vec3::Zero();
    auto f = [&](const Vec6& y) { return state_derivative<double>(c.p, y, u, c.loaded); };
    auto energy = [&](const Vec6& y) {
      return kinetic_energy<double>(c.p, full(y.head<3>()), full(y.tail<3>()), c.loaded) +
             potential_energy<double>(c.p, full(y.head<3>()), c.loaded);
    };
    const double E0 = energy(x), h = 1e-4;
    double worst = 0, T_min = 1e300, T_max = 0;
    const Vec3 q_start = x.head<3>();
    for (int k = 0; k < 20000; ++k) {
      const Vec6 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      if (k % 100 == 99) {
        worst = std::max(worst, std::abs(energy(x) - E0) / std::abs(E0));
        const double T = kinetic_energy<double>(c.p, full(x.head<3>()), full(x.tail<3>()), c.loaded);
        T_min = std::min(T_min, T);
        T_max = std::max(T_max, T);
      }
    }
    EXPECT_LT(worst, 1e-8) << c.p.name << " loaded=" << c.loaded;
    // It kept moving: energy went back and forth between T and V, and the arm swung.
    EXPECT_GT(T_max - T_min, 1.0) << c.p.name << " T range [" << T_min << ", " << T_max << "] J";
    EXPECT_GT((x.head<3>() - q_start).cwiseAbs().maxCoeff(), 0.5);
  }
}

// End-effector position: the spec's closed form at z_b = theta_y = 0 (section 2); velocity J qd_r
// equals the time derivative of the position along the motion.
TEST(Model, EndEffectorKinematics) {
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng(19);
    for (int k = 0; k < 100; ++k) {
      const Vec6 x = rng.state();
      const Vec2 pe = ee_position<double>(p, x.head<3>().eval());
      const double q1 = x(1), q2 = x(2);
      EXPECT_NEAR(pe(0), x(0) + p.a3 * std::cos(p.psi) + p.h1 * std::cos(q1) + p.h2 * std::cos(q1 + q2), 1e-12);
      EXPECT_NEAR(pe(1), p.a3 * std::sin(p.psi) + p.h1 * std::sin(q1) + p.h2 * std::sin(q1 + q2), 1e-12);
      const double s = 1e-6;
      const Vec3 qa = x.head<3>() + s * x.tail<3>(), qb = x.head<3>() - s * x.tail<3>();
      const Vec2 v_fd = (ee_position<double>(p, qa) - ee_position<double>(p, qb)) / (2 * s);
      const Vec2 v = ee_velocity<double>(p, x);
      EXPECT_LT((v - v_fd).cwiseAbs().maxCoeff(), 1e-7 * (1 + v.norm()));
      const Vec2 v_ref = RefBodies(p, full(x.head<3>()), full(x.tail<3>())).v[3];
      EXPECT_LT((v - v_ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + v.norm()));
    }
  }
}

// Ballistic flight (eqs. 1-2): the ball is at z = 0 at t_f, t_f is the later root, and x_land is
// reached with the release velocity; the residual is x_land - x_goal.
TEST(Model, BallisticLandingPoint) {
  const RobotParams p = paper_robot();
  test::Rng rng(23);
  for (int k = 0; k < 100; ++k) {
    const Vec6 x = rng.state();
    const auto b = ballistic<double>(p, x);
    EXPECT_EQ(b.p0, ee_position<double>(p, x.head<3>().eval()));
    EXPECT_EQ(b.v0, ee_velocity<double>(p, x));
    ASSERT_GT(b.p0(1), 0.0);
    EXPECT_GT(b.t_f, 0.0);
    EXPECT_NEAR(b.p0(1) + b.v0(1) * b.t_f - 0.5 * p.g * b.t_f * b.t_f, 0.0, 1e-12);
    EXPECT_NEAR(b.x_land, b.p0(0) + b.v0(0) * b.t_f, 1e-12);
    EXPECT_NEAR(ballistic_residual<double>(p, x, 12.5), b.x_land - 12.5, 1e-12);
  }
  // A horizontal throw from height z0 flies sqrt(2 z0 / g): the arm stretched forward (q1 = q2 = 0)
  // moving the base only, so the release velocity is (xd_b, 0).
  Vec6 x;
  x << 9.0, 0.0, 0.0, 0.8, 0.0, 0.0;
  const auto b = ballistic<double>(p, x);
  const double z0 = p.a3 * std::sin(p.psi);
  EXPECT_NEAR(b.t_f, std::sqrt(2 * z0 / p.g), 1e-14);
  EXPECT_NEAR(b.x_land, 9.0 + p.a3 * std::cos(p.psi) + p.h1 + p.h2 + 0.8 * std::sqrt(2 * z0 / p.g), 1e-13);
}

// ballistic() against the paper's own figures (spec, "reported results"): each approach's release velocity
// and flight time put its release, by eq. (1), at z0 = g t_f^2 / 2 - zdot0 t_f. A state of the default robot
// with its end effector there and that velocity must give back the flight time (the root of eq. (1)'s
// quadratic) and the table's range, within what rounding the table's inputs to four decimals allows.
// Approach 0's release (z0 = 1.99 m) is above the default robot's reach (the paper's robot is its own).
TEST(Model, BallisticGivesThePapersFlightTimesAndRanges) {
  const RobotParams p = paper_robot();
  struct Row {
    const char* approach;
    double vx, vz, tf, range;
  };
  for (const Row& row : {Row{"A1", 4.8297, 0.1100, 0.6174, 2.9817}, Row{"A2", 4.6793, 0.3393, 0.6439, 3.0130}}) {
    SCOPED_TRACE(row.approach);
    const double z0 = p.g * row.tf * row.tf / 2 - row.vz * row.tf;
    // q1 by bisection so that the end effector of the stretched arm (q2 = 0) is at height z0.
    auto height = [&](double q1) { return ee_position<double>(p, Vec3(9.3647, q1, 0.0))(1) - z0; };
    double lo = 0.0, hi = 1.5707963267948966;
    ASSERT_LT(height(lo) * height(hi), 0.0) << "z0 = " << z0 << " m is out of the arm's reach";
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (height(lo) * height(mid) <= 0 ? hi : lo) = mid;
    }
    const Vec3 q(9.3647, 0.5 * (lo + hi), 0.0);
    // Base and shoulder rates giving the release velocity (the stretched arm's q1 and q2 columns are
    // parallel): J(q)[:, 0:1] (xd_b, q1d) = v, q2d = 0.
    const M23<double> J = ee_jacobian<double>(p, q);
    const Eigen::Vector2d qd = J.leftCols<2>().fullPivLu().solve(Eigen::Vector2d(row.vx, row.vz));
    Vec6 x;
    x.head<3>() = q, x.segment<2>(3) = qd, x(5) = 0.0;  // not `x << q, qd, 0.0`: GCC 12's -Warray-bounds on its AVX copy
    ASSERT_LT((ee_velocity<double>(p, x) - Eigen::Vector2d(row.vx, row.vz)).norm(), 1e-12);
    const auto b = ballistic<double>(p, x);
    EXPECT_NEAR(b.p0(1), z0, 1e-12);
    EXPECT_NEAR(b.t_f, row.tf, 1e-12);
    // range = vx t_f; the table rounds vx, t_f and the range each to 5e-5
    EXPECT_NEAR(b.x_land - b.p0(0), row.range, 5e-5 * (1 + row.vx + row.tf));
  }
}

}  // namespace
}  // namespace tb::test_model
