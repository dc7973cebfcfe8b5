// The interior-point QP's residuals and its termination test: convergence, the unregularized finish,
// the attainable accuracy of a stalled iteration, the iteration and time limits.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "backends/sqp/sqp_qp.hpp"

namespace tb::sqp {

void InteriorPointQp::update_slacks() {
  const QpIterate& x = x_;
  // the bounds as classify() masked them (-inf / +inf where missing): a missing bound's slack is +inf
  wl_ = x.d - b_dl_, wu_ = b_du_ - x.d;
  wsl_ = x.s - b_rl_, wsu_ = b_ru_ - x.s;
  // 1 / +inf = +0: a missing bound drops out of every product with its reciprocal
  wl_inv_ = wl_.cwiseInverse(), wu_inv_ = wu_.cwiseInverse();
  wsl_inv_ = wsl_.cwiseInverse(), wsu_inv_ = wsu_.cwiseInverse();
  p_inv_ = x.p.cwiseInverse(), q_inv_ = x.q.cwiseInverse();
  for (int j : free_idx_) p_inv_(j) = q_inv_(j) = 0;  // free rows have no elastic pair
  // A missing pair's multiplier is 0: through max(z, DBL_MIN) its reciprocal is finite, and it multiplies
  // only that pair's step, which is 0.
  auto inv = [](const Eigen::VectorXd& z, Eigen::VectorXd& zi) {
    zi = z.cwiseMax(std::numeric_limits<double>::min()).cwiseInverse();
  };
  inv(x.zl, z_inv_.zl), inv(x.zu, z_inv_.zu), inv(x.zsl, z_inv_.zsl), inv(x.zsu, z_inv_.zsu);
  inv(x.zp, z_inv_.zp), inv(x.zq, z_inv_.zq);
}

// The residuals at x_ (and its slacks, which the rest of the iteration reads from here on).
void InteriorPointQp::compute_residuals(double delta) {
  const QpData& qp = *qp_;
  const double sigma = qp.sigma, nu = qp.nu;
  const QpIterate& x = x_;
  QpResiduals& r = r_;
  update_slacks();
  matvec_h(x.d, r.Hd);
  matvec_at(x.y, r.Aty);
  matvec_a(x.d, r.Ad);
  r.rd = sigma * (r.Hd + delta * x.d + qp.g) + r.Aty - x.zl + x.zu;
  // an equality row's slack is its bound (row_eq_), an inequality row's is s (row_ineq_ = 1)
  r.ry = qp.c + r.Ad + x.p - x.q - row_ineq_.cwiseProduct(x.s) - row_eq_;
  r.rs = row_ineq_.cwiseProduct(x.zsu - x.y - x.zsl);
  r.rp = (nu + x.y.array() - x.zp.array()).matrix();
  r.rq = (nu - x.y.array() - x.zq.array()).matrix();
  for (int i : fixed_idx_) r.rd(i) = 0;
  for (int j : free_idx_) r.ry(j) = r.rs(j) = r.rp(j) = r.rq(j) = 0;
}

namespace {

// A slack with a missing bound's +inf as the largest finite number: its products with that pair's
// multiplier (0) and step (0) are 0, as a missing pair contributes nothing.
auto finite_slack(const Eigen::VectorXd& w) { return w.array().min(std::numeric_limits<double>::max()); }

}  // namespace

// Mean of the complementarity products w z over every pair; *mu_max gets the largest.
double InteriorPointQp::complementarity(double* mu_max) const {
  const QpIterate& x = x_;
  double sum = 0, mx = 0;
  auto add = [&](const auto& wz) {
    sum += wz.sum();
    mx = std::max(mx, wz.maxCoeff());
  };
  add(finite_slack(wl_) * x.zl.array());
  add(finite_slack(wu_) * x.zu.array());
  add(x.p.array() * x.zp.array());  // free rows: z_p = z_q = 0
  add(x.q.array() * x.zq.array());
  add(finite_slack(wsl_) * x.zsl.array());
  add(finite_slack(wsu_) * x.zsu.array());
  if (mu_max) *mu_max = mx;
  return npairs_ > 0 ? sum / npairs_ : 0.0;
}

// Mean complementarity after the affine steps ap (primal) and ad (dual) along dir_.
double InteriorPointQp::affine_complementarity(double ap, double ad) const {
  const QpIterate& x = x_;
  const QpIterate& dir = dir_;
  auto sum = [&](const auto& w, const auto& dw, const Eigen::VectorXd& z, const Eigen::VectorXd& dz) {
    return ((w + ap * dw) * (z.array() + ad * dz.array())).sum();
  };
  const double mu_aff = sum(finite_slack(wl_), dir.d.array(), x.zl, dir.zl) +
                        sum(finite_slack(wu_), -dir.d.array(), x.zu, dir.zu) +
                        sum(x.p.array(), dir.p.array(), x.zp, dir.zp) + sum(x.q.array(), dir.q.array(), x.zq, dir.zq) +
                        sum(finite_slack(wsl_), dir.s.array(), x.zsl, dir.zsl) +
                        sum(finite_slack(wsu_), -dir.s.array(), x.zsu, dir.zsu);
  return npairs_ > 0 ? mu_aff / npairs_ : 0;
}

QpErrors InteriorPointQp::measure() const {
  const QpIterate& x = x_;
  const QpResiduals& r = r_;
  const double sigma = qp_->sigma, nu = qp_->nu;
  QpErrors e;
  e.mu = complementarity(&e.mu_max);
  e.ynorm = x.y.lpNorm<Eigen::Infinity>();
  // Stationarity in d and complementarity are held to the scale of the objective gradient alone
  // (the step's multipliers, with +-nu on elastic rows, may be far larger and must not loosen the
  // test); the rows' dual residuals (slacks, elastic variables) to the scale of nu and y.
  e.scale_d = 1 + gnorm_;
  const double scale_e = 1 + std::max(nu, e.ynorm);
  const double err_e = std::max({r.rs.lpNorm<Eigen::Infinity>(), r.rp.lpNorm<Eigen::Infinity>(),
                                 r.rq.lpNorm<Eigen::Infinity>(), 0.0});
  e.err_d = std::max(r.rd.lpNorm<Eigen::Infinity>(), err_e * e.scale_d / scale_e);
  e.err_p = r.ry.lpNorm<Eigen::Infinity>();
  // ... but never below what rounding leaves of the sums that make up the residuals
  e.floor_d = 1e-13 * std::max({r.Aty.lpNorm<Eigen::Infinity>(), x.zl.lpNorm<Eigen::Infinity>(),
                                x.zu.lpNorm<Eigen::Infinity>(), sigma * r.Hd.lpNorm<Eigen::Infinity>()});
  e.floor_p = 1e-13 * (r.Ad.lpNorm<Eigen::Infinity>() + x.p.lpNorm<Eigen::Infinity>() +
                       x.q.lpNorm<Eigen::Infinity>() + x.s.lpNorm<Eigen::Infinity>());
  // Progress measure: how far the worst test is from passing.
  e.ratio = std::max({e.err_d / (opt_.tol * e.scale_d + e.floor_d), e.err_p / (opt_.tol * (1 + cnorm_) + e.floor_p),
                      e.mu_max / (10 * opt_.tol * e.scale_d)});
  return e;
}

QpNext InteriorPointQp::check_termination(const QpErrors& e, int it, std::chrono::steady_clock::time_point deadline,
                                          QpProgress& pr, QpResult& res) {
  if (!std::isfinite(e.err_d) || !std::isfinite(e.err_p) || !std::isfinite(e.mu)) {
    res.status = QpStatus::kFailed;
    res.message = "non-finite QP iterate";
    return QpNext::kStop;
  }
  if (opt_.print_level > 0)
    std::printf("   qp %3d  err_d %.2e  err_p %.2e  mu %.2e  mu_max %.2e  delta %.1e  |y| %.2e\n", it, e.err_d, e.err_p,
                e.mu, e.mu_max, pr.delta, e.ynorm);
  // Where the ratio stops improving within a factor 1e3 of the tolerance the iterate is at the
  // accuracy the linear algebra attains.
  if (e.ratio < 0.9 * pr.best_ratio) {
    pr.best_ratio = e.ratio;
    pr.best_it = it;
    best_ = x_;
    pr.best_delta = pr.delta;
  }
  // No progress for a while (or out of iterations): the best iterate is the answer when it is
  // within 1e4 of the tolerances (the accuracy the factorization attains at extreme barrier scales).
  const bool stagnated = it - pr.best_it >= 8 || it >= opt_.max_iter;
  if (stagnated && pr.best_ratio <= 1e4 && e.ratio > 1) {
    x_ = best_;
    pr.delta = pr.best_delta;
    pr.delta_cur = pr.delta;
    res.status = QpStatus::kOptimal;
    res.message = "at the attainable accuracy";
    return QpNext::kStop;
  }
  if (e.ratio <= 1) {
    res.status = QpStatus::kOptimal;
    // Converged with a regularized Hessian: the regularization may only have been needed far from
    // the solution (where the bounds' barrier terms are still small). If the Newton matrix has the
    // right inertia without it here, finish without it, so the step is the unregularized SQP step.
    if (pr.delta_cur > qp_->delta_floor && !pr.relaxed && qp_->delta_floor == 0) {
      pr.relaxed = true;
      pr.relax_iter = it + 1;
      pr.delta_before = pr.delta_cur;
      pr.delta_cur = 0;
      pr.best_ratio = kInf;  // the residuals change with delta
      pr.best_it = it + 1;
      return QpNext::kRestart;
    }
    return QpNext::kStop;
  }
  if (it >= opt_.max_iter) {
    res.status = QpStatus::kIterationLimit;
    res.message = "QP iteration limit";
    return QpNext::kStop;
  }
  if (std::chrono::steady_clock::now() > deadline) {
    res.status = QpStatus::kTimeLimit;
    res.message = "time limit in QP";
    return QpNext::kStop;
  }
  return QpNext::kStep;
}

}  // namespace tb::sqp
