// One solve of the sqp backend: set-up and the iteration loop.
#include "backends/sqp/sqp_run.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>

namespace tb::sqp {

SqpRun::SqpRun(Nlp& nlp, const SolverOptions& so, const SqpOptions& o, const Stopwatch& clock)
    : so_(so),
      o_(o),
      deadline_(clock.started() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(so.time_limit_s))),
      it_(nlp),
      ls_(so, o, deadline_),
      log_(so, o, deadline_, clock),
      last_nu_qp_(std::numeric_limits<double>::quiet_NaN()) {}

bool SqpRun::setup(SolveSummary& s) {
  const std::string invalid = it_.read_problem();
  if (!invalid.empty()) {
    set_status(s, "invalid_problem", invalid);
    return false;
  }
  it_.start(so_);
  step_.setup(it_, so_, o_, deadline_);
  it_.evaluate_start(o_.nlp_scaling_max_gradient);
  ls_.init(it_.violation(it_.c));
  acceptor_.init(it_.m);
  return true;
}

void SqpRun::run(SolveSummary& s) {
  if (!setup(s)) return;
  for (;; log_.next()) {
    log_.record(it_, s, last_alpha_, last_nu_qp_, step_.stats().qp_iterations, step_.delta_last());
    if (log_.converged()) {
      s.status = sqp_termination("converged");
      s.native_status = "converged";
      break;
    }
    if (log_.at_limit(s) || !iterate(s)) break;
  }
  s.primal_inf = log_.error().primal;
  s.dual_inf = log_.error().dual;
  fill(s);
}

bool SqpRun::iterate(SolveSummary& s) {
  step_.evaluate_hessian(it_);
  step_.set_model(it_, false);
  const double theta = it_.violation(it_.c);
  QpResult res;
  double nu_qp = 0;
  if (!compute_step(s, theta, res, nu_qp)) return false;
  if (to_restoration_) {
    // the linearization stays inconsistent: minimize the violation itself, which ends at a feasible
    // point (back to the SQP) or at a stationary point of the violation (infeasible)
    to_restoration_ = false;
    inconsistent_ = 0;
    return restore(s, theta, "");
  }
  last_nu_qp_ = nu_qp;
  acceptor_.mark_elastic(res, it_.c);

  const FilterLineSearch::Result ls = ls_.search(it_, step_, res.d, theta);
  if (time_up()) {
    set_status(s, "time_limit",
               "wall-clock limit of " + std::to_string(so_.time_limit_s) + " s reached (in the line search)");
    return false;
  }
  if (ls.kind == FilterLineSearch::kRejected) return restore(s, theta, ls.eval_problem);
  if (ls.kind == FilterLineSearch::kHStep) ls_.augment(theta, it_.f);
  last_alpha_ = ls.used_soc ? 1.0 : ls.alpha;
  acceptor_.accept(it_, step_, ls_.trial_w(), ls_.trial_c(), ls_.trial_f(), &res, ls.step);
  return true;
}

bool SqpRun::compute_step(SolveSummary& s, double theta, QpResult& res, double& nu_qp) {
  const double gmax = std::max(1.0, it_.g.lpNorm<Eigen::Infinity>());
  const double nu_ref = o_.nu_qp_factor * gmax;
  const double elastic_tol = 1e-9 * std::max(1.0, theta);
  nu_qp = std::min(kPenaltyRange * nu_ref, std::max(nu_ref, 10 * it_.lambda.lpNorm<Eigen::Infinity>()));
  res = step_.solve_qp(it_, nu_qp, nu_ref);
  if (qp_failed(res, so_.time_limit_s, s)) return false;
  // A step that leaves at most max(elastic_tol, steering_fraction theta) elastic is taken as it is: it
  // achieves (1 - fraction) of any reduction the linearization allows, the second steering rule, and it
  // is no sign of inconsistency (m_inf <= elastic_l1 < kInconsistentFraction theta).
  const bool enough = res.elastic_l1 <= std::max(elastic_tol, o_.steering_fraction * theta);
  if (enough) inconsistent_ = 0;
  // Whether the step leaves the linearized rows violated is read from the elastic variables (of the rows
  // whose multiplier has reached the weight, QpResult::elastic), not
  // from the rows' residuals: those also hold the interior point's own error, up to the QP
  // tolerance in every row, which summed over hundreds of rows exceeds elastic_tol on a consistent
  // linearization (docs/decisions.md, "SQP iteration").
  if (!enough && o_.steering) return steer(s, theta, nu_ref, elastic_tol, res, nu_qp);
  return true;
}

void SqpRun::fill(SolveSummary& s) {
  const SqpIterate& it = it_;
  log_.settle_qp(s, step_.stats().qp_iterations);
  s.iterations = log_.iter();
  if (it.w.size() != it.n || it.g.size() != it.n || it.lambda.size() != it.m || it.jv.size() == 0 ||
      it.sc.size() != it.m)
    return;
  s.w = it.w;
  s.objective = it.f / it.sf;
  // Bound multipliers of fixed variables: whatever balances the stationarity (Ipopt convention).
  Eigen::VectorXd zl = it.zl, zu = it.zu;
  {
    Eigen::VectorXd r(it.n);
    it.jt_times(it.lambda, r);
    r += it.g;
    for (int i = 0; i < it.n; ++i)
      if (it.fixed[i]) zl(i) = std::max(0.0, r(i)), zu(i) = std::max(0.0, -r(i));
  }
  s.lambda = (it.lambda.array() * it.sc.array() / it.sf).matrix();
  s.z_l = zl / it.sf;
  s.z_u = zu / it.sf;
  const KktSolver& kkt = step_.kkt();
  s.t_linalg_s = kkt.seconds();
  const StepComputation::Stats& q = step_.stats();
  const FilterLineSearch::Stats& l = ls_.stats();
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "qps %ld (%ld on the predicted active set), qp iterations %ld, factorizations %ld, solves %ld, %s, "
                "line-search trials %ld, soc %ld/%ld, steering %ld, restoration %ld, qp retries %ld, "
                "multipliers dropped from the Hessian %ld, t_qp %.4f s",
                q.qp_solves, q.qp_predicted, q.qp_iterations, kkt.factorizations(), kkt.solves(), kkt.describe().c_str(),
                l.trials + restoration_trials_, l.soc_accepted, l.soc_tried, steering_, restoration_steps_,
                q.qp_retries, q.zeroed, q.t_qp);
  s.message = s.message.empty() ? std::string(buf) : s.message + "; " + buf;
}

}  // namespace tb::sqp
