#include "backends/sqp/sqp_qp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace tb::sqp {
std::string to_string(QpStatus s) {
  switch (s) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kIterationLimit: return "iteration_limit";
    case QpStatus::kTimeLimit: return "time_limit";
    case QpStatus::kFailed: break;
  }
  return "failed";
}

void InteriorPointQp::analyze(int n, int m, const Sparsity& h_pattern, const Sparsity& a_pattern,
                              const std::vector<char>& var_fixed, const std::vector<char>& row_free,
                              KktOrdering ordering, const QpOptions& options, QpLinearSolver linear_solver,
                              const StageLayout* layout) {
  opt_ = options;
  n_ = n;
  m_ = m;
  riccati_on_ = linear_solver == QpLinearSolver::kRiccati && layout &&
                riccati_.analyze(n, m, h_pattern, a_pattern, var_fixed, row_free, *layout);
  if (!riccati_on_) ldl_.analyze(n, m, h_pattern, a_pattern, var_fixed, row_free, ordering);
  h_mul_.build(h_pattern, n, GatherProduct::Kind::kSymmetric);
  a_mul_.build(a_pattern, m, GatherProduct::Kind::kRows);
  at_mul_.build(a_pattern, n, GatherProduct::Kind::kColumns);
  // the interior point's workspace: its sizes are the NLP's, fixed here for every QP of it
  dir_.resize(n, m);
  aff_.resize(n, m);
  r_.resize(n, m);
  nd_.resize(n, m);
  rhs_.resize(n + m);
  dx_.setZero(n);
  dy_.setZero(m);
  dx_true_.setZero(n);
  dy_true_.setZero(m);
  res_.setZero(n + m);
  rhs_copy_.setZero(n + m);
  have_factor_ = false;
}

void GatherProduct::build(const Sparsity& p, int n_out, Kind kind) {
  const int nnz = p.nnz();
  start_.assign(n_out + 1, 0);
  auto each = [&](auto&& f) {  // (output, input, value index) in the triplet loops' order
    for (int k = 0; k < nnz; ++k) {
      const int r = p.rows[k], c = p.cols[k];
      if (kind == Kind::kRows) f(r, c, k);
      else if (kind == Kind::kColumns) f(c, r, k);
      else {
        f(r, c, k);
        if (r != c) f(c, r, k);
      }
    }
  };
  each([&](int out, int, int) { ++start_[out + 1]; });
  for (int i = 0; i < n_out; ++i) start_[i + 1] += start_[i];
  src_.resize(start_[n_out]);
  in_.resize(start_[n_out]);
  val_.resize(start_[n_out]);
  std::vector<int> pos(start_.begin(), start_.end() - 1);
  each([&](int out, int in, int k) {
    src_[pos[out]] = k;
    in_[pos[out]++] = in;
  });
}

void GatherProduct::set_values(const double* v) {
  for (std::size_t e = 0; e < src_.size(); ++e) val_[e] = v[src_[e]];
}

void GatherProduct::apply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  const int n_out = static_cast<int>(start_.size()) - 1;
  y.resize(n_out);
  const double* xv = x.data();
  for (int i = 0; i < n_out; ++i) {
    double s = 0;
    for (int e = start_[i]; e < start_[i + 1]; ++e) s += val_[e] * xv[in_[e]];
    y(i) = s;
  }
}

void InteriorPointQp::matvec_h(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  h_mul_.apply(x, y);
  if (qp_->h_diag.size() == n_) y += qp_->h_diag.cwiseProduct(x);
}

void InteriorPointQp::matvec_a(const Eigen::VectorXd& x, Eigen::VectorXd& y) const { a_mul_.apply(x, y); }

void InteriorPointQp::matvec_at(const Eigen::VectorXd& x, Eigen::VectorXd& y) const { at_mul_.apply(x, y); }

// Solves with the regularized factorization and refines against the true diagonals (dx_true_, dy_true_).
bool InteriorPointQp::solve_refined(Eigen::VectorXd& rhs) {
  rhs_copy_ = rhs;
  lin().solve(rhs);
  const double bnorm = rhs_copy_.lpNorm<Eigen::Infinity>();
  for (int it = 0; it < opt_.refinement_steps; ++it) {
    lin().multiply(dx_true_, dy_true_, rhs, res_);
    res_ = rhs_copy_ - res_;
    const double r = res_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(r)) return false;
    if (opt_.print_level > 2)
      std::printf("          refine %d  |r| %.2e  |b| %.2e  pivot ratio %.2e\n", it, r, bnorm, lin().min_pivot_ratio());
    if (r <= opt_.refinement_factor * opt_.tol * (1 + bnorm)) break;
    lin().solve(res_);
    rhs += res_;
  }
  return rhs.allFinite();
}

