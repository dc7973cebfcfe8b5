// A compiled MuJoCo model of robot_mjcf and its data, with the robot's coordinates, inputs and support
// forces by their spec names.
#pragma once

#include <array>
#include <memory>

#include "bench/execute/mjcf.hpp"
#include "problem/model/ad.hpp"

struct mjModel_;
struct mjData_;

namespace tb {

/// Normal forces of the ground on the three supports [N] (0 for a support out of contact).
struct SupportForces {
  double wheel = 0, rear = 0, front = 0;
  double total() const { return wheel + rear + front; }
  /// Moment of the normal forces about the driving-wheel contact point, from the contacts' world x
  /// relative to the wheel's contact (counter-clockwise positive, as lambda_theta, eq. 6) [N m].
  double moment = 0;
};

/// Compiles an MJCF text with MuJoCo (from an in-memory file); the caller owns the model (mj_deleteModel).
/// Throws std::runtime_error with MuJoCo's message when it does not compile.
mjModel_* load_mjcf(const std::string& xml);

class MjSim {
 public:
  explicit MjSim(const RobotParams& p, const MjcfOptions& o = {});
  ~MjSim();
  MjSim(const MjSim&) = delete;
  MjSim& operator=(const MjSim&) = delete;

  /// Sets q = (x_b, z_b, theta_y, q1, q2) and qd, the wheel rolling without slip (its rate -xd_b / r_w),
  /// and, while held, the ball at the end effector with its velocity; then mj_forward.
  void set_state(const Vec5& q, const Vec5& qd);
  Vec5 q() const;
  Vec5 qd() const;
  /// Reduced state (x_b, q1, q2, their rates).
  Vec6 reduced_state() const;
  /// One step with u = (u_w, u1, u2) applied on the wheel, q1 and q2 joints.
  void step(const Vec3& u);
  /// Deactivates the grip: the ball flies from now on.
  void release();
  bool holding() const;
  /// Ball position and velocity (x, z) in the world.
  Vec2 ball_position() const;
  Vec2 ball_velocity() const;
  /// End-effector position (site "ee").
  Vec2 ee_position() const;
  /// Normal forces of the last mj_forward / mj_step's contacts.
  SupportForces supports() const;
  double time() const;
  void set_time(double t);
  /// Sum of MuJoCo's warnings (bad qacc, solver instability...): nonzero means the simulation went wrong.
  int warnings() const;
  const mjModel_* model() const { return m_; }

 private:
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  double r_w_ = 0;
  int qadr_[5]{}, vadr_[5]{}, wheel_q_ = 0, wheel_v_ = 0, ball_q_[2]{}, ball_v_[2]{};
  int geom_wheel_ = 0, geom_rear_ = 0, geom_front_ = 0, ground_ = 0, site_ee_ = 0, grip_ = 0;
  double ball0_[2]{};  // the ball body's frame position (its slide joints' zero)
};

}  // namespace tb
