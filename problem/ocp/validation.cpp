#include "problem/ocp/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "problem/model/model.hpp"
#include "problem/ocp/robot_dynamics.hpp"

namespace tb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfD = std::numeric_limits<double>::infinity();
constexpr int kFine = 10;  // fine-grid points per interval (the issue: 10x finer than delta)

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
  double margin;  // min(mu_r, mu_f) (10-11)
  double zmp;     // lambda_theta / lambda_z (13)
  bool inside;    // p_r <= zmp <= p_f with lambda_z > 0
};

Contact contact_at(const RobotParams& p, const Vec6& x, const Vec3& u, bool loaded) {
  const GroundDynamics<double> gd = ground_dynamics<double>(p, x, u, loaded);
  const Vec2 b = balance_margins_from_lambda<double>(p, gd.lambda);
  const double z = zmp<double>(gd.lambda);
  // 1e-6 m of slack: a balance-constrained plan meets b >= 0 only to the solver's tolerance.
  constexpr double kSlack = 1e-6;
  return {std::min(b(0), b(1)), z, gd.lambda(0) > 0 && z >= p.p_r - kSlack && z <= p.p_f + kSlack};
}

}  // namespace

Validation validate_plan(const Scenario& s, const Trajectory& traj, int release_knot, Integrator& resim) {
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

  Validation v;
  Range margin_knots, zmp_knots, margin_fine, zmp_fine;

  // Planned knots: balance and ZMP with each knot's model (its stage's), bounds.
  double bound_violation = 0;
  for (int i = 0; i <= N; ++i) {
    const Vec6& x = traj.x[static_cast<std::size_t>(i)];
    bound_violation = std::max({bound_violation, (s.bounds.x_min - x).maxCoeff(), (x - s.bounds.x_max).maxCoeff()});
    if (i == N) break;
    const Vec3& u = traj.u[static_cast<std::size_t>(i)];
    bound_violation = std::max({bound_violation, (s.bounds.u_min - u).maxCoeff(), (u - s.bounds.u_max).maxCoeff()});
    const Contact c = contact_at(p, x, u, stage[static_cast<std::size_t>(i)].loaded);
    margin_knots.add(c.margin);
    zmp_knots.add(c.zmp);
    if (!c.inside) v.knots_outside_support.push_back(i);
  }
  v.max_bound_violation = bound_violation;

  // Re-simulation from x_0 under zero-order hold, each interval with its model, on a grid kFine x finer.
  Vec6 x = traj.x.front();
  Vec6 x_release = x;
  double deviation = 0;
  for (int i = 0; i < N; ++i) {
    const std::size_t si = static_cast<std::size_t>(i);
    deviation = std::max(deviation, (x - traj.x[si]).cwiseAbs().maxCoeff());
    if (i == k) x_release = x;
    const bool is_loaded = stage[si].loaded;
    const ContinuousDynamics& f = is_loaded ? static_cast<const ContinuousDynamics&>(loaded) : unloaded;
    const double h = stage[si].delta / kFine;
    for (int j = 0; j < kFine; ++j) {
      const Contact c = contact_at(p, x, traj.u[si], is_loaded);
      margin_fine.add(c.margin);
      zmp_fine.add(c.zmp);
      Vec6 next;
      resim.step(f, x, traj.u[si], h, next, nullptr);
      x = next;
    }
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

}  // namespace tb
