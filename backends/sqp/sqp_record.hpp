// The sqp backend's iteration record, termination test and limits, and the statuses it ends with.
#pragma once

#include <string>

#include "backends/nlp/solver.hpp"
#include "backends/sqp/sqp_iterate.hpp"
#include "backends/sqp/sqp_qp.hpp"
#include "backends/sqp/sqp_solver.hpp"

namespace tb::sqp {

/// Ends the solve: the native status, its unified status (sqp_termination) and the message of the summary.
void set_status(SolveSummary& s, const char* native_status, std::string message);
/// Whether the QP r failed; if so, the summary says how (time limit or numerical trouble).
bool qp_failed(const QpResult& r, double time_limit_s, SolveSummary& s);

class IterationLog {
 public:
  IterationLog(const SolverOptions& so, const SqpOptions& o, Clock::time_point deadline, const Stopwatch& clock)
      : so_(so), o_(o), deadline_(deadline), clock_(clock) {}
  /// Measures the KKT error at the iterate and appends iteration iter() to s.history (and prints it):
  /// alpha the step length that led here, nu_qp the QP's elastic weight, qp_total the interior-point
  /// iterations of every QP solved so far (StepComputation::Stats::qp_iterations). The record's
  /// qp_iterations are those since the previous record: the step's QP and, where the step was steered,
  /// retried or restored, the other QPs it took, so that the history sums to every QP iteration.
  void record(const SqpIterate& it, SolveSummary& s, double alpha, double nu_qp, long qp_total, double delta);
  /// The termination test on the last recorded KKT error (see backends/sqp/sqp_solver.hpp).
  bool converged() const;
  /// Iteration or time limit reached; the summary says which.
  bool at_limit(SolveSummary& s) const;
  /// The KKT error of the last record.
  const KktError& error() const { return err_; }
  int iter() const { return iter_; }
  void next() { ++iter_; }
  /// At the end of a solve: the QP iterations since the last record (an iteration that ended the solve before
  /// it reached a new iterate: a failed QP, line search or restoration, a limit, an evaluation error) added
  /// to the last record, so that the history's rows sum to every QP iteration of the solve.
  void settle_qp(SolveSummary& s, long qp_total) {
    if (!s.history.empty()) s.history.back().qp_iterations += static_cast<int>(qp_total - qp_recorded_);
    qp_recorded_ = qp_total;
  }
  /// Removes the last record, so that its point is recorded again as the next iterate.
  void take_back(SolveSummary& s) {
    s.history.pop_back();
    --iter_;
    last_w_ = before_last_w_;
    qp_recorded_ = before_qp_recorded_;
  }

 private:
  const SolverOptions& so_;
  const SqpOptions& o_;
  Clock::time_point deadline_;
  const Stopwatch& clock_;
  int iter_ = 0;
  KktError err_;
  Eigen::VectorXd last_w_, before_last_w_;  ///< the recorded iterates (step_norm; take_back restores)
  long qp_recorded_ = 0, before_qp_recorded_ = 0;  ///< qp_total at the last record and at the one before
};

}  // namespace tb::sqp
