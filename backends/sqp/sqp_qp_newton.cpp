// The interior-point QP's Newton steps: the reduced Newton matrix and its factorization with inertia
// correction (delta regularization), the predictor and corrector directions (with iterative
// refinement), step lengths by the fraction to the boundary, and the step itself.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "backends/sqp/sqp_qp.hpp"

namespace tb::sqp {

// Sigma of every complementarity pair and the (2,2) block D of the reduced Newton matrix.
void InteriorPointQp::newton_diagonals() {
  const QpIterate& x = x_;
  QpNewtonDiagonals& nd = nd_;
  for (int i = 0; i < n_; ++i) {
    double S = 0;
    if (hl_[i]) S += x.zl(i) / wl_(i);
    if (hu_[i]) S += x.zu(i) / wu_(i);
    nd.Sd(i) = S;
  }
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) {
      nd.Sp(j) = nd.Sq(j) = nd.Ss(j) = 1;
      dy_true_(j) = dy_(j) = 1;
      continue;
    }
    nd.Sp(j) = x.zp(j) / x.p(j);
    nd.Sq(j) = x.zq(j) / x.q(j);
    double D = 1 / nd.Sp(j) + 1 / nd.Sq(j);
    if (!eq_[j]) {
      double S = 0;
      if (sl_[j]) S += x.zsl(j) / wsl_(j);
      if (su_[j]) S += x.zsu(j) / wsu_(j);
      nd.Ss(j) = S;
      D += 1 / S;
    } else {
      nd.Ss(j) = 1;
    }
    dy_true_(j) = D;
    dy_(j) = std::max(D, opt_.static_reg);
  }
}

// Factors K with delta = pr.delta_cur, raising delta until the inertia is (n, m, 0) (Ipopt
// implementation paper, Algorithm IC). At the unregularized finish (it == relax_iter) a wrong inertia
// is not corrected: the regularization is needed, and the converged point is kept.
bool InteriorPointQp::factor_with_inertia_correction(int it, const double* delta_last, QpProgress& pr) {
  const QpData& qp = *qp_;
  const double sigma = qp.sigma;
  for (int attempt = 0; attempt < 80; ++attempt) {
    dx_true_ = nd_.Sd.array() + sigma * pr.delta_cur;
    if (qp.h_diag.size() == n_) dx_true_ += sigma * qp.h_diag;
    dx_ = dx_true_;
    Inertia in;
    const bool ok = lin().factor(dx_, dy_, &in);
    if (ok && in.positive == n_ && in.negative == m_ && in.zero == 0) return true;
    if (it == pr.relax_iter && pr.delta_cur == 0) return false;
    if (pr.delta_cur == 0 || (pr.delta_cur == qp.delta_floor && attempt == 0)) {
      const double from_last = std::max(opt_.delta_min, opt_.kappa_minus * *delta_last);
      pr.delta_cur = std::max(qp.delta_floor, *delta_last == 0 ? opt_.delta_first : from_last);
    } else {
      pr.delta_cur *= *delta_last == 0 ? opt_.kappa_plus_first : opt_.kappa_plus;
    }
    if (pr.delta_cur > opt_.delta_max) return false;
  }
  return false;
}

QpNext InteriorPointQp::factorize(int it, double* delta_last, QpProgress& pr, QpResult& res) {
  newton_diagonals();
  if (!factor_with_inertia_correction(it, delta_last, pr)) {
    if (it == pr.relax_iter && pr.delta_cur == 0) {
      pr.delta = pr.delta_cur = pr.delta_before;
      res.status = QpStatus::kOptimal;
    } else {
      res.status = QpStatus::kFailed;
      res.message = "KKT matrix could not be regularized";
    }
    return QpNext::kStop;
  }
  if (pr.delta_cur != pr.delta) {
    *delta_last = pr.delta_cur;
    pr.delta = pr.delta_cur;
    compute_residuals(pr.delta);  // rd depends on delta
  }
  have_factor_ = true;
  return QpNext::kStep;
}

