// The equality-constrained QP on the active set the initial multipliers predict (Robinson 1974;
// near a solution the SQP's active set settles, and this is one factorization instead of an interior
// point's 10 or more). Accepted only if its point passes the interior point's own optimality test:
// stationarity and rows to tol, every bound and inactive row satisfied, multipliers of the right
// sign and within the elastic weight (so the elastic variables are zero at the QP's solution), and
// the Newton matrix of the right inertia (H itself positive definite on the active constraints' null
// space; no regularization is tried here).
#include <algorithm>
#include <cmath>

#include "backends/sqp/sqp_qp.hpp"

namespace tb::sqp {
namespace {

// At most Ipopt's 10 refinement steps, against a floor of D_j (true value 0 on active rows) that the
// refinement removes in about 2 steps (docs/decisions.md).
constexpr int kPredictedRefinement = 10;
constexpr double kPredictedReg = 1e-11;
// Unregularized only: where H needs delta on the active set's null space, the interior point's
// inertia correction chooses it (a stale delta gives steps ~ g / delta; docs/decisions.md).
constexpr double kPredictedDelta = 0;
// Face repairs (warm QPs) stop once a repair asks for more changes than the one before and more than this:
// on the aggressive scenarios such repairs grow to hundreds of changes and never reach the face, while the
// ones that do (paper-a2, c1-s1, c1-s2, c2-s2) stay at 1-17 changes a round (docs/decisions.md).
constexpr std::size_t kRepairGrowthFloor = 20;

}  // namespace

bool InteriorPointQp::solve_predicted(QpResult* out) {
  QpPredictedFace f;
  predict_active_set(f);
  const int repairs = warm_ ? opt_.warm_face_repairs : 0;
  std::size_t changes_before = 0;
  for (int round = 0;; ++round) {
    f.clear_repairs();
    if (!factor_predicted(f)) return false;
    have_factor_ = true;
    predicted_rhs(f);
    if (refine_predicted(f) && accept_predicted(f, out)) {
      out->iterations = round + 1;  // one factorization per face tried
      return true;
    }
    if (round >= repairs) return false;
    // a repair that asks for more changes than the one before, and many, is moving away from the face
    const std::size_t changes = f.var_add.size() + f.row_add.size() + f.var_drop.size() + f.row_drop.size();
    if (round > 0 && changes > changes_before && changes > kRepairGrowthFloor) return false;
    changes_before = changes;
    if (!repair_face(f)) return false;
  }
}

// A primal-dual active-set correction of a rejected face: crossed bounds and rows become active on the
// side they cross, active ones with a multiplier of the wrong sign inactive. false where the failure
// is one no face change addresses, or nothing is to change.
bool InteriorPointQp::repair_face(QpPredictedFace& f) const {
  if (f.other) return false;
  for (const auto& [i, side] : f.var_add) f.var_act[i] = side;
  for (const auto& [j, side] : f.row_add) f.row_act[j] = side;
  for (const int i : f.var_drop) f.var_act[i] = 0;
  for (const int j : f.row_drop) f.row_act[j] = 0;
  return !(f.var_add.empty() && f.row_add.empty() && f.var_drop.empty() && f.row_drop.empty());
}

// Predicted active: multipliers above 1e-6 of the largest (the SQP's cut for the Hessian).
void InteriorPointQp::predict_active_set(QpPredictedFace& f) const {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  double mult_max = qp.sigma * 1.0;
  if (qp.y0.size() == m) mult_max = std::max(mult_max, qp.y0.lpNorm<Eigen::Infinity>());
  if (qp.z_l0.size() == n) mult_max = std::max(mult_max, qp.z_l0.lpNorm<Eigen::Infinity>());
  if (qp.z_u0.size() == n) mult_max = std::max(mult_max, qp.z_u0.lpNorm<Eigen::Infinity>());
  const double cut = 1e-6 * mult_max;
  f.var_act.assign(n, 0);
  f.row_act.assign(m, 0);
  for (int i = 0; i < n; ++i) {
    const double zl0 = qp.z_l0.size() == n ? qp.z_l0(i) : 0.0, zu0 = qp.z_u0.size() == n ? qp.z_u0(i) : 0.0;
    if (hl_[i] && zl0 > cut && zl0 >= zu0) f.var_act[i] = -1;
    else if (hu_[i] && zu0 > cut) f.var_act[i] = 1;
  }
  for (int j = 0; j < m; ++j) {
    if (sl_[j] && qp.y0(j) < -cut) f.row_act[j] = -1;
    else if (su_[j] && qp.y0(j) > cut) f.row_act[j] = 1;
  }
}

// Factors the face's Newton matrix; false unless its inertia is (n, m, 0).
bool InteriorPointQp::factor_predicted(const QpPredictedFace& f) {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  const double sigma = qp.sigma;
  double hmax = 0;
  for (int k = 0; k < qp.h_pattern->nnz(); ++k) hmax = std::max(hmax, std::abs(qp.h_values[k]));
  if (qp.h_diag.size() == n) hmax = std::max(hmax, qp.h_diag.lpNorm<Eigen::Infinity>());
  // An active bound fixes d_i by a diagonal far above the Hessian's; an inactive row gets D_j so large
  // that its multiplier is zero to rounding.
  const double k_fix = 1e8 * std::max(1.0, sigma * hmax);
  constexpr double k_free = 1e20;
  for (int i = 0; i < n; ++i) {
    dx_true_(i) = (f.var_act[i] != 0 ? k_fix : 0.0) + sigma * kPredictedDelta;
    if (qp.h_diag.size() == n) dx_true_(i) += sigma * qp.h_diag(i);
  }
  for (int j = 0; j < m; ++j) dy_true_(j) = freerow_[j] ? 1.0 : (eq_[j] || f.row_act[j] != 0 ? 0.0 : k_free);
  dx_ = dx_true_;
  dy_ = dy_true_.cwiseMax(kPredictedReg);
  Inertia in;
  return lin().factor(dx_, dy_, &in) && in.positive == n && in.negative == m && in.zero == 0;
}

// d = t + e with t the active bounds' values: the system is solved for e (zero on the active bounds),
// so that no right-hand side carries k_fix and the refinement works at the scale of the problem.
void InteriorPointQp::predicted_rhs(QpPredictedFace& f) const {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  const double sigma = qp.sigma;
  f.target.resize(n);
  f.rhs.resize(n + m);
  for (int i = 0; i < n; ++i) f.target(i) = f.var_act[i] < 0 ? qp.d_l(i) : f.var_act[i] > 0 ? qp.d_u(i) : 0.0;
  Eigen::VectorXd Ht(n), At(m);
  matvec_h(f.target, Ht);
  matvec_a(f.target, At);
  for (int i = 0; i < n; ++i) {
    double h = Ht(i) + kPredictedDelta * f.target(i);
    if (qp.h_diag.size() == n) h += qp.h_diag(i) * f.target(i);
    f.rhs(i) = fixed_[i] || f.var_act[i] != 0 ? 0.0 : -sigma * (qp.g(i) + h);
  }
  for (int j = 0; j < m; ++j) {
    double t = 0;
    if (eq_[j] || f.row_act[j] < 0) t = qp.r_l(j) - qp.c(j) - At(j);
    else if (f.row_act[j] > 0) t = qp.r_u(j) - qp.c(j) - At(j);
    f.rhs(n + j) = freerow_[j] ? 0.0 : t;
  }
}

// Solves for e with iterative refinement against the system with e_i = 0 on the active bounds exactly
// (the factorized matrix leaves e_i = -z_i / k_fix there, which moves the other variables by H_ji e_i):
// each residual is taken with e zeroed on the active bounds and has no equation there. It also removes
// the static regularization of the active rows' D_j (whose true value is 0). Sets f.d and f.y; false
// where the face is seen to be wrong or the solution is not finite.
bool InteriorPointQp::refine_predicted(QpPredictedFace& f) {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  auto on_face = [&](int i) { return f.var_act[i] != 0 || fixed_[i]; };
  Eigen::VectorXd& x = f.x;
  Eigen::VectorXd r(n + m), Kx(n + m);
  x = f.rhs;
  lin().solve(x);
  // a bound the prediction left inactive and the unrefined step crosses by far: the set is wrong
  for (int i = 0; i < n; ++i) {
    if (on_face(i)) continue;
    if (hl_[i] && x(i) < qp.d_l(i) - 1e-3 * std::max(1.0, std::abs(qp.d_l(i)))) f.var_add.emplace_back(i, -1);
    else if (hu_[i] && x(i) > qp.d_u(i) + 1e-3 * std::max(1.0, std::abs(qp.d_u(i)))) f.var_add.emplace_back(i, 1);
  }
  if (!f.var_add.empty()) return false;
  const double bnorm = f.rhs.lpNorm<Eigen::Infinity>();
  double r_last = kInf;
  for (int it = 0;; ++it) {
    for (int i = 0; i < n; ++i)
      if (on_face(i)) x(i) = 0;
    lin().multiply(dx_true_, dy_true_, x, Kx);
    r = f.rhs - Kx;
    for (int i = 0; i < n; ++i)
      if (on_face(i)) r(i) = 0;
    const double rn = r.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(rn)) return f.other = true, false;
    if (rn <= 1e-14 * (1 + bnorm) || rn > 0.5 * r_last || it >= kPredictedRefinement) break;  // done or stalled
    r_last = rn;
    lin().solve(r);
    x += r;
  }
  f.d = x.head(n);
  f.y = x.tail(m);
  for (int i = 0; i < n; ++i)
    if (fixed_[i]) f.d(i) = 0;
    else if (f.var_act[i] != 0) f.d(i) = f.target(i);
    else f.d(i) += f.target(i);
  for (int j = 0; j < m; ++j)
    if (freerow_[j] || (!eq_[j] && f.row_act[j] == 0)) f.y(j) = 0;
  return true;
}

