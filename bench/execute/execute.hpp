// Closed-loop execution of a plan in MuJoCo with contacts (robot_mjcf): the planned torques as feedforward
// (zero-order hold per interval) plus a tracking controller, torques clipped to the bounds; and what the
// robot did: landing error, support forces, tilt, the tracking torque, end speed, and the `executable`
// verdict. The plan's own sensitivity of the landing point to a state error is reported beside it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/execute/mjcf.hpp"
#include "problem/ocp/ocp.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb {

/// What is executed: a planned motion with its robot, bounds and goal.
struct Plan {
  RobotParams robot;
  OcpBounds bounds;
  Trajectory motion;      ///< knots t_i (uniform delta), states x_i, inputs u_i (N of them)
  int release_index = 0;  ///< the ball leaves at knot k: intervals i < k loaded (spec section 7)
  double goal = 0;        ///< x_goal [m]
};

/// The plan of a scenario's motion: its robot, bounds and goal (Scenario::goal: the goal the motion was solved for).
Plan make_plan(const Scenario& s, const Trajectory& motion, int release_index);

/// Options; the defaults are those of `throwbench execute`.
struct ExecuteOptions {
  bool tracking = true;   ///< false: open loop, the planned torques only
  /// Tracking law u = u_i + E^{-1} M(x) (Kp e + Kd e_dot) around the plan's own flow (see execute_plan),
  /// Kp = omega^2, Kd = 2 zeta omega on each of (x_b, q1, q2): a critically damped error of 1/omega = 67 ms.
  double omega = 15.0;    ///< [rad/s]
  double zeta = 1.0;
  double max_timestep = 2.5e-4;  ///< MuJoCo's step is delta / ceil(delta / max_timestep) [s]
  double settle_time = 0.1;      ///< before t = 0 the robot settles on its contacts, held at x_0 [s] (50 contact time constants)
  double flight_limit = 5.0;     ///< after the motion's end the ball is followed at most this long [s]
  // The executable rule.
  double landing_tol = 0.02;     ///< |x_land - x_goal| <= landing_tol [m]
  double rest_tol = 0.05;        ///< ||qd_r(T)|| <= rest_tol [mixed m/s, rad/s]
  double min_support_force = 0;  ///< every support's normal force > this throughout [0, T] [N]
  double sample_dt = 2.5e-3;     ///< time-series sampling period [s]
  MjcfOptions mjcf;              ///< contacts (timestep is set from max_timestep)
};

/// One time-series row (execution.csv).
struct ExecutionSample {
  double t = 0;
  Vec6 x_plan, x;                 ///< the plan's flow and the executed reduced state
  double z_b = 0, theta_y = 0;
  Vec2 ball_plan, ball;           ///< planned (end effector, then the ballistic flight) and executed ball
  Vec3 u_plan, u;                 ///< feedforward and applied (clipped) torques
  double f_wheel = 0, f_rear = 0, f_front = 0;  ///< support normal forces [N]
  double moment_supports = 0;                   ///< their moment about the wheel's contact [N m]
  double lambda_z = 0, lambda_theta = 0;        ///< the model's (eq. 6) at the executed state and torque
};

struct ExecutionResult {
  bool tracking = true;
  bool executable = false;
  std::string reasons;          ///< why not executable ("" when it is), e.g. "landing 0.31 m; front caster lifts"
  // Landing (spec section 5).
  double landing_x = 0, landing_error = 0;  ///< executed; NaN if the ball never reached z = 0
  double planned_landing_x = 0;             ///< the ballistic landing of the planned release state x_k
  // Supports and tilt over [0, T].
  double min_f_wheel = 0, min_f_rear = 0, min_f_front = 0;
  double max_tilt = 0;          ///< max |theta_y| [rad]
  double max_lift = 0;          ///< max z of a support point above the ground (0 while in contact) [m]
  // Tracking.
  Vec3 du_max = Vec3::Zero(), du_rms = Vec3::Zero();  ///< the torque added to the plan, per input [N m]
  double max_tracking_error = 0;                      ///< max |q_r - q_r,plan| over [0, T] (mixed m, rad)
  // Torques.
  bool plan_within_bounds = true;  ///< the planned torques lie in the bounds (1e-6 relative)
  double saturated_fraction = 0;   ///< fraction of steps where a commanded torque was clipped
  double max_command_ratio = 0;    ///< max |u_commanded| / u_max
  // End.
  double end_speed = 0;            ///< ||qd_r(T)||
  Vec6 end_state = Vec6::Zero();
  // The plan's sensitivity: max over knots i <= k of ||d x_land / d x_i|| (open loop, the plan's flow).
  double sensitivity = 0;
  int sensitivity_knot = 0;
  int steps = 0, warnings = 0;
  double timestep = 0;
  std::vector<ExecutionSample> samples;
};

/// Executes `plan` in MuJoCo. Before t = 0 the robot settles on its contacts for settle_time, held at x_0 by
/// the tracking law; then for t in [t_i, t_{i+1}) the applied torque is clip(u_i + du, bounds), where (when
/// tracking) du = E^{-1} M(x)(Kp (q_ref - q) + Kd (qd_ref - qd)), M the reduced inertia of eq. 5 at the
/// measured state (loaded while the ball is held) and x_ref the plan's flow from x_i under u_i (RK4 at
/// MuJoCo's step, the model of problem/model). The grip opens at t_k (at T when k = N). After T the arm is held (tracking
/// law to x_N) while the ball is followed to z = 0. Throws std::invalid_argument for a malformed plan.
ExecutionResult execute_plan(const Plan& plan, const ExecuteOptions& opt = {});
/// The result of an execution that was attempted and could not run (execute_plan threw): not executable,
/// `reasons` "execution failed: <why>", every figure NaN (nothing was measured).
ExecutionResult failed_execution(const std::string& why);

/// ||d x_land / d x_i|| for the knots i = 0..k, the landing point's sensitivity to a state error at knot i
/// under the plan's fixed torques: the ballistic gradient at x_k (eq. 16, central differences) times the
/// product of the interval Jacobians of the model's flow (RK4, 10 substeps, central differences).
/// ExecutionResult::sensitivity is its maximum.
std::vector<double> landing_sensitivities(const Plan& plan);

/// execution.json: every figure of r (not the samples), with the options' rule.
nlohmann::ordered_json to_json(const ExecutionResult& r, const ExecuteOptions& opt);
/// One line: "executable|not executable (closed loop|open loop): landing error ..., min support ..., ...".
std::string one_line_summary(const ExecutionResult& r);
/// execution.csv's columns and a sample's fields in that order.
const std::vector<std::string>& execution_columns();
std::vector<double> execution_fields(const ExecutionSample& s);

}  // namespace tb