QpResult InteriorPointQp::solve(const QpData& qp, double* delta_last, std::chrono::steady_clock::time_point deadline,
                                bool alternate_start) {
  qp_ = &qp;
  QpResult res;
  lin().set_values(qp.h_values, qp.sigma, qp.a_values);
  h_mul_.set_values(qp.h_values);
  a_mul_.set_values(qp.a_values);
  at_mul_.set_values(qp.a_values);
  classify(qp);
  warm_ = qp.warm && !alternate_start && qp.y0.size() == m_;
  // First the equality-constrained QP on the predicted face (one factorization), then the interior point.
  if (opt_.predict_active_set && !alternate_start && qp.delta_floor == 0 && qp.y0.size() == m_ &&
      solve_predicted(&res)) {
    finish(res, nullptr, nullptr);
    return res;
  }
  have_factor_ = false;
  interior_point(delta_last, deadline, opt_.jump_start != alternate_start && !(warm_ && opt_.warm_point), res);
  finish(res, &x_.p, &x_.q);
  return res;
}

// Mehrotra's predictor-corrector on the elastic QP. Each iteration: residuals and the termination
// test (which may restart the iteration unregularized), the Newton matrix with inertia correction,
// then the jump start (first iteration only) or a predictor-corrector step.
void InteriorPointQp::interior_point(double* delta_last, std::chrono::steady_clock::time_point deadline,
                                     bool jump_start, QpResult& res) {
  const QpData& qp = *qp_;
  if (warm_ && opt_.warm_point) warm_point();
  else initial_point();
  gnorm_ = qp.sigma * qp.g.lpNorm<Eigen::Infinity>();
  cnorm_ = qp.c.lpNorm<Eigen::Infinity>();
  QpProgress pr;
  pr.delta_cur = qp.delta_floor;
  int it = 0;
  for (;; ++it) {
    pr.delta = pr.delta_cur;
    compute_residuals(pr.delta);
    const QpErrors e = measure();
    const QpNext next = check_termination(e, it, deadline, pr, res);
    if (next == QpNext::kStop) break;
    if (next == QpNext::kRestart) continue;
    if (factorize(it, delta_last, pr, res) == QpNext::kStop) break;
    if (it == 0 && jump_start) {
      // the affine direction, refined because the jump start takes it whole
      if (!direction(QpTargets{}, true)) {
        res.status = QpStatus::kFailed;
        res.message = "non-finite Newton step in QP";
        break;
      }
      jump_start_point();
      continue;
    }
    if (!predictor_corrector(e, pr, res)) break;
  }
  res.iterations = it;
  res.delta = pr.delta;
  res.d = x_.d;
  res.y = x_.y;
  res.z_l = x_.zl;
  res.z_u = x_.zu;
}

// One step of Mehrotra's method from a factorized Newton matrix; false (with res set) ends the QP.
bool InteriorPointQp::predictor_corrector(const QpErrors& e, QpProgress& pr, QpResult& res) {
  // The affine direction only sets the step lengths and the centering of the corrector: it is not refined.
  double ap, ad;
  if (!direction(QpTargets{}, false, 1.0, &ap, &ad)) {
    res.status = QpStatus::kFailed;
    res.message = "non-finite Newton step in QP";
    return false;
  }
  const double mu_aff = affine_complementarity(ap, ad);
  const double sig_c = std::pow(std::clamp(mu_aff / std::max(e.mu, 1e-300), 0.0, 1.0), 3);
  std::swap(aff_, dir_);  // the corrector's direction() overwrites every component of dir_
  // Centering target; kept from falling far below the remaining infeasibility, so that the
  // complementarity does not reach the rounding level while the residuals are still large (the
  // iteration then jams against the bounds).
  const double r_rel = std::max(e.err_d / e.scale_d, e.err_p / (1 + cnorm_));
  const double smu = std::max(sig_c * e.mu, std::min(0.1 * e.mu, 1e-2 * r_rel * e.scale_d));
  // corrector (Mehrotra): targets sigma mu - dw_aff dz_aff
  const double tau = std::clamp(1 - e.mu, opt_.tau_min, 1 - 1e-8);
  if (!direction(QpTargets{&aff_, smu}, true, tau, &ap, &ad)) {
    res.status = QpStatus::kFailed;
    res.message = "non-finite Newton step in QP";
    return false;
  }
  const double a = std::min(ap, ad);
  pr.short_steps = a < 1e-6 ? pr.short_steps + 1 : 0;
  if (pr.short_steps >= opt_.stall_iter) {
    res.status = QpStatus::kFailed;
    res.message = "interior-point QP stalled (step lengths below 1e-6)";
    return false;
  }
  if (opt_.print_level > 0) std::printf("        sigma_c %.2e  alpha_p %.2e  alpha_d %.2e\n", sig_c, ap, ad);
  take_step(a);
  return true;
}

