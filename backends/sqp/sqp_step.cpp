// Step computation of the sqp backend: QP model and QP solves.
#include "backends/sqp/sqp_step.hpp"

#include <algorithm>
#include <cmath>

#include "problem/common/clock.hpp"

namespace tb::sqp {

using Eigen::VectorXd;

void StepComputation::setup(const SqpIterate& it, const SolverOptions& so, const SqpOptions& o,
                            Clock::time_point deadline) {
  o_ = &o;
  deadline_ = deadline;
  exact_ = so.hessian == HessianMode::kExact && it.nlp.has_exact_hessian();
  const Sparsity& jp = it.nlp.jacobian_sparsity();
  if (!exact_) bfgs_.init(it.n, it.nlp.hessian_sparsity());
  const Sparsity& hp = exact_ ? it.nlp.hessian_sparsity() : bfgs_.pattern();
  if (jp.nnz() != static_cast<int>(jp.cols.size())) throw InputError("bad Jacobian pattern");

  QpOptions qpo = o.qp;
  if (so.print_level > 1) qpo.print_level = so.print_level - 1;
  qp_solver_.analyze(it.n, it.m, hp, jp, it.fixed, it.free_row, o.ordering, qpo, o.qp_linear_solver,
                     it.nlp.stage_layout());
  hv_.resize(hp.nnz());
  zero_h_.setZero(hp.nnz());
  qp_.n = it.n;
  qp_.m = it.m;
  qp_.h_pattern = &hp;
  qp_.a_pattern = &jp;
  qp_.var_fixed = it.fixed;
  qp_.row_free = it.free_row;
  // a solve given multipliers starts near a solution: its QPs start from the multipliers (QpOptions::warm_start)
  warm_ = so.lambda0.size() > 0;
}

void StepComputation::evaluate_hessian(const SqpIterate& it) {
  if (!exact_) return;
  // Multipliers of inactive inequalities are zero at a solution; the interior-point QP leaves
  // mu / slack there. The Hessian takes those below 1e-6 of the largest multiplier as exact zeros,
  // so that the NLP can skip their second derivatives (the KKT measure keeps the QP's values).
  lambda_h_ = it.lambda;
  const double cut = 1e-6 * std::max(1.0, it.lambda.lpNorm<Eigen::Infinity>());
  for (int j = 0; j < it.m; ++j)
    if (it.gl(j) != it.gu(j) && std::abs(lambda_h_(j)) <= cut && lambda_h_(j) != 0) lambda_h_(j) = 0, ++stats_.zeroed;
  lambda_h_.array() *= it.sc.array();  // Hessian of s_f f + sum_j lambda~_j s_j c_j
  it.nlp.hessian_values(it.w, it.sf, lambda_h_, hv_);
  if (!hv_.allFinite()) throw EvalError("Hessian values are not finite");
}

void StepComputation::set_model(const SqpIterate& it, bool feasibility) {
  qp_.g = feasibility ? VectorXd::Zero(it.n) : it.g;
  qp_.c = it.c;
  qp_.r_l = it.gl;
  qp_.r_u = it.gu;
  qp_.d_l = it.wl - it.w;
  qp_.d_u = it.wu - it.w;
  if (feasibility) {
    // proximal term zeta/2 ||D_R d||^2, D_R = diag(1 / max(1, |w_i|)) (Ipopt's restoration phase)
    qp_.h_values = zero_h_.data();
    qp_.h_diag = (o_->restoration_zeta * (1.0 / it.w.cwiseAbs().cwiseMax(1.0).array()).square()).matrix();
  } else {
    qp_.h_values = exact_ ? hv_.data() : bfgs_.values().data();
    qp_.h_diag.resize(0);
  }
  qp_.a_values = it.jv.data();
  qp_.warm = warm_ && !feasibility;  // the feasibility QP's multipliers are not the SQP's
}

QpResult StepComputation::solve_qp(const SqpIterate& it, double nu_qp, double nu_ref) {
  const double sig = std::min(1.0, nu_ref / nu_qp);
  qp_.sigma = sig;
  qp_.nu = sig * nu_qp;
  qp_.y0 = sig * it.lambda;
  qp_.z_l0 = sig * it.zl;
  qp_.z_u0 = sig * it.zu;
  // every solve of this QP: shown to the observer (outside the QP's clock), timed and counted
  auto solve = [&](bool alternate_start) {
    if (o_->on_qp) o_->on_qp(qp_, delta_last_, alternate_start);
    const Stopwatch tq;
    QpResult q = qp_solver_.solve(qp_, &delta_last_, deadline_, alternate_start);
    stats_.t_qp += tq.wall_s();
    stats_.qp_iterations += q.iterations;
    return q;
  };
  QpResult r = solve(false);
  stats_.qp_predicted += r.predicted;
  ++stats_.qp_solves;
  // Fallbacks for a QP the interior-point method does not solve: the other starting point, then a
  // proximal regularization delta >= delta_floor (a shorter, better conditioned step).
  for (int k = 0; k < 3 && (r.status == QpStatus::kIterationLimit || r.status == QpStatus::kFailed); ++k) {
    ++stats_.qp_retries;
    qp_.delta_floor = k == 0 ? 0.0 : std::max(1.0, 100 * std::max(delta_last_, r.delta)) * (k == 2 ? 100.0 : 1.0);
    r = solve(k == 0);
  }
  qp_.delta_floor = 0;
  r.y /= sig;
  r.z_l /= sig;
  r.z_u /= sig;
  return r;
}

QpResult StepComputation::solve_feasibility(const SqpIterate& it) {
  set_model(it, true);
  QpResult r = solve_qp(it, 1.0, 1.0);
  set_model(it, false);
  return r;
}

void StepComputation::before_move(const SqpIterate& it) {
  if (exact_) return;
  it.jt_times(it.lambda, grad_l_old_);
  grad_l_old_ += it.g;
}

void StepComputation::after_move(const SqpIterate& it, const VectorXd& step) {
  if (exact_) return;
  // y = grad L(w+) - grad L(w), the new multipliers on both sides
  it.jt_times(it.lambda, grad_l_);
  grad_l_ += it.g;
  bfgs_.update(step, grad_l_ - grad_l_old_);
}

}  // namespace tb::sqp
