// The model's B(q) and n(q, qd) against an engine this project did not write: MuJoCo's
// composite-rigid-body mass matrix (mj_fullM) and recursive-Newton-Euler bias (qfrc_bias) of the
// same robot built as MJCF (spec sections 2-3, paper eq. 3).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "bench/execute/mj_sim.hpp"
#include "problem/model/model.hpp"
#include "tests/problem/test_model_fixtures.hpp"

namespace tb::test_mujoco {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// MJCF of the spec's robot. The base carries slide-x, slide-z and a hinge at the contact point, so its
// frame origin is the driving-wheel contact (x_b, z_b) and the hinge is theta_y. The spec's angles turn
// +x towards +z, a rotation about -y, hence axis "0 -1 0" on every hinge. The plane is MuJoCo's x-z.
// Bodies carry explicit inertials (no geoms, contacts disabled); the payload is a welded point mass
// at the end effector (MuJoCo accepts zero inertia on a body without joints).
std::string robot_mjcf(const RobotParams& p, bool loaded) {
  auto inertial = [](double cx, double cz, double m, double I) {
    return "<inertial pos=\"" + num(cx) + " 0 " + num(cz) + "\" mass=\"" + num(m) + "\" diaginertia=\"" + num(I) +
           " " + num(I) + " " + num(I) + "\"/>\n";
  };
  std::string x;
  x += "<mujoco model=\"throwbench\">\n";
  x += "<compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  x += "<option gravity=\"0 0 " + num(-p.g) + "\"><flag contact=\"disable\"/></option>\n";
  x += "<default><joint armature=\"0\" damping=\"0\" stiffness=\"0\" frictionloss=\"0\"/></default>\n";
  x += "<worldbody>\n<body name=\"base\" pos=\"0 0 0\">\n";
  x += "<joint name=\"x_b\" type=\"slide\" axis=\"1 0 0\" pos=\"0 0 0\" ref=\"0\"/>\n";
  x += "<joint name=\"z_b\" type=\"slide\" axis=\"0 0 1\" pos=\"0 0 0\" ref=\"0\"/>\n";
  x += "<joint name=\"theta_y\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0\" ref=\"0\"/>\n";
  x += inertial(p.c_bx, p.c_bz, p.m_b, p.I_b);
  x += "<body name=\"link1\" pos=\"" + num(p.a3 * std::cos(p.psi)) + " 0 " + num(p.a3 * std::sin(p.psi)) + "\">\n";
  x += "<joint name=\"q1\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0\" ref=\"0\"/>\n";
  x += inertial(p.c1, 0.0, p.m1, p.I1);
  x += "<body name=\"link2\" pos=\"" + num(p.h1) + " 0 0\">\n";
  x += "<joint name=\"q2\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0\" ref=\"0\"/>\n";
  x += inertial(p.c2, 0.0, p.m2, p.I2);
  if (loaded) x += "<body name=\"payload\" pos=\"" + num(p.h2) + " 0 0\">\n" + inertial(0, 0, p.m_p, 0) + "</body>\n";
  x += "</body>\n</body>\n</body>\n</worldbody>\n</mujoco>\n";
  return x;
}

// A compiled MuJoCo model and its data, loaded from an in-memory file.
class MjRobot {
 public:
  MjRobot(const RobotParams& p, bool loaded) {
    model_ = load_mjcf(robot_mjcf(p, loaded));
    data_ = mj_makeData(model_);
  }
  ~MjRobot() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  MjRobot(const MjRobot&) = delete;
  MjRobot& operator=(const MjRobot&) = delete;

  const mjModel* model() const { return model_; }

  // B and n from MuJoCo at (q, qd): mj_forward runs kinematics, the CRB mass matrix and the RNE bias.
  void evaluate(const Vec5& q, const Vec5& qd, Mat5& B, Vec5& n) {
    for (int i = 0; i < 5; ++i) {
      data_->qpos[i] = q(i);
      data_->qvel[i] = qd(i);
    }
    mj_forward(model_, data_);
    double full[25];
    mj_fullM(model_, full, data_->qM);
    for (int i = 0; i < 5; ++i) {
      n(i) = data_->qfrc_bias[i];
      for (int j = 0; j < 5; ++j) B(i, j) = full[5 * i + j];
    }
  }