void InteriorPointQp::classify(const QpData& qp) {
  const int n = n_, m = m_;
  fixed_.assign(n, 0), hl_.assign(n, 0), hu_.assign(n, 0);
  eq_.assign(m, 0), freerow_.assign(m, 0), sl_.assign(m, 0), su_.assign(m, 0);
  for (int i = 0; i < n; ++i) {
    fixed_[i] = !qp.var_fixed.empty() && qp.var_fixed[i];
    hl_[i] = !fixed_[i] && std::isfinite(qp.d_l(i));
    hu_[i] = !fixed_[i] && std::isfinite(qp.d_u(i));
  }
  for (int j = 0; j < m; ++j) {
    freerow_[j] = !qp.row_free.empty() && qp.row_free[j];
    eq_[j] = !freerow_[j] && qp.r_l(j) == qp.r_u(j);
    sl_[j] = !freerow_[j] && !eq_[j] && std::isfinite(qp.r_l(j));
    su_[j] = !freerow_[j] && !eq_[j] && std::isfinite(qp.r_u(j));
  }
  // the bounds that exist (update_slacks()) and the slacks' floors of take_step(); -inf / +inf where missing
  auto floor_at = [](double b) { return b + kTinySlack * std::max(1.0, std::abs(b)); };
  b_dl_.setConstant(n, -kInf), b_du_.setConstant(n, kInf), b_rl_.setConstant(m, -kInf), b_ru_.setConstant(m, kInf);
  d_lo_.setConstant(n, -kInf), d_hi_.setConstant(n, kInf), s_lo_.setConstant(m, -kInf), s_hi_.setConstant(m, kInf);
  for (int i = 0; i < n; ++i) {
    if (hl_[i]) b_dl_(i) = qp.d_l(i), d_lo_(i) = floor_at(qp.d_l(i));
    if (hu_[i]) b_du_(i) = qp.d_u(i), d_hi_(i) = -floor_at(-qp.d_u(i));
  }
  row_ineq_.setZero(m), row_eq_.setZero(m);
  for (int j = 0; j < m; ++j) {
    if (sl_[j]) b_rl_(j) = qp.r_l(j), s_lo_(j) = floor_at(qp.r_l(j));
    if (su_[j]) b_ru_(j) = qp.r_u(j), s_hi_(j) = -floor_at(-qp.r_u(j));
    if (eq_[j]) row_eq_(j) = qp.r_l(j);
    if (!freerow_[j] && !eq_[j]) row_ineq_(j) = 1;
  }
  fixed_idx_.clear(), free_idx_.clear();
  for (int i = 0; i < n; ++i)
    if (fixed_[i]) fixed_idx_.push_back(i);
  for (int j = 0; j < m; ++j)
    if (freerow_[j]) free_idx_.push_back(j);
  npairs_ = 0;
  for (int i = 0; i < n; ++i) npairs_ += hl_[i] + hu_[i];
  for (int j = 0; j < m; ++j) npairs_ += freerow_[j] ? 0 : 2 + sl_[j] + su_[j];
}

void InteriorPointQp::finish(QpResult& res, const Eigen::VectorXd* p, const Eigen::VectorXd* q) const {
  const QpData& qp = *qp_;
  Eigen::VectorXd Hd(n_), Ad(m_);
  matvec_h(res.d, Hd);
  res.dHd = res.d.dot(Hd) + res.delta * res.d.squaredNorm();
  res.qp_objective = qp.g.dot(res.d) + 0.5 * res.dHd;
  matvec_a(res.d, Ad);
  double viol = 0, emax = 0, esum = 0;
  res.elastic.setZero(m_);
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) continue;
    const double t = qp.c(j) + Ad(j);
    if (t < qp.r_l(j)) viol += qp.r_l(j) - t;
    if (t > qp.r_u(j)) viol += t - qp.r_u(j);
    if (p && q && std::abs(res.y(j)) >= 0.5 * qp.nu) res.elastic(j) = (*p)(j) + (*q)(j);
    emax = std::max(emax, res.elastic(j));
    esum += res.elastic(j);
  }
  res.lin_infeasibility = viol;
  res.max_elastic = emax;
  res.elastic_l1 = esum;
}

Eigen::VectorXd InteriorPointQp::correction(const Eigen::VectorXd& e) {
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n_ + m_);
  if (!have_factor_) return rhs.head(n_);
  rhs.tail(m_) = -e;
  for (int j = 0; j < m_; ++j)
    if (!qp_->row_free.empty() && qp_->row_free[j]) rhs(n_ + j) = 0;
  if (!solve_refined(rhs)) return Eigen::VectorXd::Zero(n_);
  Eigen::VectorXd dd = rhs.head(n_);
  for (int i = 0; i < n_; ++i)
    if (!qp_->var_fixed.empty() && qp_->var_fixed[i]) dd(i) = 0;
  return dd;
}

}  // namespace tb::sqp