// The interior point's optimality test (see measure()) at the face's point, with the bound
// multipliers from stationarity; fills *out when it passes.
bool InteriorPointQp::accept_predicted(QpPredictedFace& f, QpResult* out) const {
  using Eigen::VectorXd;
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  const double sigma = qp.sigma, nu = qp.nu;
  VectorXd &d = f.d, &y = f.y;
  VectorXd Hd(n), Aty(n), Ad(m), zl = VectorXd::Zero(n), zu = VectorXd::Zero(n);
  matvec_h(d, Hd);
  matvec_at(y, Aty);
  matvec_a(d, Ad);
  VectorXd rd = sigma * (Hd + kPredictedDelta * d + qp.g) + Aty;
  if (qp.h_diag.size() == n) rd += sigma * qp.h_diag.cwiseProduct(d);
  const double gnorm = sigma * qp.g.lpNorm<Eigen::Infinity>(), cnorm = qp.c.lpNorm<Eigen::Infinity>();
  const double scale_d = 1 + gnorm;
  double err_d = 0, err_p = 0;
  for (int i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    if (f.var_act[i] < 0) zl(i) = std::max(0.0, rd(i));
    if (f.var_act[i] > 0) zu(i) = std::max(0.0, -rd(i));
    err_d = std::max(err_d, std::abs(rd(i) - zl(i) + zu(i)));
    // an inactive bound must hold (to rounding): the active set was predicted wrong otherwise
    const double slack_tol = kTinySlack * 1e2;
    if (hl_[i] && f.var_act[i] == 0 && d(i) < qp.d_l(i) - slack_tol * std::max(1.0, std::abs(qp.d_l(i))))
      f.var_add.emplace_back(i, -1);
    else if (hu_[i] && f.var_act[i] == 0 && d(i) > qp.d_u(i) + slack_tol * std::max(1.0, std::abs(qp.d_u(i))))
      f.var_add.emplace_back(i, 1);
    // an active bound whose multiplier from stationarity has the wrong sign (beyond the tolerance)
    if (f.var_act[i] < 0 && rd(i) < -opt_.tol * scale_d) f.var_drop.push_back(i);
    if (f.var_act[i] > 0 && rd(i) > opt_.tol * scale_d) f.var_drop.push_back(i);
    if (hl_[i]) d(i) = std::max(d(i), qp.d_l(i));
    if (hu_[i]) d(i) = std::min(d(i), qp.d_u(i));
  }
  for (int j = 0; j < m; ++j) {
    if (freerow_[j]) continue;
    const double t = qp.c(j) + Ad(j);
    err_p = std::max({err_p, qp.r_l(j) - t, t - qp.r_u(j)});
    if (eq_[j] || f.row_act[j] != 0) {
      err_p = std::max(err_p, std::abs(t - (f.row_act[j] > 0 ? qp.r_u(j) : qp.r_l(j))));
      // sign and size of the multiplier: y_j = z_su - z_sl, |y_j| <= nu leaves the elastic variables at zero
      const double wrong = f.row_act[j] < 0 ? y(j) : f.row_act[j] > 0 ? -y(j) : 0.0;
      if (wrong > opt_.tol * scale_d) f.row_drop.push_back(j);
      if (std::abs(y(j)) >= nu) f.other = true;
    } else if (t < qp.r_l(j) - opt_.tol * (1 + cnorm)) {
      f.row_add.emplace_back(j, -1);
    } else if (t > qp.r_u(j) + opt_.tol * (1 + cnorm)) {
      f.row_add.emplace_back(j, 1);
    }
  }
  if (!f.var_add.empty() || !f.row_drop.empty() || f.other) return false;
  const double floor_d = 1e-13 * std::max({Aty.lpNorm<Eigen::Infinity>(), zl.lpNorm<Eigen::Infinity>(),
                                           zu.lpNorm<Eigen::Infinity>(), sigma * Hd.lpNorm<Eigen::Infinity>()});
  const double floor_p = 1e-13 * Ad.lpNorm<Eigen::Infinity>();
  if (!(err_d <= opt_.tol * scale_d + floor_d) || !(err_p <= opt_.tol * (1 + cnorm) + floor_p)) {
    // inactive rows crossed or wrong-signed bound multipliers are repairs; any other excess is not
    if (f.row_add.empty() && f.var_drop.empty()) f.other = true;
    return false;
  }

  QpResult& res = *out;
  res.status = QpStatus::kOptimal;
  res.message = "predicted active set";
  res.predicted = true;
  res.iterations = 1;  // one Newton step (factorization) of the QP
  res.delta = kPredictedDelta;
  res.d = d;
  res.y = y;
  res.z_l = zl;
  res.z_u = zu;
  return true;
}

}  // namespace tb::sqp
