// The sqp backend's steering of the elastic weight and its feasibility restoration phase.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "backends/sqp/sqp_run.hpp"

namespace tb::sqp {

namespace {
// A violation at or below this is feasible for the infeasibility verdict whatever primal_tol says: a
// smaller one is rounding (paper-a2's solutions: 1e-15), and "no step reduces it" there is no evidence of
// infeasibility (a tol of 1e-300 made a point of violation 8.9e-16 "infeasible").
constexpr double kViolationRoundoff = 1e-12;
}  // namespace

double SqpRun::row_tol() const {
  double vmax = 0;
  for (int j = 0; j < it_.m; ++j) vmax = std::max({vmax, it_.gl(j) - it_.c(j), it_.c(j) - it_.gu(j)});
  return std::max(so_.primal_tol(), kKinkFraction * vmax);
}

bool SqpRun::violated(double violation) const {
  return violation > std::max(so_.primal_tol(), kViolationRoundoff);
}

bool SqpRun::steer(SolveSummary& s, double theta, double nu_ref, double elastic_tol, QpResult& res, double& nu_qp) {
  // After Byrd, Nocedal & Waltz 2008: compare with the best achievable linearized violation m_inf and
  // raise the elastic weight until the step achieves a tenth of that reduction; failing that, take the
  // feasibility step itself.
  ++steering_;
  QpResult feas = step_.solve_feasibility(it_);
  if (qp_failed(feas, so_.time_limit_s, s)) return false;
  const double m_inf = feas.elastic_l1;
  if (violated(log_.error().primal) && theta - m_inf <= 1e-8 * std::max(1.0, theta)) {
    set_status(s, "infeasible_stationary",
               "no step reduces the linearized constraint violation (l1 " + std::to_string(theta) +
                   "): a stationary point of the infeasibility");
    return false;
  }
  // Where the linearization cannot remove even half the violation, iteration after iteration, the
  // constraints are inconsistent near here: the restoration minimizes the violation and judges it
  // (restoration_step), instead of raising the weight tenfold an iteration (7e30 at goal 100 m).
  inconsistent_ = m_inf > kInconsistentFraction * theta ? inconsistent_ + 1 : 0;
  const double nu_max = kPenaltyRange * nu_ref;
  if (inconsistent_ >= kInconsistentIterations || nu_qp >= nu_max) {
    to_restoration_ = true;
    return true;
  }
  auto enough = [&](const QpResult& r) {
    return m_inf <= elastic_tol ? r.elastic_l1 <= elastic_tol : theta - r.elastic_l1 >= 0.1 * (theta - m_inf);
  };
  for (int k = 0; k < 3 && !enough(res) && nu_qp < nu_max; ++k) {
    nu_qp = std::min(10 * nu_qp, nu_max);
    QpResult r2 = step_.solve_qp(it_, nu_qp, nu_ref);
    if (qp_failed(r2, so_.time_limit_s, s)) return false;
    res = std::move(r2);
  }
  if (!enough(res)) {
    res = std::move(feas);
    nu_qp = kInf;
  }
  return true;
}

bool SqpRun::restore(SolveSummary& s, double theta, const std::string& eval_problem) {
  if (log_.error().primal <= so_.primal_tol() * 1e-2) {
    set_status(s, "line_search_failure",
               "line search failed at a feasible point" + (eval_problem.empty() ? "" : " (" + eval_problem + ")"));
    return false;
  }
  ls_.augment(theta, it_.f);
  stalled_ = 0;
  theta_before_ = 0;
  Restoration outcome = Restoration::kContinue;
  for (int r = 0; r < o_.max_restoration_steps && outcome == Restoration::kContinue; ++r)
    outcome = restoration_step(s, theta);
  if (outcome == Restoration::kStop) return false;
  if (outcome != Restoration::kRestored) {
    set_status(s, "restoration_failure",
               "restoration: no point acceptable to the filter after " + std::to_string(o_.max_restoration_steps) +
                   " steps");
    return false;
  }
  // the restoration's last point is the next iterate (its record is already in the history)
  last_nu_qp_ = kInf;
  last_alpha_ = s.history.back().step_length;
  log_.take_back(s);
  return true;
}

SqpRun::Restoration SqpRun::restoration_step(SolveSummary& s, double theta_r0) {
  // A proximal feasibility QP step with a line search on theta; restored once the filter accepts the
  // point and theta is down to 0.9 of where the restoration began.
  ++restoration_steps_;
  const double th0 = it_.violation(it_.c);
  QpResult feas = step_.solve_feasibility(it_);
  if (qp_failed(feas, so_.time_limit_s, s)) return Restoration::kStop;
  if (violated(it_.unscaled_max_violation(it_.c))) {
    // First-order optimality of min theta at w (the infeasibility problem's KKT conditions with the
    // feasibility QP's multipliers), or theta stalled while the linearization stays inconsistent: a
    // stationary point of the violation, or as near to one as the violation's nonsmooth landscape lets
    // the iteration come (docs/decisions.md, "Infeasibility detection of the SQP").
    Eigen::VectorXd y_hat;
    const InfeasibilityError e = it_.measure_infeasibility(feas.y, feas.z_l, feas.z_u, row_tol(), y_hat);
    const bool first_order = e.stationarity <= so_.tol * std::max(1.0, e.subgradient) &&
                             e.complementarity <= so_.tol * std::max(1.0, th0);
    stalled_ = theta_before_ > 0 && th0 > (1 - kStallDecrease) * theta_before_ &&
                       feas.lin_infeasibility > kInconsistentFraction * th0
                   ? stalled_ + 1
                   : 0;
    theta_before_ = th0;
    if (first_order || stalled_ >= kStallSteps) {
      char buf[320];
      std::snprintf(buf, sizeof buf,
                    "restoration: %s at l1 violation %.6g (infeasibility stationarity %.3g against %.3g, "
                    "best linearized violation %.6g)",
                    first_order ? "stationary point of the constraint violation"
                                : "the constraint violation stopped decreasing with the linearization inconsistent",
                    th0, e.stationarity, e.subgradient, feas.lin_infeasibility);
      set_status(s, "infeasible_stationary", buf);
      return Restoration::kStop;
    }
  }
  if (th0 - feas.lin_infeasibility <= 1e-8 * std::max(1.0, th0)) {
    // A stationary point of the violation: infeasible where it is violated, else a restoration that failed
    // at a feasible point (Ipopt's Restoration_Failed).
    const bool infeasible = violated(it_.unscaled_max_violation(it_.c));
    set_status(s, infeasible ? "infeasible_stationary" : "restoration_failure",
               "restoration: no step reduces the constraint violation (l1 " + std::to_string(th0) + ")");
    return Restoration::kStop;
  }
  Eigen::VectorXd wt(it_.n), ct(it_.m);
  double a = 1, ft = 0;
  bool ok = false;
  while (a >= 1e-12 && !time_up()) {
    wt = it_.w + a * feas.d;
    it_.clip(wt);
    ++restoration_trials_;
    try {
      ft = it_.eval_f(wt);
      it_.eval_c(wt, ct);
    } catch (const EvalError&) {
      a *= 0.5;
      continue;
    }
    if (it_.violation(ct) <= th0 - 1e-4 * a * (th0 - feas.lin_infeasibility)) {
      ok = true;
      break;
    }
    a *= 0.5;
  }
  if (!ok) {
    if (time_up())
      set_status(s, "time_limit", "wall-clock limit reached in the restoration phase");
    else
      set_status(s, "restoration_failure",
                 "restoration: the line search on the constraint violation failed");
    return Restoration::kStop;
  }
  acceptor_.accept(it_, step_, wt, ct, ft, nullptr, a * feas.d);
  log_.next();
  log_.record(it_, s, a, kInf, step_.stats().qp_iterations, step_.delta_last());
  const double th = it_.violation(it_.c);
  if (ls_.filter_acceptable(th, it_.f) && th <= 0.9 * theta_r0) return Restoration::kRestored;
  return log_.at_limit(s) ? Restoration::kStop : Restoration::kContinue;
}

}  // namespace tb::sqp