// The Newton direction dir_ for the given complementarity targets, on the reduced system (slacks and
// elastic variables eliminated), and its largest steps by the fraction tau to the boundary (*ap primal,
// *ad dual, if given); false if it is not finite.
bool InteriorPointQp::direction(const QpTargets& target, bool refine, double tau, double* ap, double* ad) {
  reduced_rhs(target);
  if (refine) {
    if (!solve_refined(rhs_)) return false;
  } else {
    lin().solve(rhs_);
    if (!rhs_.allFinite()) return false;
  }
  double a_p, a_d;
  back_substitute(target, tau, &a_p, &a_d);
  if (ap && opt_.print_level > 1) print_step_limits(tau);
  if (ap) *ap = a_p;
  if (ad) *ad = a_d;
  return true;
}

namespace {

// min(a, -tau w / dw) where dw < 0 (the fraction to the boundary of one pair, tau in (0, 1]), dividing
// only where the quotient can be below a: for dw < 0, fl(x / dw) < a implies x > a dw exactly, hence
// x > thr = fl(fl(fl(a dw) c) - 1e-300) <= a dw (c > 1 covers the rounding of a dw; the 1e-300 that of
// subnormal products). A missing bound (w = +inf) never limits.
inline double step_limit(double a, double tau, double w, double dw) {
  constexpr double c = 1 + 1e-9;
  const double x = -tau * w;
  if (dw < 0 && x > a * dw * c - 1e-300) {
    const double r = x / dw;
    if (r < a) return r;
  }
  return a;
}

}  // namespace

// Right-hand side of the reduced system; keeps r-hat of the slacks and elastic variables in dir_.s,
// dir_.p, dir_.q for the back substitution.
void InteriorPointQp::reduced_rhs(const QpTargets& target) {
  if (target.aff) reduced_rhs_for<true>(target);
  else reduced_rhs_for<false>(target);
}

// For the predictor (targets 0) the terms t / w are 0 / w = +0 (w > 0) and are left out: z - 0 is z.
template <bool kCorrector>
void InteriorPointQp::reduced_rhs_for(const QpTargets& target) {
  const QpData& qp = *qp_;
  const double nu = qp.nu;
  const QpIterate& x = x_;
  const QpResiduals& r = r_;
  const QpNewtonDiagonals& nd = nd_;
  QpIterate& dir = dir_;
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    if (fixed_[i]) {
      rhs_(i) = 0;
      continue;
    }
    double ri = r.rd(i);
    if (hl_[i]) {
      if constexpr (kCorrector) ri += x.zl(i) - target(QpPair::kDLower, i) / wl_(i);
      else ri += x.zl(i);
    }
    if (hu_[i]) {
      if constexpr (kCorrector) ri += -x.zu(i) + target(QpPair::kDUpper, i) / wu_(i);
      else ri += -x.zu(i);
    }
    rhs_(i) = -ri;
  }
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) {
      rhs_(n + j) = 0;
      continue;
    }
    double rph = nu + x.y(j), rqh = nu - x.y(j);
    if constexpr (kCorrector) {
      rph -= target(QpPair::kP, j) / x.p(j);
      rqh -= target(QpPair::kQ, j) / x.q(j);
    }
    double rj = r.ry(j) - rph / nd.Sp(j) + rqh / nd.Sq(j);
    if (!eq_[j]) {
      double rsh = r.rs(j);
      if (sl_[j]) {
        if constexpr (kCorrector) rsh += x.zsl(j) - target(QpPair::kSLower, j) / wsl_(j);
        else rsh += x.zsl(j);
      }
      if (su_[j]) {
        if constexpr (kCorrector) rsh += -x.zsu(j) + target(QpPair::kSUpper, j) / wsu_(j);
        else rsh += -x.zsu(j);
      }
      rj += rsh / nd.Ss(j);
      dir.s(j) = rsh;
    }
    dir.p(j) = rph;
    dir.q(j) = rqh;
    rhs_(n + j) = -rj;
  }
}