  Vec3 body_com(const char* name) const {
    const int id = mj_name2id(model_, mjOBJ_BODY, name);
    return Vec3(data_->xipos[3 * id], data_->xipos[3 * id + 1], data_->xipos[3 * id + 2]);
  }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
};

double max_abs(const Eigen::MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

TEST(MuJoCo, ModelHasTheSpecJointsAndMasses) {
  const RobotParams p = paper_robot();
  MjRobot mj(p, true);
  ASSERT_EQ(mj.model()->nq, 5);
  ASSERT_EQ(mj.model()->nv, 5);
  double total = 0;
  for (int b = 0; b < mj.model()->nbody; ++b) total += mj.model()->body_mass[b];
  EXPECT_DOUBLE_EQ(total, p.total_mass(true));
}

// The MuJoCo model places the bodies where the spec does: a check of the MJCF itself, so that the
// comparison below compares the same robot.
TEST(MuJoCo, BodyPositionsMatchTheSpecAtARandomState) {
  const RobotParams p = test::generic_robot();
  MjRobot mj(p, true);
  test::Rng rng(7);
  const Vec5 q = rng.full_q();
  Mat5 B;
  Vec5 n;
  mj.evaluate(q, Vec5::Zero(), B, n);
  const double th = q(2), a1 = q(2) + q(3), a2 = q(2) + q(3) + q(4);
  const Vec2 p0(q(0), q(1));
  const Vec2 ps = p0 + p.a3 * Vec2(std::cos(th + p.psi), std::sin(th + p.psi));
  const Vec2 p2 = ps + p.h1 * Vec2(std::cos(a1), std::sin(a1));
  const Vec2 pe = p2 + p.h2 * Vec2(std::cos(a2), std::sin(a2));
  const Vec2 cb = p0 + Vec2(std::cos(th) * p.c_bx - std::sin(th) * p.c_bz, std::sin(th) * p.c_bx + std::cos(th) * p.c_bz);
  const Vec2 c1 = ps + p.c1 * Vec2(std::cos(a1), std::sin(a1));
  const Vec2 c2 = p2 + p.c2 * Vec2(std::cos(a2), std::sin(a2));
  const std::pair<const char*, Vec2> expect[] = {{"base", cb}, {"link1", c1}, {"link2", c2}, {"payload", pe}};
  for (const auto& [name, c] : expect) {
    const Vec3 m = mj.body_com(name);
    EXPECT_NEAR(m(0), c(0), 1e-12) << name;
    EXPECT_NEAR(m(1), 0.0, 1e-12) << name;
    EXPECT_NEAR(m(2), c(1), 1e-12) << name;
  }
}

// B and n at random full states (z_b, theta_y != 0 too), loaded and unloaded, both robots: the
// relative difference (max-abs entry of the difference over the max-abs entry of MuJoCo's) stays
// below 1e-9. The largest one seen is printed and recorded.
TEST(MuJoCo, MassMatrixAndBiasForcesMatchAtRandomStates) {
  double worst_B = 0, worst_n = 0;
  int cases = 0;
  for (const RobotParams& p : test::test_robots()) {
    for (bool loaded : {false, true}) {
      MjRobot mj(p, loaded);
      test::Rng rng(loaded ? 11u : 12u);
      for (int k = 0; k < 200; ++k) {
        const Vec5 q = rng.full_q();
        const Vec5 qd = rng.full_qd();
        Mat5 B_mj, B;
        Vec5 n_mj, n;
        mj.evaluate(q, qd, B_mj, n_mj);
        mass_matrix_and_bias<double>(p, q, qd, loaded, &B, &n);
        const double eB = max_abs(B - B_mj) / max_abs(B_mj);
        const double en = max_abs(n - n_mj) / max_abs(n_mj);
        worst_B = std::max(worst_B, eB);
        worst_n = std::max(worst_n, en);
        ++cases;
        ASSERT_LT(eB, 1e-9) << p.name << " loaded=" << loaded << " q=" << q.transpose() << "\nB=\n"
                            << B << "\nMuJoCo:\n"
                            << B_mj;
        ASSERT_LT(en, 1e-9) << p.name << " loaded=" << loaded << " q=" << q.transpose()
                            << " qd=" << qd.transpose() << "\nn=" << n.transpose() << "\nMuJoCo: " << n_mj.transpose();
      }
    }
  }
  std::cout << "MuJoCo comparison over " << cases << " states: largest relative difference B " << worst_B << ", n "
            << worst_n << std::endl;
  RecordProperty("max_rel_diff_B", test::sci(worst_B));
  RecordProperty("max_rel_diff_n", test::sci(worst_n));
}

// Gravity alone (qd = 0) and velocity alone (g = 0) separately, so that one term cannot hide the
// other's error behind its larger magnitude.
TEST(MuJoCo, GravityAndVelocityTermsMatchSeparately) {
  for (bool loaded : {false, true}) {
    RobotParams p = test::generic_robot();
    MjRobot mj(p, loaded);
    RobotParams p0 = p;
    p0.g = 0.0;
    MjRobot mj0(p0, loaded);
    test::Rng rng(21);
    for (int k = 0; k < 50; ++k) {
      const Vec5 q = rng.full_q();
      const Vec5 qd = rng.full_qd();
      Mat5 B;
      Vec5 n_grav, n_vel;
      mj.evaluate(q, Vec5::Zero(), B, n_grav);
      mj0.evaluate(q, qd, B, n_vel);
      const Vec5 g_model = bias_forces<double>(p, q, Vec5::Zero().eval(), loaded);
      const Vec5 c_model = bias_forces<double>(p0, q, qd, loaded);
      EXPECT_LT(max_abs(g_model - n_grav) / max_abs(n_grav), 1e-9) << "loaded=" << loaded;
      EXPECT_LT(max_abs(c_model - n_vel) / max_abs(n_vel), 1e-9) << "loaded=" << loaded;
    }
  }
}

}  // namespace
}  // namespace tb::test_mujoco
