#include "problem/ocp/validation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "problem/model/model.hpp"
#include "problem/ocp/robot_dynamics.hpp"

namespace tb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfD = std::numeric_limits<double>::infinity();
constexpr int kFine = kFinePerInterval;

// Running min/max that reports NaN when nothing was seen.
struct Range {
  double lo = kInfD, hi = -kInfD;
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  double min() const { return lo <= hi ? lo : kNaN; }
  double max() const { return lo <= hi ? hi : kNaN; }
};

struct Contact {
  double margin;    // min(mu_r, mu_f) (10-11)
  double lambda_z;  // (6)
  double zmp;       // lambda_theta / lambda_z (13)
  bool inside;      // p_r <= zmp <= p_f with lambda_z > 0
};

Contact contact_at(const RobotParams& p, const Vec6& x, const Vec3& u, bool loaded) {
  const GroundDynamics<double> gd = ground_dynamics<double>(p, x, u, loaded);
  const Vec2 b = balance_margins_from_lambda<double>(p, gd.lambda);
  const double z = zmp<double>(gd.lambda);
  // 1e-6 m of slack: a balance-constrained plan meets b >= 0 only to the solver's tolerance.
  constexpr double kSlack = 1e-6;
  return {std::min(b(0), b(1)), gd.lambda(0), z, gd.lambda(0) > 0 && z >= p.p_r - kSlack && z <= p.p_f + kSlack};
}

double bound_violation_x(const Scenario& s, const Vec6& x) {
  return std::max((s.bounds.x_min - x).maxCoeff(), (x - s.bounds.x_max).maxCoeff());
}

// Per variable: the violation of its bounds (negative inside) divided by max(1, |the violated bound|), states
// then inputs.
Eigen::Matrix<double, 9, 1> rel_violations(const Scenario& s, const Vec6& x, const Vec3& u) {
  Eigen::Matrix<double, 9, 1> v, lo, hi, z;
  lo << s.bounds.x_min, s.bounds.u_min;
  hi << s.bounds.x_max, s.bounds.u_max;
  z << x, u;
  for (int j = 0; j < 9; ++j) {
    const double below = lo(j) - z(j), above = z(j) - hi(j);
    v(j) = below > above ? below / std::max(1.0, std::abs(lo(j))) : above / std::max(1.0, std::abs(hi(j)));
  }
  return v;
}

// One interval's fine grid: kFine + 1 states from x under u (end included), integrated by `integ`.
std::vector<Vec6> interval_flow(Integrator& integ, const ContinuousDynamics& f, const Vec6& x0, const Vec3& u,
                                double delta) {
  std::vector<Vec6> xs{x0};
  const double h = delta / kFine;
  for (int j = 0; j < kFine; ++j) {
    Vec6 next;
    integ.step(f, xs.back(), u, h, next, nullptr);
    xs.push_back(next);
  }
  return xs;
}

}  // namespace

Validation nan_validation() {
  Validation v;
  v.max_defect = v.min_margin_interval = v.min_lambda_z_interval = kNaN;
  v.zmp_min_interval = v.zmp_max_interval = v.max_rel_bound_violation_interval = kNaN;
  v.landing_error_exact_m = v.final_speed_exact = kNaN;
  v.resim_state_diff = v.resim_margin_diff = v.resim_landing_diff = kNaN;
  v.landing_error_m = v.min_margin_knots = v.min_margin_fine = kNaN;
  v.zmp_min_knots = v.zmp_max_knots = v.zmp_min_fine = v.zmp_max_fine = kNaN;
  v.max_bound_violation = v.final_speed = v.max_resim_deviation = kNaN;
  return v;
}

