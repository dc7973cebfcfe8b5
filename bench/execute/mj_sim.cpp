#include "bench/execute/mj_sim.hpp"

#include <mujoco/mujoco.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace tb {
namespace {

int id_of(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw std::logic_error(std::string("mujoco model: no object named ") + name);
  return id;
}

}  // namespace

mjModel* load_mjcf(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), "robot.xml", static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("mujoco: cannot create the in-memory file");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "robot.xml")], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML("robot.xml", vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("mujoco: cannot load the robot's MJCF: ") + error);
  return m;
}

MjSim::MjSim(const RobotParams& p, const MjcfOptions& o) : r_w_(p.r_w) {
  m_ = load_mjcf(robot_mjcf(p, o));
  d_ = mj_makeData(m_);
  const char* joints[5] = {"x_b", "z_b", "theta_y", "q1", "q2"};
  for (int i = 0; i < 5; ++i) {
    const int j = id_of(m_, mjOBJ_JOINT, joints[i]);
    qadr_[i] = m_->jnt_qposadr[j];
    vadr_[i] = m_->jnt_dofadr[j];
  }
  const int jw = id_of(m_, mjOBJ_JOINT, "wheel");
  wheel_q_ = m_->jnt_qposadr[jw];
  wheel_v_ = m_->jnt_dofadr[jw];
  const char* balls[2] = {"ball_x", "ball_z"};
  for (int i = 0; i < 2; ++i) {
    const int j = id_of(m_, mjOBJ_JOINT, balls[i]);
    ball_q_[i] = m_->jnt_qposadr[j];
    ball_v_[i] = m_->jnt_dofadr[j];
  }
  const int ball = id_of(m_, mjOBJ_BODY, "ball");
  ball0_[0] = m_->body_pos[3 * ball];
  ball0_[1] = m_->body_pos[3 * ball + 2];
  geom_wheel_ = id_of(m_, mjOBJ_GEOM, "wheel");
  geom_rear_ = id_of(m_, mjOBJ_GEOM, "caster_rear");
  geom_front_ = id_of(m_, mjOBJ_GEOM, "caster_front");
  ground_ = id_of(m_, mjOBJ_GEOM, "ground");
  site_ee_ = id_of(m_, mjOBJ_SITE, "ee");
  grip_ = id_of(m_, mjOBJ_EQUALITY, "grip");
  mj_forward(m_, d_);
}

MjSim::~MjSim() {
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

void MjSim::set_state(const Vec5& q, const Vec5& qd) {
  for (int i = 0; i < 5; ++i) {
    d_->qpos[qadr_[i]] = q(i);
    d_->qvel[vadr_[i]] = qd(i);
  }
  d_->qvel[wheel_v_] = qd(0) / r_w_;  // rolling towards +x turns the wheel positively about +y
  if (holding()) {
    mj_kinematics(m_, d_);
    mj_comPos(m_, d_);
    mj_comVel(m_, d_);
    mjtNum v[6];
    mj_objectVelocity(m_, d_, mjOBJ_SITE, site_ee_, v, 0);  // (angular, linear) in the world frame
    d_->qpos[ball_q_[0]] = d_->site_xpos[3 * site_ee_] - ball0_[0];
    d_->qpos[ball_q_[1]] = d_->site_xpos[3 * site_ee_ + 2] - ball0_[1];
    d_->qvel[ball_v_[0]] = v[3];
    d_->qvel[ball_v_[1]] = v[5];
  }
  mj_forward(m_, d_);
}

Vec5 MjSim::q() const {
  Vec5 q;
  for (int i = 0; i < 5; ++i) q(i) = d_->qpos[qadr_[i]];
  return q;
}

Vec5 MjSim::qd() const {
  Vec5 v;
  for (int i = 0; i < 5; ++i) v(i) = d_->qvel[vadr_[i]];
  return v;
}

Vec6 MjSim::reduced_state() const {
  const Vec5 a = q(), b = qd();
  Vec6 x;
  x << a(0), a(3), a(4), b(0), b(3), b(4);
  return x;
}

void MjSim::step(const Vec3& u) {
  mju_zero(d_->qfrc_applied, m_->nv);
  d_->qfrc_applied[wheel_v_] = u(0);
  d_->qfrc_applied[vadr_[3]] = u(1);
  d_->qfrc_applied[vadr_[4]] = u(2);
  mj_step(m_, d_);
}

void MjSim::release() { m_->eq_active[grip_] = 0; }
bool MjSim::holding() const { return m_->eq_active[grip_] != 0; }

Vec2 MjSim::ball_position() const {
  return Vec2(ball0_[0] + d_->qpos[ball_q_[0]], ball0_[1] + d_->qpos[ball_q_[1]]);
}
Vec2 MjSim::ball_velocity() const { return Vec2(d_->qvel[ball_v_[0]], d_->qvel[ball_v_[1]]); }
Vec2 MjSim::ee_position() const { return Vec2(d_->site_xpos[3 * site_ee_], d_->site_xpos[3 * site_ee_ + 2]); }

SupportForces MjSim::supports() const {
  SupportForces f;
  // The wheel's contact point in the world: the reference of the moment, as for lambda_theta.
  const double x0 = d_->qpos[qadr_[0]];
  for (int c = 0; c < d_->ncon; ++c) {
    const mjContact& con = d_->contact[c];
    const int other = con.geom1 == ground_ ? con.geom2 : con.geom2 == ground_ ? con.geom1 : -1;
    if (other < 0) continue;
    mjtNum r[6];
    mj_contactForce(m_, d_, c, r);  // r[0]: normal force along the contact frame's first axis (the plane's +z)
    if (other == geom_wheel_) f.wheel += r[0];
    else if (other == geom_rear_) f.rear += r[0];
    else if (other == geom_front_) f.front += r[0];
    else continue;
    f.moment += (con.pos[0] - x0) * r[0];
  }
  return f;
}

double MjSim::time() const { return d_->time; }
void MjSim::set_time(double t) { d_->time = t; }

int MjSim::warnings() const {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += d_->warning[i].number;
  return n;
}

}  // namespace tb
