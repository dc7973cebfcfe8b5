#include "bench/execute/execute.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "bench/execute/mj_sim.hpp"
#include "problem/common/text.hpp"
#include "problem/model/model.hpp"

namespace tb {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_plan(const Plan& p) {
  const auto& m = p.motion;
  if (m.u.empty() || m.x.size() != m.u.size() + 1 || m.t.size() != m.x.size())
    throw std::invalid_argument("plan: expected N >= 1 inputs, N + 1 states and N + 1 knot times");
  if (p.release_index < 1 || p.release_index > static_cast<int>(m.u.size()))
    throw std::invalid_argument("plan: release knot " + std::to_string(p.release_index) + " outside 1.." +
                                std::to_string(m.u.size()) + " (N, the plan's intervals)");
  const double delta = m.t[1] - m.t[0];
  for (std::size_t i = 0; i + 1 < m.t.size(); ++i)
    if (!(std::abs(m.t[i + 1] - m.t[i] - delta) <= 1e-9 * std::max(1.0, delta * 1e3)))
      throw std::invalid_argument("plan: knot times are not uniform (at knot " + std::to_string(i) + ")");
  if (!(delta > 0)) throw std::invalid_argument("plan: knot times do not increase");
  for (const Vec6& x : m.x)
    if (!x.allFinite()) throw std::invalid_argument("plan: a state is not finite");
  for (const Vec3& u : m.u)
    if (!u.allFinite()) throw std::invalid_argument("plan: an input is not finite");
}

// One RK4 step of the model's ground dynamics (eq. 5): the plan's flow between knots.
Vec6 rk4(const RobotParams& r, const Vec6& x, const Vec3& u, double h, bool loaded) {
  auto f = [&](const Vec6& y) { return state_derivative<double>(r, y, u, loaded); };
  const Vec6 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
  return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

Vec6 flow(const RobotParams& r, Vec6 x, const Vec3& u, double delta, bool loaded, int substeps) {
  for (int s = 0; s < substeps; ++s) x = rk4(r, x, u, delta / substeps, loaded);
  return x;
}

// du = E^{-1} M(x) (Kp (q_ref - q) + Kd (qd_ref - qd)), E = diag(1/r_w, 1, 1) (eq. 5).
Vec3 tracking_torque(const RobotParams& r, const ExecuteOptions& o, const Vec6& x, const Vec6& x_ref, bool loaded) {
  const double kp = o.omega * o.omega, kd = 2.0 * o.zeta * o.omega;
  const Vec3 a = kp * (x_ref.head<3>() - x.head<3>()) + kd * (x_ref.tail<3>() - x.tail<3>());
  Vec3 du = ground_dynamics<double>(r, x, Vec3::Zero().eval(), loaded).M * a;
  du(0) *= r.r_w;
  return du;
}

// The torque that holds x at rest: E u = m(x) (eq. 5 with qdd_r = 0).
Vec3 holding_torque(const RobotParams& r, const Vec6& x, bool loaded) {
  Vec3 u = ground_dynamics<double>(r, x, Vec3::Zero().eval(), loaded).m;
  u(0) *= r.r_w;
  return u;
}

Vec3 clip(const Vec3& u, const OcpBounds& b) { return u.cwiseMax(b.u_min).cwiseMin(b.u_max); }

Vec5 full(const Vec6& x, double z_b, double theta) {
  Vec5 q;
  q << x(0), z_b, theta, x(1), x(2);
  return q;
}

// Before t = 0: the robot settles on its contacts, held at x_0; then x_b, q1, q2 and all rates are reset to
// the plan's x_0, keeping the settled z_b and theta_y (the contacts' compression under the robot's weight).
void settle(MjSim& sim, const Plan& p, const ExecuteOptions& o, double dt) {
  const Vec6& x0 = p.motion.x[0];
  sim.set_state(full(x0, 0, 0), Vec5::Zero());
  const Vec3 hold = holding_torque(p.robot, x0, true);
  for (int s = 0; s * dt < o.settle_time; ++s)
    sim.step(clip(hold + tracking_torque(p.robot, o, sim.reduced_state(), x0, true), p.bounds));
  const Vec5 q = sim.q();
  Vec5 qd;
  qd << x0(3), 0, 0, x0(4), x0(5);
  sim.set_state(full(x0, q(1), q(2)), qd);
  sim.set_time(0);
}

// Heights of the support points above the ground (the base's frame origin is the wheel's contact).
double max_support_height(const RobotParams& r, const Vec5& q) {
  const double s = std::sin(q(2));
  return std::max({q(1), q(1) + r.p_r * s, q(1) + r.p_f * s});
}

struct Accumulator {
  double du2[3] = {0, 0, 0};
  long steps = 0, saturated = 0;
};

void add_reason(std::string& reasons, const std::string& r) { reasons += (reasons.empty() ? "" : "; ") + r; }

std::string fmt(const char* f, double v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void judge(ExecutionResult& r, const ExecuteOptions& o) {
  r.executable = false;
  std::string& why = r.reasons;
  why.clear();
  if (!std::isfinite(r.landing_x)) add_reason(why, "the ball never landed");
  else if (std::abs(r.landing_error) > o.landing_tol) add_reason(why, fmt("lands %.3g m from the goal", r.landing_error));
  const std::pair<const char*, double> sup[] = {
      {"wheel", r.min_f_wheel}, {"rear caster", r.min_f_rear}, {"front caster", r.min_f_front}};
  for (const auto& [name, f] : sup)
    if (!(f > o.min_support_force)) add_reason(why, std::string(name) + fmt(" unloaded (min %.3g N)", f));
  if (!(r.end_speed <= o.rest_tol)) add_reason(why, fmt("end speed %.3g", r.end_speed));
  if (!r.plan_within_bounds) add_reason(why, "planned torques outside the bounds");
  if (r.warnings > 0) add_reason(why, "simulation warnings");
  r.executable = why.empty();
}

}  // namespace

Plan make_plan(const Scenario& s, const Trajectory& motion, int release_index) {
  Plan p;
  p.robot = s.robot;
  p.bounds = s.bounds;
  p.motion = motion;
  p.release_index = release_index;
  p.goal = s.goal;
  return p;
}

std::vector<double> landing_sensitivities(const Plan& plan) {
  check_plan(plan);
  const RobotParams& r = plan.robot;
  const int k = plan.release_index;
  const double delta = plan.motion.t[1] - plan.motion.t[0];
  auto step_of = [](double v) { return 1e-6 * (1.0 + std::abs(v)); };
  Eigen::Matrix<double, 1, 6> g;
  const Vec6& xk = plan.motion.x[k];
  for (int j = 0; j < 6; ++j) {
    Vec6 a = xk, b = xk;
    const double h = step_of(xk(j));
    a(j) += h;
    b(j) -= h;
    g(j) = (ballistic<double>(r, a).x_land - ballistic<double>(r, b).x_land) / (2 * h);
  }
  std::vector<double> out(k + 1);
  out[k] = g.norm();
  for (int i = k - 1; i >= 0; --i) {
    const Vec6& xi = plan.motion.x[i];
    Eigen::Matrix<double, 6, 6> A;
    for (int j = 0; j < 6; ++j) {
      Vec6 a = xi, b = xi;
      const double h = step_of(xi(j));
      a(j) += h;
      b(j) -= h;
      A.col(j) = (flow(r, a, plan.motion.u[i], delta, true, 10) - flow(r, b, plan.motion.u[i], delta, true, 10)) / (2 * h);
    }
    g = g * A;
    out[i] = g.norm();
  }
  return out;
}

ExecutionResult failed_execution(const std::string& why) {
  ExecutionResult r;
  r.executable = false;
  r.reasons = "execution failed: " + why;
  r.landing_x = r.landing_error = r.planned_landing_x = kNaN;
  r.min_f_wheel = r.min_f_rear = r.min_f_front = r.max_tilt = r.max_lift = kNaN;
  r.du_max.setConstant(kNaN);
  r.du_rms.setConstant(kNaN);
  r.max_tracking_error = r.saturated_fraction = r.max_command_ratio = kNaN;
  r.end_speed = r.sensitivity = kNaN;
  r.end_state.setConstant(kNaN);
  return r;
}

ExecutionResult execute_plan(const Plan& p, const ExecuteOptions& o) {
  check_plan(p);
  const auto& mo = p.motion;
  const int N = static_cast<int>(mo.u.size()), k = p.release_index;
  const double delta = mo.t[1] - mo.t[0];
  const double steps = std::ceil(delta / o.max_timestep - 1e-9);  // MuJoCo steps per interval
  if (!(steps <= 1e6))
    throw std::invalid_argument("max_timestep: " + format_number(o.max_timestep) + " s would take more than 1e6 MuJoCo "
                                "steps per interval of " + format_number(delta) + " s");
  const int n_sub = std::max(1, static_cast<int>(steps));
  const double dt = delta / n_sub;
  MjcfOptions mjcf = o.mjcf;
  mjcf.timestep = dt;
  MjSim sim(p.robot, mjcf);
  ExecutionResult r;
  r.tracking = o.tracking;
  r.timestep = dt;
  r.min_f_wheel = r.min_f_rear = r.min_f_front = std::numeric_limits<double>::infinity();
  r.landing_x = r.landing_error = kNaN;
  const Ballistic<double> planned = ballistic<double>(p.robot, mo.x[k]);
  r.planned_landing_x = planned.x_land;
  for (const Vec3& u : mo.u) {
    const Vec3 tol = 1e-6 * p.bounds.u_max.cwiseAbs().cwiseMax(1.0);
    if ((u.array() > (p.bounds.u_max + tol).array()).any() || (u.array() < (p.bounds.u_min - tol).array()).any())
      r.plan_within_bounds = false;
  }
  settle(sim, p, o, dt);
  Accumulator acc;
  const double t0 = mo.t[0];
  double next_sample = 0;
  Vec2 ball_prev = sim.ball_position();
  auto watch_ball = [&]() {
    const Vec2 b = sim.ball_position();
    if (!sim.holding() && std::isnan(r.landing_x) && ball_prev(1) > 0 && b(1) <= 0) {
      const double s = ball_prev(1) / (ball_prev(1) - b(1));
      r.landing_x = ball_prev(0) + s * (b(0) - ball_prev(0));
    }
    ball_prev = b;
  };
  for (int i = 0; i < N; ++i) {
    const bool loaded = loaded_before_release(i, k);
    if (i == k) sim.release();
    Vec6 x_ref = mo.x[i];
    for (int j = 0; j < n_sub; ++j) {
      const double t = (mo.t[i] - t0) + j * dt;
      const Vec6 x = sim.reduced_state();
      const Vec3 du = o.tracking ? tracking_torque(p.robot, o, x, x_ref, loaded) : Vec3::Zero().eval();
      const Vec3 cmd = mo.u[i] + du, u = clip(cmd, p.bounds);
      if ((cmd - u).cwiseAbs().maxCoeff() > 1e-12) ++acc.saturated;
      r.max_command_ratio = std::max(r.max_command_ratio, cmd.cwiseAbs().cwiseQuotient(p.bounds.u_max.cwiseAbs()).maxCoeff());
      const Vec5 q_before = sim.q();
      sim.step(u);
      const SupportForces f = sim.supports();  // the contact forces of this step, under u
      r.min_f_wheel = std::min(r.min_f_wheel, f.wheel);
      r.min_f_rear = std::min(r.min_f_rear, f.rear);
      r.min_f_front = std::min(r.min_f_front, f.front);
      const Vec5 q_after = sim.q();
      r.max_tilt = std::max(r.max_tilt, std::abs(q_after(2)));
      r.max_lift = std::max(r.max_lift, max_support_height(p.robot, q_after));
      const Vec3 du_applied = u - mo.u[i];
      for (int a = 0; a < 3; ++a) {
        r.du_max(a) = std::max(r.du_max(a), std::abs(du_applied(a)));
        acc.du2[a] += du_applied(a) * du_applied(a);
      }
      ++acc.steps;
      r.max_tracking_error = std::max(r.max_tracking_error, (x.head<3>() - x_ref.head<3>()).cwiseAbs().maxCoeff());
      if (t >= next_sample - 1e-12) {
        next_sample += o.sample_dt;
        ExecutionSample s;
        s.t = t;
        s.x_plan = x_ref;
        s.x = x;
        s.z_b = q_before(1);
        s.theta_y = q_before(2);
        if (loaded) s.ball_plan = ee_position<double>(p.robot, x_ref.head<3>().eval());
        else {
          const double tau = t - (mo.t[k] - t0);
          s.ball_plan = planned.p0 + tau * planned.v0 - Vec2(0, 0.5 * p.robot.g * tau * tau);
        }
        s.ball = ball_prev;
        s.u_plan = mo.u[i];
        s.u = u;
        s.f_wheel = f.wheel;
        s.f_rear = f.rear;
        s.f_front = f.front;
        s.moment_supports = f.moment;
        const Vec2 lam = ground_dynamics<double>(p.robot, x, u, loaded).lambda;
        s.lambda_z = lam(0);
        s.lambda_theta = lam(1);
        r.samples.push_back(s);
      }
      x_ref = rk4(p.robot, x_ref, mo.u[i], dt, loaded);
      watch_ball();
    }
  }
  r.end_state = sim.reduced_state();
  r.end_speed = r.end_state.tail<3>().norm();
  // After T: the arm held at x_N while the ball is followed to the ground (released now if k = N).
  if (sim.holding()) sim.release();
  const Vec3 hold = holding_torque(p.robot, mo.x[N], false);
  for (int s = 0; std::isnan(r.landing_x) && s * dt < o.flight_limit; ++s) {
    sim.step(clip(hold + tracking_torque(p.robot, o, sim.reduced_state(), mo.x[N], false), p.bounds));
    watch_ball();
  }
  if (std::isfinite(r.landing_x)) r.landing_error = r.landing_x - p.goal;
  for (int a = 0; a < 3; ++a) r.du_rms(a) = std::sqrt(acc.du2[a] / std::max(1L, acc.steps));
  r.steps = static_cast<int>(acc.steps);
  r.saturated_fraction = static_cast<double>(acc.saturated) / std::max(1L, acc.steps);
  r.warnings = sim.warnings();
  const std::vector<double> sens = landing_sensitivities(p);
  const auto it = std::max_element(sens.begin(), sens.end());
  r.sensitivity = *it;
  r.sensitivity_knot = static_cast<int>(it - sens.begin());
  judge(r, o);
  return r;
}

nlohmann::ordered_json to_json(const ExecutionResult& r, const ExecuteOptions& o) {
  using J = nlohmann::ordered_json;
  auto num = [](double v) { return std::isfinite(v) ? J(v) : J(nullptr); };
  auto vec3 = [&](const Vec3& v) { return J::array({num(v(0)), num(v(1)), num(v(2))}); };
  J j;
  j["executable"] = r.executable;
  j["reasons"] = r.reasons;
  j["tracking"] = r.tracking;
  j["landing_x"] = num(r.landing_x);
  j["landing_error_m"] = num(r.landing_error);
  j["planned_landing_x"] = num(r.planned_landing_x);
  j["min_support_force_N"] = {{"wheel", num(r.min_f_wheel)}, {"rear", num(r.min_f_rear)}, {"front", num(r.min_f_front)}};
  j["max_tilt_rad"] = num(r.max_tilt);
  j["max_support_lift_m"] = num(r.max_lift);
  j["tracking_torque_max"] = vec3(r.du_max);
  j["tracking_torque_rms"] = vec3(r.du_rms);
  j["max_tracking_error"] = num(r.max_tracking_error);
  j["plan_torques_within_bounds"] = r.plan_within_bounds;
  j["saturated_fraction"] = num(r.saturated_fraction);
  j["max_command_ratio"] = num(r.max_command_ratio);
  j["end_speed"] = num(r.end_speed);
  j["end_state"] = J::array();
  for (int i = 0; i < 6; ++i) j["end_state"].push_back(num(r.end_state(i)));
  j["sensitivity"] = num(r.sensitivity);
  j["sensitivity_knot"] = r.sensitivity_knot;
  j["steps"] = r.steps;
  j["timestep_s"] = r.timestep;
  j["warnings"] = r.warnings;
  j["options"] = {{"omega", o.omega},        {"zeta", o.zeta},
                  {"max_timestep", o.max_timestep}, {"settle_time", o.settle_time},
                  {"landing_tol", o.landing_tol}, {"rest_tol", o.rest_tol},
                  {"min_support_force", o.min_support_force},
                  {"solref", {o.mjcf.solref_timeconst, o.mjcf.solref_dampratio}},
                  {"solimp", {o.mjcf.solimp_dmin, o.mjcf.solimp_dmax, o.mjcf.solimp_width}},
                  {"wheel_friction", o.mjcf.wheel_friction}};
  return j;
}

std::string one_line_summary(const ExecutionResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s (%s): landing error %.4g m, min support force %.4g / %.4g / %.4g N (wheel / rear / front), "
                "max tilt %.3g rad, tracking torque max %.3g / %.3g / %.3g N m, end speed %.3g, sensitivity %.3g",
                r.executable ? "executable" : "not executable", r.tracking ? "closed loop" : "open loop",
                r.landing_error, r.min_f_wheel, r.min_f_rear, r.min_f_front, r.max_tilt, r.du_max(0), r.du_max(1),
                r.du_max(2), r.end_speed, r.sensitivity);
  return buf;
}

const std::vector<std::string>& execution_columns() {
  static const std::vector<std::string> c = {
      "t",          "x_b_plan", "q1_plan",  "q2_plan",     "x_b",          "q1",       "q2",         "x_b_dot",
      "q1_dot",     "q2_dot",   "z_b",      "theta_y",     "ball_x_plan",  "ball_z_plan", "ball_x",  "ball_z",
      "u_w_plan",   "u1_plan",  "u2_plan",  "u_w",         "u1",           "u2",       "f_wheel",    "f_rear",
      "f_front",    "moment_supports", "lambda_z", "lambda_theta"};
  return c;
}

std::vector<double> execution_fields(const ExecutionSample& s) {
  return {s.t,         s.x_plan(0), s.x_plan(1), s.x_plan(2), s.x(0),    s.x(1),      s.x(2),
          s.x(3),      s.x(4),      s.x(5),      s.z_b,       s.theta_y, s.ball_plan(0), s.ball_plan(1),
          s.ball(0),   s.ball(1),   s.u_plan(0), s.u_plan(1), s.u_plan(2), s.u(0),   s.u(1),
          s.u(2),      s.f_wheel,   s.f_rear,    s.f_front,   s.moment_supports, s.lambda_z,  s.lambda_theta};
}

}  // namespace tb
