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
    // a variable without bounds (x_b may have none) is never violated; -inf/inf would be NaN, and a NaN
    // entry would hide every other variable's violation from maxCoeff
    if (std::isinf(lo(j)) && std::isinf(hi(j))) v(j) = -std::numeric_limits<double>::infinity();
    else v(j) = below > above ? below / std::max(1.0, std::abs(lo(j))) : above / std::max(1.0, std::abs(hi(j)));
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

// A sampled local extremum of one figure g on an interval's fine grid, to be searched between its neighbours.
// Figures are minimized (a maximum enters as -g). `bound` estimates how far the true extremum may lie below
// the sample: half the second difference at the nearest interior point, four times the under-read of the
// parabola through the three samples (at most their second difference / 8).
struct Candidate {
  int interval = 0;
  double value = 0, bound = 0;
  Vec6 x_a;               // the grid state where the search starts (the sample's left neighbour, or itself at j = 0)
  double span = 0;        // the search's length: to the right neighbour [s]
  double g_a = 0, g_b = 0;  // the figure at the search's ends
  int tag = -1;           // what the figure names at the sample (the bound violation: its variable)
};

// Each sampled local minimum of g_0..g_kFine (ends included, one-sided) of interval i, grid xs with step h.
void local_minima(int interval, const std::vector<double>& g, const std::vector<Vec6>& xs, double h,
                  std::vector<Candidate>& out, const std::vector<int>* tags = nullptr) {
  for (int j = 0; j <= kFine; ++j) {
    if ((j > 0 && g[j] > g[j - 1]) || (j < kFine && g[j] > g[j + 1])) continue;
    const int c = std::clamp(j, 1, kFine - 1);
    const double second = g[c - 1] - 2 * g[c] + g[c + 1];
    const int a = std::max(j - 1, 0), b = std::min(j + 1, kFine);
    if (!std::isfinite(second) || !std::isfinite(g[a]) || !std::isfinite(g[j]) || !std::isfinite(g[b])) continue;
    out.push_back({interval, g[j], 0.5 * std::abs(second), xs[static_cast<std::size_t>(a)], (b - a) * h, g[a], g[b],
                   tags ? (*tags)[static_cast<std::size_t>(j)] : -1});
  }
}

// The smallest value of g(flow(x_a, t)) over t in [0, span], the flow under u from x_a at t = 0, by a
// golden-section search (the figures are smooth within an interval; the model is continuous there). g_a and
// g_b are the sampled end values; the result is never above them.
template <class G>
double flow_min(Integrator& integ, const ContinuousDynamics& f, const Vec6& x_a, const Vec3& u, double span,
                double g_a, double g_b, const G& g) {
  constexpr int kEvals = 24;  // the bracket shrinks to 0.618^22 ~ 2.5e-5 of the span
  constexpr double kR = 0.6180339887498949;
  auto at = [&](double t) {
    Vec6 x;
    integ.step(f, x_a, u, t, x, nullptr);
    return g(x);
  };
  double a = 0, b = span;
  double c = b - kR * (b - a), d = a + kR * (b - a);
  double gc = at(c), gd = at(d);
  double best = std::min({g_a, g_b, gc, gd});
  for (int e = 2; e < kEvals; ++e) {
    if (gc <= gd) {
      b = d, d = c, gd = gc;
      c = b - kR * (b - a);
      gc = at(c);
      best = std::min(best, gc);
    } else {
      a = c, c = d, gc = gd;
      d = a + kR * (b - a);
      gd = at(d);
      best = std::min(best, gd);
    }
  }
  return best;
}