// The eliminated components of dir_ from the reduced system's solution rhs_ = [dd; dy], and the largest
// steps along it (*ap, *ad) keeping the primal slacks and the duals at least (1 - tau) of their value.
// Every pair is tested: a missing bound has slack +inf, and the multipliers of missing bounds and free
// rows and the elastic variables of free rows are zero with zero steps, so they do not limit.
void InteriorPointQp::back_substitute(const QpTargets& target, double tau, double* ap, double* ad) {
  const QpIterate& x = x_;
  const QpNewtonDiagonals& nd = nd_;
  QpIterate& dir = dir_;
  dir.d = rhs_.head(n_);
  dir.y = rhs_.tail(m_);
  double a_p = 1, a_d = 1;
  for (int i = 0; i < n_; ++i) {
    if (fixed_[i]) {
      dir.d(i) = dir.zl(i) = dir.zu(i) = 0;
      continue;
    }
    if (hl_[i]) {
      const double w = wl_(i), t = target(QpPair::kDLower, i);
      dir.zl(i) = (t - w * x.zl(i) - x.zl(i) * dir.d(i)) / w;
    } else {
      dir.zl(i) = 0;
    }
    if (hu_[i]) {
      const double w = wu_(i), t = target(QpPair::kDUpper, i);
      dir.zu(i) = (t - w * x.zu(i) + x.zu(i) * dir.d(i)) / w;
    } else {
      dir.zu(i) = 0;
    }
    a_p = step_limit(a_p, tau, wl_(i), dir.d(i));
    a_p = step_limit(a_p, tau, wu_(i), -dir.d(i));
    a_d = step_limit(a_d, tau, x.zl(i), dir.zl(i));
    a_d = step_limit(a_d, tau, x.zu(i), dir.zu(i));
  }
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) {
      dir.y(j) = dir.s(j) = dir.p(j) = dir.q(j) = dir.zsl(j) = dir.zsu(j) = dir.zp(j) = dir.zq(j) = 0;
      continue;
    }
    const double dp = -(dir.y(j) + dir.p(j)) / nd.Sp(j);
    const double dq = (dir.y(j) - dir.q(j)) / nd.Sq(j);
    const double tp = target(QpPair::kP, j), tq = target(QpPair::kQ, j);
    dir.p(j) = dp;
    dir.q(j) = dq;
    dir.zp(j) = (tp - x.p(j) * x.zp(j) - x.zp(j) * dp) / x.p(j);
    dir.zq(j) = (tq - x.q(j) * x.zq(j) - x.zq(j) * dq) / x.q(j);
    if (!eq_[j]) {
      const double ds = (dir.y(j) - dir.s(j)) / nd.Ss(j);
      dir.s(j) = ds;
      if (sl_[j]) {
        const double w = wsl_(j), t = target(QpPair::kSLower, j);
        dir.zsl(j) = (t - w * x.zsl(j) - x.zsl(j) * ds) / w;
      } else {
        dir.zsl(j) = 0;
      }
      if (su_[j]) {
        const double w = wsu_(j), t = target(QpPair::kSUpper, j);
        dir.zsu(j) = (t - w * x.zsu(j) + x.zsu(j) * ds) / w;
      } else {
        dir.zsu(j) = 0;
      }
    } else {
      dir.s(j) = dir.zsl(j) = dir.zsu(j) = 0;
    }
    a_p = step_limit(a_p, tau, x.p(j), dir.p(j));
    a_p = step_limit(a_p, tau, x.q(j), dir.q(j));
    a_p = step_limit(a_p, tau, wsl_(j), dir.s(j));
    a_p = step_limit(a_p, tau, wsu_(j), -dir.s(j));
    a_d = step_limit(a_d, tau, x.zp(j), dir.zp(j));
    a_d = step_limit(a_d, tau, x.zq(j), dir.zq(j));
    a_d = step_limit(a_d, tau, x.zsl(j), dir.zsl(j));
    a_d = step_limit(a_d, tau, x.zsu(j), dir.zsu(j));
  }
  *ap = a_p;
  *ad = a_d;
}

