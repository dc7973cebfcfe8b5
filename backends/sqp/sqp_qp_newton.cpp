// The interior-point QP's Newton steps: the reduced Newton matrix and its factorization with inertia
// correction (delta regularization), the predictor and corrector directions (with iterative
// refinement), step lengths by the fraction to the boundary, and the step itself.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "backends/sqp/sqp_qp.hpp"

namespace tb::sqp {

// Sigma of every complementarity pair and the (2,2) block D of the reduced Newton matrix. A missing
// bound has z = 0 and 1 / w = 0: it adds nothing.
void InteriorPointQp::newton_diagonals() {
  const QpIterate& x = x_;
  QpNewtonDiagonals& nd = nd_;
  nd.Sd = x.zl.cwiseProduct(wl_inv_) + x.zu.cwiseProduct(wu_inv_);
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) {
      nd.Sp_inv(j) = nd.Sq_inv(j) = nd.Ss_inv(j) = 1;
      dy_true_(j) = dy_(j) = 1;
      continue;
    }
    nd.Sp_inv(j) = x.p(j) * z_inv_.zp(j);
    nd.Sq_inv(j) = x.q(j) * z_inv_.zq(j);
    double D = nd.Sp_inv(j) + nd.Sq_inv(j);
    if (!eq_[j]) {
      nd.Ss_inv(j) = 1 / (x.zsl(j) * wsl_inv_(j) + x.zsu(j) * wsu_inv_(j));
      D += nd.Ss_inv(j);
    } else {
      nd.Ss_inv(j) = 0;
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

// The corrector's target of one kind of pair, t = smu - dw_aff dz_aff (Mehrotra), over all its entries.
template <class DwAff>
auto corrector_target(double smu, const DwAff& dw_aff, const Eigen::VectorXd& dz_aff) {
  return smu - dw_aff * dz_aff.array();
}

}  // namespace

// Right-hand side of the reduced system; keeps r-hat of the slacks and elastic variables in dir_.s,
// dir_.p, dir_.q for the back substitution.
void InteriorPointQp::reduced_rhs(const QpTargets& target) {
  if (target.aff) reduced_rhs_for<true>(target);
  else reduced_rhs_for<false>(target);
}

// For the predictor (targets 0) the terms t / w are 0 / w = +0 (w > 0) and are left out: z - 0 is z. A
// missing bound has z = 0 and 1 / w = 0, so its terms vanish without a test (an equality row's slack
// terms too: r_s = 0 there); fixed variables and free rows get 0 afterwards.
template <bool kCorrector>
void InteriorPointQp::reduced_rhs_for(const QpTargets& target) {
  const double nu = qp_->nu;
  const QpIterate& x = x_;
  const QpResiduals& r = r_;
  const QpNewtonDiagonals& nd = nd_;
  QpIterate& dir = dir_;
  auto head = rhs_.head(n_).array();
  auto tail = rhs_.tail(m_).array();
  if constexpr (kCorrector) {
    const QpIterate& a = *target.aff;
    const double smu = target.smu;
    head = -(r.rd.array() + x.zl.array() - x.zu.array() + corrector_target(smu, -a.d.array(), a.zu) * wu_inv_.array() -
             corrector_target(smu, a.d.array(), a.zl) * wl_inv_.array());
    dir.p.array() = nu + x.y.array() - corrector_target(smu, a.p.array(), a.zp) * p_inv_.array();
    dir.q.array() = nu - x.y.array() - corrector_target(smu, a.q.array(), a.zq) * q_inv_.array();
    dir.s.array() = r.rs.array() + x.zsl.array() - x.zsu.array() +
                    corrector_target(smu, -a.s.array(), a.zsu) * wsu_inv_.array() -
                    corrector_target(smu, a.s.array(), a.zsl) * wsl_inv_.array();
  } else {
    head = -(r.rd.array() + x.zl.array() - x.zu.array());
    dir.p.array() = nu + x.y.array();
    dir.q.array() = nu - x.y.array();
    dir.s.array() = r.rs.array() + x.zsl.array() - x.zsu.array();
  }
  tail = -(r.ry.array() - dir.p.array() * nd.Sp_inv.array() + dir.q.array() * nd.Sq_inv.array() +
           dir.s.array() * nd.Ss_inv.array());
  for (int i : fixed_idx_) rhs_(i) = 0;
  for (int j : free_idx_) rhs_(n_ + j) = 0;
}

namespace {

// One kind of complementarity pair (w, z) in the back substitution: dz = (t - w z - z dw) / w, computed
// as (t - z dw) / w - z by the reciprocal, with the corrector's targets t = smu - dw_aff dz_aff (0 for the
// predictor); *g_p and *g_d get the largest -dw / w and -dz / z. A missing pair has 1 / w = 0, z = 0 and a
// finite 1 / z (and finite dw): dz = 0, and it does not limit.
template <bool kCorrector, class Dw, class DwAff>
void pair_step(const Dw& dw, const DwAff& dw_aff, const Eigen::VectorXd& dz_aff, double smu, const Eigen::VectorXd& z,
               const Eigen::VectorXd& w_inv, const Eigen::VectorXd& z_inv, Eigen::VectorXd& dz, double* g_p,
               double* g_d) {
  if constexpr (kCorrector)
    dz.array() = (corrector_target(smu, dw_aff, dz_aff) - z.array() * dw) * w_inv.array() - z.array();
  else
    dz.array() = -(z.array() * dw) * w_inv.array() - z.array();
  *g_p = std::max(*g_p, (-dw * w_inv.array()).maxCoeff());
  *g_d = std::max(*g_d, (-dz.array() * z_inv.array()).maxCoeff());
}

}  // namespace

void InteriorPointQp::back_substitute(const QpTargets& target, double tau, double* ap, double* ad) {
  if (target.aff) back_substitute_for<true>(target, tau, ap, ad);
  else back_substitute_for<false>(target, tau, ap, ad);
}

// The eliminated components of dir_ from the reduced system's solution rhs_ = [dd; dy], and the largest
// steps along it (*ap, *ad) keeping the primal slacks and the duals at least (1 - tau) of their value:
// tau / max(-dw / w) and tau / max(-dz / z) over every pair, by the reciprocals, without a test.
template <bool kCorrector>
void InteriorPointQp::back_substitute_for(const QpTargets& target, double tau, double* ap, double* ad) {
  const QpIterate& x = x_;
  const QpNewtonDiagonals& nd = nd_;
  QpIterate& dir = dir_;
  const QpIterate& a = kCorrector ? *target.aff : x_;  // the affine direction (unused by the predictor)
  const double smu = target.smu;
  dir.d = rhs_.head(n_);
  dir.y = rhs_.tail(m_);
  for (int i : fixed_idx_) dir.d(i) = 0;
  for (int j : free_idx_) dir.y(j) = 0;
  dir.p.array() = -(dir.y.array() + dir.p.array()) * nd.Sp_inv.array();
  dir.q.array() = (dir.y.array() - dir.q.array()) * nd.Sq_inv.array();
  dir.s.array() = (dir.y.array() - dir.s.array()) * nd.Ss_inv.array();  // 0 on equality rows
  for (int j : free_idx_) dir.p(j) = dir.q(j) = dir.s(j) = 0;
  double g_p = 0, g_d = 0;
  pair_step<kCorrector>(dir.d.array(), a.d.array(), a.zl, smu, x.zl, wl_inv_, z_inv_.zl, dir.zl, &g_p, &g_d);
  pair_step<kCorrector>(-dir.d.array(), -a.d.array(), a.zu, smu, x.zu, wu_inv_, z_inv_.zu, dir.zu, &g_p, &g_d);
  pair_step<kCorrector>(dir.s.array(), a.s.array(), a.zsl, smu, x.zsl, wsl_inv_, z_inv_.zsl, dir.zsl, &g_p, &g_d);
  pair_step<kCorrector>(-dir.s.array(), -a.s.array(), a.zsu, smu, x.zsu, wsu_inv_, z_inv_.zsu, dir.zsu, &g_p, &g_d);
  pair_step<kCorrector>(dir.p.array(), a.p.array(), a.zp, smu, x.zp, p_inv_, z_inv_.zp, dir.zp, &g_p, &g_d);
  pair_step<kCorrector>(dir.q.array(), a.q.array(), a.zq, smu, x.zq, q_inv_, z_inv_.zq, dir.zq, &g_p, &g_d);
  *ap = g_p > tau ? tau / g_p : 1.0;
  *ad = g_d > tau ? tau / g_d : 1.0;
}

// Which pair limits each step length (diagnostics: the kind as QpPair's number, and the index).
void InteriorPointQp::print_step_limits(double tau) const {
  const QpIterate& x = x_;
  const QpIterate& dir = dir_;
  double a_p = 1, a_d = 1;
  int kp = -1, kd = -1, ip = -1, id = -1;
  auto lim = [tau](double& a, double w, double dw, int& kk, int& ii, QpPair k, int i) {
    if (dw < 0 && -tau * w / dw < a) a = -tau * w / dw, kk = static_cast<int>(k), ii = i;
  };
  using P = QpPair;
  for (int i = 0; i < n_; ++i) {
    if (hl_[i]) lim(a_p, wl_(i), dir.d(i), kp, ip, P::kDLower, i), lim(a_d, x.zl(i), dir.zl(i), kd, id, P::kDLower, i);
    if (hu_[i]) lim(a_p, wu_(i), -dir.d(i), kp, ip, P::kDUpper, i), lim(a_d, x.zu(i), dir.zu(i), kd, id, P::kDUpper, i);
  }
  for (int j = 0; j < m_; ++j) {
    if (freerow_[j]) continue;
    lim(a_p, x.p(j), dir.p(j), kp, ip, P::kP, j), lim(a_d, x.zp(j), dir.zp(j), kd, id, P::kP, j);
    lim(a_p, x.q(j), dir.q(j), kp, ip, P::kQ, j), lim(a_d, x.zq(j), dir.zq(j), kd, id, P::kQ, j);
    if (sl_[j]) {
      lim(a_p, wsl_(j), dir.s(j), kp, ip, P::kSLower, j);
      lim(a_d, x.zsl(j), dir.zsl(j), kd, id, P::kSLower, j);
    }
    if (su_[j]) {
      lim(a_p, wsu_(j), -dir.s(j), kp, ip, P::kSUpper, j);
      lim(a_d, x.zsu(j), dir.zsu(j), kd, id, P::kSUpper, j);
    }
  }
  std::printf("        limit p: kind %d idx %d   d: kind %d idx %d\n", kp, ip, kd, id);
}

void InteriorPointQp::take_step(double a) {
  QpIterate& x = x_;
  x.add_scaled(a, dir_);
  // Keep every slack representable: d - d_l computed in floating point must stay positive.
  x.d = x.d.cwiseMax(d_lo_).cwiseMin(d_hi_);
  x.s = x.s.cwiseMax(s_lo_).cwiseMin(s_hi_);
  x.p = x.p.cwiseMax(1e-300);
  x.q = x.q.cwiseMax(1e-300);
}

}  // namespace tb::sqp