Validation validate_plan(const Scenario& s, const Trajectory& traj, int release_knot, Integrator& resim,
                         Integrator* check, double margin_tol, std::chrono::steady_clock::time_point deadline) {
  const int N = static_cast<int>(traj.u.size());
  if (traj.x.size() != static_cast<std::size_t>(N + 1) || traj.t.size() != traj.x.size())
    throw std::invalid_argument("validate_plan: trajectory needs N+1 knots and times for N inputs (got " +
                                std::to_string(traj.x.size()) + " knots, " + std::to_string(traj.t.size()) +
                                " times, " + std::to_string(N) + " inputs)");
  if (release_knot < 0 || release_knot > N)
    throw std::invalid_argument("validate_plan: release_knot " + std::to_string(release_knot) + " outside [0, " +
                                std::to_string(N) + "]");
  const RobotParams& p = s.robot;
  const RobotDynamics loaded(p, true), unloaded(p, false);
  const int k = release_knot;
  const std::vector<OcpStage> stage = stages(traj, k);  // loaded iff i < k (spec section 7)
  auto model = [&](std::size_t i) -> const ContinuousDynamics& {
    return stage[i].loaded ? static_cast<const ContinuousDynamics&>(loaded) : unloaded;
  };

  Validation v;
  Range margin_knots, zmp_knots, margin_fine, zmp_fine;

  // Planned knots: balance and ZMP with each knot's model (its stage's), bounds.
  double bound_violation = 0;
  for (int i = 0; i <= N; ++i) {
    const Vec6& x = traj.x[static_cast<std::size_t>(i)];
    bound_violation = std::max(bound_violation, bound_violation_x(s, x));
    if (i == N) break;
    const Vec3& u = traj.u[static_cast<std::size_t>(i)];
    bound_violation = std::max({bound_violation, (s.bounds.u_min - u).maxCoeff(), (u - s.bounds.u_max).maxCoeff()});
    const Contact c = contact_at(p, x, u, stage[static_cast<std::size_t>(i)].loaded);
    margin_knots.add(c.margin);
    zmp_knots.add(c.zmp);
    if (!c.inside) v.knots_outside_support.push_back(i);
  }
  v.max_bound_violation = bound_violation;

  // Plan consistency: each interval's own flow from its knot, on the fine grid with its end.
  Range margin_int, lambda_int, zmp_int;
  double defect = N > 0 ? 0.0 : kNaN, bound_int = 0, state_diff = 0, margin_diff = 0;
  Vec6 release_exact = traj.x.front(), release_check = traj.x.front(), end_exact = traj.x.back();
  auto check_time = [&](int i, const char* part) {
    if (std::chrono::steady_clock::now() > deadline)
      throw ValidationTimeLimit(std::string("time limit reached in the plan's validation (") + part + ", interval " +
                                std::to_string(i) + " of " + std::to_string(N) + ")");
  };
  for (int i = 0; i < N; ++i) {
    check_time(i, "each interval's flow");
    const std::size_t si = static_cast<std::size_t>(i);
    const Vec3& u = traj.u[si];
    const std::vector<Vec6> xs = interval_flow(resim, model(si), traj.x[si], u, stage[si].delta);
    std::vector<Vec6> xc;
    if (check) xc = interval_flow(*check, model(si), traj.x[si], u, stage[si].delta);
    double interval_min = kInfD, interval_lz = kInfD;
    for (int j = 0; j <= kFine; ++j) {
      const Vec6& x = xs[static_cast<std::size_t>(j)];
      const Contact c = contact_at(p, x, u, stage[si].loaded);
      margin_int.add(c.margin);
      lambda_int.add(c.lambda_z);
      zmp_int.add(c.zmp);
      interval_min = std::min(interval_min, c.margin);
      interval_lz = std::min(interval_lz, c.lambda_z);
      Eigen::Index var = 0;
      const double b = rel_violations(s, x, u).maxCoeff(&var);
      if (b > bound_int) {
        bound_int = b;
        v.bound_violation_interval = i;
        v.bound_violation_variable = static_cast<int>(var);
      }
      if (check) {
        const Vec6& y = xc[static_cast<std::size_t>(j)];
        state_diff = std::max(state_diff, (x - y).cwiseAbs().maxCoeff());
        margin_diff = std::max(margin_diff, std::abs(c.margin - contact_at(p, y, u, stage[si].loaded).margin));
      }
    }
    const double d = (xs.back() - traj.x[si + 1]).cwiseAbs().maxCoeff();
    if (d > defect) {
      defect = d;
      v.max_defect_interval = i;
    }
    if (!(interval_min >= -margin_tol) || !(interval_lz > 0)) v.intervals_outside_support.push_back(i);
    if (i + 1 == k) {
      release_exact = xs.back();
      if (check) release_check = xc.back();
    }
    if (i + 1 == N) end_exact = xs.back();
  }
  const double land_exact = ballistic<double>(p, release_exact).x_land;
  v.max_defect = defect;
  v.min_margin_interval = margin_int.min();
  v.min_lambda_z_interval = lambda_int.min();
  v.zmp_min_interval = zmp_int.min();
  v.zmp_max_interval = zmp_int.max();
  v.max_rel_bound_violation_interval = N > 0 ? bound_int : kNaN;
  v.landing_error_exact_m = std::abs(land_exact - s.goal);
  v.final_speed_exact = end_exact.tail<3>().norm();
  v.resim_state_diff = check ? state_diff : kNaN;
  v.resim_margin_diff = check ? margin_diff : kNaN;
  v.resim_landing_diff = check ? std::abs(land_exact - ballistic<double>(p, release_check).x_land) : kNaN;

  // Open-loop replay from x_0 under zero-order hold, each interval with its model, on a grid kFine x finer.
  Vec6 x = traj.x.front();
  Vec6 x_release = x;
  double deviation = 0;
  for (int i = 0; i < N; ++i) {
    check_time(i, "open-loop replay");
    const std::size_t si = static_cast<std::size_t>(i);
    deviation = std::max(deviation, (x - traj.x[si]).cwiseAbs().maxCoeff());
    if (i == k) x_release = x;
    const std::vector<Vec6> xs = interval_flow(resim, model(si), x, traj.u[si], stage[si].delta);
    for (int j = 0; j < kFine; ++j) {
      const Contact c = contact_at(p, xs[static_cast<std::size_t>(j)], traj.u[si], stage[si].loaded);
      margin_fine.add(c.margin);
      zmp_fine.add(c.zmp);
    }
    x = xs.back();
  }
  deviation = std::max(deviation, (x - traj.x.back()).cwiseAbs().maxCoeff());
  if (k == N) x_release = x;

  v.landing_error_m = std::abs(ballistic<double>(p, x_release).x_land - s.goal);
  v.min_margin_knots = margin_knots.min();
  v.zmp_min_knots = zmp_knots.min();
  v.zmp_max_knots = zmp_knots.max();
  v.min_margin_fine = margin_fine.min();
  v.zmp_min_fine = zmp_fine.min();
  v.zmp_max_fine = zmp_fine.max();
  v.final_speed = x.tail<3>().norm();
  v.max_resim_deviation = deviation;
  return v;
}