// The smallest value of a figure g(i, x) over all intervals, from the sampled local minima `cand` (in grid
// order): each searched by flow_min where it may matter, i.e. where its bound reaches below the smallest value
// found so far while that is below `floor` (the figure; a figure's values at or above its floor are not
// reported), or, given `per_interval` (each interval's minimum, sampled on entry), below `limit` in an interval
// not yet known to be below it (the support test). Candidates are taken in the order of value - bound, so the
// search stops at the first that can change neither. Returns the smallest value and the interval and tag of
// the candidate where it is (interval -1: no candidate); of equal samples the first in grid order.
struct RefinedMin {
  double value = kInfD;
  int interval = -1, tag = -1;
};
template <class G, class Model>
RefinedMin refined_min(std::vector<Candidate>& cand, double floor, double limit, std::vector<double>* per_interval,
                       Integrator& integ, const Model& model, const std::vector<Vec3>& u, const G& g) {
  RefinedMin best;
  for (const Candidate& c : cand)
    if (c.value < best.value) best = {c.value, c.interval, c.tag};
  std::sort(cand.begin(), cand.end(),
            [](const Candidate& a, const Candidate& b) { return a.value - a.bound < b.value - b.bound; });
  for (const Candidate& c : cand) {
    const double lo = c.value - c.bound;
    const std::size_t i = static_cast<std::size_t>(c.interval);
    const bool figure = lo < best.value && lo < floor;
    if (!figure && (!per_interval || lo >= limit)) break;
    if (!figure && (*per_interval)[i] < limit) continue;  // the support test is decided for this interval
    const double r = flow_min(integ, model(i), c.x_a, u[i], c.span, c.g_a, c.g_b,
                              [&](const Vec6& x) { return g(i, x); });
    if (per_interval) (*per_interval)[i] = std::min((*per_interval)[i], r);
    if (r < best.value) best = {r, c.interval, c.tag};
  }
  return best;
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

  // A knot or input that is not finite: nothing to measure (a NaN would drop out of every max and min below).
  for (int i = 0; i <= N; ++i)
    if (!traj.x[static_cast<std::size_t>(i)].allFinite() || (i < N && !traj.u[static_cast<std::size_t>(i)].allFinite())) {
      Validation bad = nan_validation();
      bad.nonfinite_knot = i;
      return bad;
    }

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
  Range zmp_int;
  double defect = N > 0 ? 0.0 : kNaN, bound_int = 0, state_diff = 0, margin_diff = 0;
  Vec6 release_exact = traj.x.front(), release_check = traj.x.front(), end_exact = traj.x.back();
  auto check_time = [&](int i, const char* part) {
    if (std::chrono::steady_clock::now() > deadline)
      throw ValidationTimeLimit(std::string("time limit reached in the plan's validation (") + part + ", interval " +
                                std::to_string(i) + " of " + std::to_string(N) + ")");
  };
  // The sampled local extrema of the margin, lambda_z and the relative bound violation (as its negative), and
  // each interval's sampled minima: refined below, between the grid points, where they may decide a figure.
  std::vector<Candidate> margin_cand, lambda_cand, bound_cand;
  std::vector<double> interval_margin(static_cast<std::size_t>(N), kInfD), interval_lz(static_cast<std::size_t>(N), kInfD);
  std::vector<double> gm(kFine + 1), gl(kFine + 1), gb(kFine + 1);
  std::vector<int> bound_var(kFine + 1);
  for (int i = 0; i < N; ++i) {
    check_time(i, "each interval's flow");
    const std::size_t si = static_cast<std::size_t>(i);
    const Vec3& u = traj.u[si];
    const std::vector<Vec6> xs = interval_flow(resim, model(si), traj.x[si], u, stage[si].delta);
    std::vector<Vec6> xc;
    if (check) xc = interval_flow(*check, model(si), traj.x[si], u, stage[si].delta);
    for (int j = 0; j <= kFine; ++j) {
      const Vec6& x = xs[static_cast<std::size_t>(j)];
      const Contact c = contact_at(p, x, u, stage[si].loaded);
      zmp_int.add(c.zmp);
      gm[j] = c.margin;
      gl[j] = c.lambda_z;
      interval_margin[si] = std::min(interval_margin[si], c.margin);
      interval_lz[si] = std::min(interval_lz[si], c.lambda_z);
      Eigen::Index var = 0;
      gb[j] = -rel_violations(s, x, u).maxCoeff(&var);
      bound_var[j] = static_cast<int>(var);
      if (check) {
        const Vec6& y = xc[static_cast<std::size_t>(j)];
        state_diff = std::max(state_diff, (x - y).cwiseAbs().maxCoeff());
        margin_diff = std::max(margin_diff, std::abs(c.margin - contact_at(p, y, u, stage[si].loaded).margin));
      }
    }
    const double h = stage[si].delta / kFine;
    local_minima(i, gm, xs, h, margin_cand);
    local_minima(i, gl, xs, h, lambda_cand);
    local_minima(i, gb, xs, h, bound_cand, &bound_var);
    const double d = (xs.back() - traj.x[si + 1]).cwiseAbs().maxCoeff();
    if (d > defect) {
      defect = d;
      v.max_defect_interval = i;
    }
    if (i + 1 == k) {
      release_exact = xs.back();
      if (check) release_check = xc.back();
    }
    if (i + 1 == N) end_exact = xs.back();
  }
  // Between the grid points: the margin's and lambda_z's minima where they may set the figure or cross the
  // support test's limit, the bound violation's maximum where it may set the figure and is a violation.
  check_time(N, "the extrema between the grid points");
  auto margin_of = [&](std::size_t i, const Vec6& x) { return contact_at(p, x, traj.u[i], stage[i].loaded).margin; };
  auto lambda_of = [&](std::size_t i, const Vec6& x) { return contact_at(p, x, traj.u[i], stage[i].loaded).lambda_z; };
  auto bound_of = [&](std::size_t i, const Vec6& x) { return -rel_violations(s, x, traj.u[i]).maxCoeff(); };
  const RefinedMin m = refined_min(margin_cand, kInfD, -margin_tol, &interval_margin, resim, model, traj.u, margin_of);
  const RefinedMin l = refined_min(lambda_cand, kInfD, 0.0, &interval_lz, resim, model, traj.u, lambda_of);
  const RefinedMin b = refined_min(bound_cand, 0.0, -kInfD, nullptr, resim, model, traj.u, bound_of);
  if (-b.value > 0) {  // a violation (the figure is 0 without one)
    bound_int = -b.value;
    v.bound_violation_interval = b.interval;
    v.bound_violation_variable = b.tag;
  }
  for (int i = 0; i < N; ++i) {
    const std::size_t si = static_cast<std::size_t>(i);
    if (!(interval_margin[si] >= -margin_tol) || !(interval_lz[si] > 0)) v.intervals_outside_support.push_back(i);
  }
  const double land_exact = ballistic<double>(p, release_exact).x_land;
  v.max_defect = defect;
  v.min_margin_interval = m.interval >= 0 ? m.value : kNaN;
  v.min_lambda_z_interval = l.interval >= 0 ? l.value : kNaN;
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
  if (v.nonfinite_knot >= 0)
    return "knot " + std::to_string(v.nonfinite_knot) + " of the plan is not finite (its state or input)";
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
