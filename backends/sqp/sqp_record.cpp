// The sqp backend's iteration record, termination test and limits.
#include "backends/sqp/sqp_record.hpp"

#include <cstdio>
#include <utility>

namespace tb::sqp {

void set_status(SolveSummary& s, const char* native_status, std::string message) {
  s.status = sqp_termination(native_status);
  s.native_status = native_status;
  s.message = std::move(message);
}

bool qp_failed(const QpResult& r, double time_limit_s, SolveSummary& s) {
  if (r.status == QpStatus::kOptimal) return false;
  if (r.status == QpStatus::kTimeLimit)
    set_status(s, "time_limit",
               "wall-clock limit of " + std::to_string(time_limit_s) + " s reached (in a QP)");
  else
    set_status(s, "qp_failure",
               "QP subproblem: " + to_string(r.status) + (r.message.empty() ? "" : ", " + r.message));
  return true;
}

void IterationLog::record(const SqpIterate& it, SolveSummary& s, double alpha, double nu_qp, long qp_total, double delta) {
  err_ = it.measure(o_.s_max);
  IterationRecord r;
  r.iter = iter_;
  r.objective = it.f / it.sf;
  r.primal_inf = err_.primal;
  r.dual_inf = err_.dual_scaled;
  r.step_length = alpha;
  r.step_norm = last_w_.size() == it.w.size() ? (it.w - last_w_).lpNorm<Eigen::Infinity>() : 0.0;
  before_last_w_ = last_w_;
  last_w_ = it.w;
  r.penalty = nu_qp;
  const int qp_its = static_cast<int>(qp_total - qp_recorded_);
  before_qp_recorded_ = qp_recorded_;
  qp_recorded_ = qp_total;
  r.qp_iterations = qp_its;
  stamp_iteration(r, clock_, it.w.data(), it.w.size());
  if (so_.on_iteration) so_.on_iteration(r);
  s.history.push_back(std::move(r));
  if (so_.print_level > 0)
    std::printf("sqp %4d  f %+.10e  pr %.2e  du %.2e  E %.2e  alpha %.2e  nu %.2e  qp %d  delta %.1e\n", iter_,
                it.f / it.sf, err_.primal, err_.dual_scaled, err_.error_scaled, alpha, nu_qp, qp_its, delta);
}

bool IterationLog::converged() const {
  const double tol = so_.tol;
  return err_.error_scaled <= tol && err_.primal <= so_.primal_tol() && err_.dual <= o_.s_max * tol &&
         err_.compl_ <= o_.s_max * tol;
}

bool IterationLog::at_limit(SolveSummary& s) const {
  if (iter_ >= so_.max_iter) {
    set_status(s, "max_iter",
               "iteration limit of " + std::to_string(so_.max_iter) + " reached");
    return true;
  }
  if (Clock::now() > deadline_) {
    set_status(s, "time_limit",
               "wall-clock limit of " + std::to_string(so_.time_limit_s) + " s reached");
    return true;
  }
  return false;
}

}  // namespace tb::sqp