std::string plan_inconsistency(const Validation& v, const PlanTolerances& tol) {
  char buf[160];
  auto fail = [&](const char* what, double value, const char* op, double limit) {
    std::snprintf(buf, sizeof buf, "%s %.2e %s %.0e", what, value, op, limit);
    return std::string(buf);
  };
  // !(a <= b) so that NaN fails.
  if (!(v.max_defect <= tol.defect))
    return fail("max defect", v.max_defect, ">", tol.defect) + " (interval " + std::to_string(v.max_defect_interval) +
           ")";
  if (!(v.max_rel_bound_violation_interval <= tol.bound)) {
    static const char* const kNames[] = {"x_b", "q1", "q2", "x_b_dot", "q1_dot", "q2_dot", "u_w", "u1", "u2"};
    const int var = v.bound_violation_variable;
    return fail("relative bound violation", v.max_rel_bound_violation_interval, ">", tol.bound) + " (" +
           (var >= 0 && var < 9 ? kNames[var] : "?") + ", interval " + std::to_string(v.bound_violation_interval) + ")";
  }
  if (!(v.min_margin_interval >= -tol.margin))
    return fail("min margin", v.min_margin_interval, "<", -tol.margin) + " N m (" +
           std::to_string(v.intervals_outside_support.size()) + " intervals outside the support)";
  if (!(v.min_lambda_z_interval > 0)) return fail("min lambda_z", v.min_lambda_z_interval, "<=", 0.0) + " N";
  if (!(v.landing_error_exact_m <= tol.landing))
    return fail("landing error of the exact release state", v.landing_error_exact_m, ">", tol.landing) + " m";
  if (!(v.final_speed_exact <= tol.rest)) return fail("final speed", v.final_speed_exact, ">", tol.rest);
  const double f = tol.accuracy_fraction;
  if (!(v.resim_state_diff <= f * tol.defect))
    return fail("re-simulation accuracy (states)", v.resim_state_diff, ">", f * tol.defect);
  if (!(v.resim_margin_diff <= f * tol.margin))
    return fail("re-simulation accuracy (margins)", v.resim_margin_diff, ">", f * tol.margin) + " N m";
  if (!(v.resim_landing_diff <= f * tol.landing))
    return fail("re-simulation accuracy (landing)", v.resim_landing_diff, ">", f * tol.landing) + " m";
  return "";
}

}  // namespace tb