// Which pair limits each step length (diagnostics: the kind, 0..5 as QpPair, and the index).
void InteriorPointQp::print_step_limits(double tau) const {
  const QpIterate& x = x_;
  const QpIterate& dir = dir_;
  double a_p = 1, a_d = 1;
  int kp = -1, kd = -1, ip = -1, id = -1;
  auto lim = [tau](double& a, double w, double dw, int& kk, int& ii, int k, int i) {
    if (dw < 0 && -tau * w / dw < a) a = -tau * w / dw, kk = k, ii = i;
  };
  for (int i = 0; i < n_; ++i) {
    if (hl_[i]) lim(a_p, wl_(i), dir.d(i), kp, ip, 0, i), lim(a_d, x.zl(i), dir.zl(i), kd, id, 0, i);
    if (hu_[i]) lim(a_p, wu_(i), -dir.d(i), kp, ip, 1, i), lim(a_d, x.zu(i), dir.zu(i), kd, id, 1, i);
  }
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) continue;
    lim(a_p, x.p(j), dir.p(j), kp, ip, 4, j), lim(a_d, x.zp(j), dir.zp(j), kd, id, 4, j);
    lim(a_p, x.q(j), dir.q(j), kp, ip, 5, j), lim(a_d, x.zq(j), dir.zq(j), kd, id, 5, j);
    if (sl_[j]) lim(a_p, wsl_(j), dir.s(j), kp, ip, 2, j), lim(a_d, x.zsl(j), dir.zsl(j), kd, id, 2, j);
    if (su_[j]) lim(a_p, wsu_(j), -dir.s(j), kp, ip, 3, j), lim(a_d, x.zsu(j), dir.zsu(j), kd, id, 3, j);
  }
  std::printf("        limit p: kind %d idx %d   d: kind %d idx %d\n", kp, ip, kd, id);
}

// Mean complementarity after the affine steps ap (primal) and ad (dual) along dir_.
double InteriorPointQp::affine_complementarity(double ap, double ad) const {
  const QpIterate& x = x_;
  const QpIterate& dir = dir_;
  double mu_aff = 0;
  auto acc = [&](double w, double dw, double z, double dz) { mu_aff += (w + ap * dw) * (z + ad * dz); };
  for (int i = 0; i < n_; ++i) {
    if (hl_[i]) acc(wl_(i), dir.d(i), x.zl(i), dir.zl(i));
    if (hu_[i]) acc(wu_(i), -dir.d(i), x.zu(i), dir.zu(i));
  }
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) continue;
    acc(x.p(j), dir.p(j), x.zp(j), dir.zp(j));
    acc(x.q(j), dir.q(j), x.zq(j), dir.zq(j));
    if (sl_[j]) acc(wsl_(j), dir.s(j), x.zsl(j), dir.zsl(j));
    if (su_[j]) acc(wsu_(j), -dir.s(j), x.zsu(j), dir.zsu(j));
  }
  return npairs_ > 0 ? mu_aff / npairs_ : 0;
}

void InteriorPointQp::take_step(double a) {
  const QpData& qp = *qp_;
  QpIterate& x = x_;
  x.add_scaled(a, dir_);
  // Keep every slack representable: d - d_l computed in floating point must stay positive.
  for (int i = 0; i < n_; ++i) {
    if (hl_[i]) x.d(i) = std::max(x.d(i), qp.d_l(i) + kTinySlack * std::max(1.0, std::abs(qp.d_l(i))));
    if (hu_[i]) x.d(i) = std::min(x.d(i), qp.d_u(i) - kTinySlack * std::max(1.0, std::abs(qp.d_u(i))));
  }
  for (int j = 0; j < m_; ++j) {
    if (sl_[j]) x.s(j) = std::max(x.s(j), qp.r_l(j) + kTinySlack * std::max(1.0, std::abs(qp.r_l(j))));
    if (su_[j]) x.s(j) = std::min(x.s(j), qp.r_u(j) - kTinySlack * std::max(1.0, std::abs(qp.r_u(j))));
    x.p(j) = std::max(x.p(j), 1e-300);
    x.q(j) = std::max(x.q(j), 1e-300);
  }
}

}  // namespace tb::sqp
