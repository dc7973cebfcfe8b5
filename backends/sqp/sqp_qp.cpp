#include "backends/sqp/sqp_qp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

namespace tb::sqp {
namespace {
constexpr double kTinySlack = 1e-14;  // relative to max(1, |bound|)
// The predicted active set's solve: at most Ipopt's 10 refinement steps, against a floor of D_j (true
// value 0 on active rows) that the refinement removes in about 2 steps (paper-a2: 1e-11 -> 2 steps to
// 2e-12, where rounding stops it; QpOptions::static_reg = 1e-9 -> 10 steps).
constexpr int kPredictedRefinement = 10;
constexpr double kPredictedReg = 1e-11;
}  // namespace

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
                              KktOrdering ordering, const QpOptions& options) {
  opt_ = options;
  n_ = n;
  m_ = m;
  kkt_.analyze(n, m, h_pattern, a_pattern, var_fixed, row_free, ordering);
  dx_.setZero(n);
  dy_.setZero(m);
  dx_true_.setZero(n);
  dy_true_.setZero(m);
  sol_.setZero(n + m);
  res_.setZero(n + m);
  rhs_copy_.setZero(n + m);
  have_factor_ = false;
}

void InteriorPointQp::matvec_h(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  y.setZero(n_);
  add_symmetric_times(*qp_->h_pattern, qp_->h_values, x, y);
  if (qp_->h_diag.size() == n_) y += qp_->h_diag.cwiseProduct(x);
}

void InteriorPointQp::matvec_a(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  y.setZero(m_);
  add_times(*qp_->a_pattern, qp_->a_values, x, y);
}

void InteriorPointQp::matvec_at(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  y.setZero(n_);
  add_transpose_times(*qp_->a_pattern, qp_->a_values, x, y);
}

// Solves with the regularized factorization and refines against the true diagonals (dx_true_, dy_true_).
bool InteriorPointQp::solve_refined(Eigen::VectorXd& rhs) {
  rhs_copy_ = rhs;
  sol_ = rhs;
  kkt_.solve(sol_);
  const double bnorm = rhs_copy_.lpNorm<Eigen::Infinity>();
  for (int it = 0; it < opt_.refinement_steps; ++it) {
    kkt_.multiply(dx_true_, dy_true_, sol_, res_);
    res_ = rhs_copy_ - res_;
    const double r = res_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(r)) return false;
    if (opt_.print_level > 2) std::printf("          refine %d  |r| %.2e  |b| %.2e  pivot ratio %.2e\n", it, r, bnorm, kkt_.min_pivot_ratio());
    if (r <= opt_.refinement_factor * opt_.tol * (1 + bnorm)) break;
    kkt_.solve(res_);
    sol_ += res_;
  }
  rhs = sol_;
  return sol_.allFinite();
}

QpResult InteriorPointQp::solve(const QpData& qp, double* delta_last, std::chrono::steady_clock::time_point deadline,
                                bool alternate_start) {
  const bool jump_start = opt_.jump_start != alternate_start;
  using Eigen::VectorXd;
  qp_ = &qp;
  const int n = n_, m = m_;
  const double sigma = qp.sigma, nu = qp.nu;
  QpResult res;
  kkt_.set_values(qp.h_values, sigma, qp.a_values);

  classify(qp);
  const std::vector<char>&fixed = fixed_, &hl = hl_, &hu = hu_, &eq = eq_, &freerow = freerow_, &sl = sl_, &su = su_;
  if (opt_.predict_active_set && !alternate_start && qp.delta_floor == 0 && qp.y0.size() == m &&
      solve_predicted(qp, &res)) {
    finish(res, nullptr, nullptr);
    return res;
  }
  have_factor_ = false;

  // ---- initial point ----
  VectorXd d = VectorXd::Zero(n), y = VectorXd::Zero(m);
  VectorXd zl = VectorXd::Zero(n), zu = VectorXd::Zero(n);
  VectorXd s = VectorXd::Zero(m), zsl = VectorXd::Zero(m), zsu = VectorXd::Zero(m);
  VectorXd p = VectorXd::Zero(m), q = VectorXd::Zero(m), zp = VectorXd::Zero(m), zq = VectorXd::Zero(m);
  auto push_into = [&](double v, double l, double u, bool has_l, bool has_u) {
    const double k = opt_.bound_push;
    if (has_l && has_u) {
      const double pl = std::min(k * std::max(1.0, std::abs(l)), k * (u - l));
      const double pu = std::min(k * std::max(1.0, std::abs(u)), k * (u - l));
      return std::clamp(v, l + pl, u - pu);
    }
    if (has_l) return std::max(v, l + k * std::max(1.0, std::abs(l)));
    if (has_u) return std::min(v, u - k * std::max(1.0, std::abs(u)));
    return v;
  };
  for (int i = 0; i < n; ++i)
    if (!fixed[i]) d(i) = push_into(0.0, qp.d_l(i), qp.d_u(i), hl[i], hu[i]);
  for (int j = 0; j < m; ++j)
    if (!freerow[j] && qp.y0.size() == m) y(j) = std::clamp(qp.y0(j), -0.5 * nu, 0.5 * nu);
  VectorXd Ad(m);
  matvec_a(d, Ad);
  for (int i = 0; i < n; ++i) {
    const double zw = 1.0;
    if (hl[i]) zl(i) = std::max(zw, qp.z_l0.size() == n ? qp.z_l0(i) : 0.0);
    if (hu[i]) zu(i) = std::max(zw, qp.z_u0.size() == n ? qp.z_u0(i) : 0.0);
  }
  double mu0 = 0;
  int npairs0 = 0;
  for (int i = 0; i < n; ++i) {
    if (hl[i]) mu0 += (d(i) - qp.d_l(i)) * zl(i), ++npairs0;
    if (hu[i]) mu0 += (qp.d_u(i) - d(i)) * zu(i), ++npairs0;
  }
  mu0 = npairs0 > 0 ? mu0 / npairs0 : 1.0;
  for (int j = 0; j < m; ++j) {
    if (freerow[j]) continue;
    zp(j) = nu + y(j);
    zq(j) = nu - y(j);
    p(j) = mu0 / zp(j);
    q(j) = mu0 / zq(j);
    if (!eq[j]) {
      s(j) = push_into(qp.c(j) + Ad(j), qp.r_l(j), qp.r_u(j), sl[j], su[j]);
      if (sl[j]) zsl(j) = std::max(1.0, -y(j));
      if (su[j]) zsu(j) = std::max(1.0, y(j));
    }
  }

  // ---- workspace ----
  VectorXd Hd(n), Aty(n), rd(n), ry(m), rs(m), rp(m), rq(m);
  VectorXd Sd(n), Ss(m), Sp(m), Sq(m), rhs(n + m);
  VectorXd ddx(n), ddy(m), dds(m), ddp(m), ddq(m), dzl(n), dzu(n), dzsl(m), dzsu(m), dzp(m), dzq(m);
  VectorXd adx(n), ads(m), adp(m), adq(m), azl(n), azu(n), azsl(m), azsu(m), azp(m), azq(m);
  double delta = 0;
  const double gnorm = sigma * qp.g.lpNorm<Eigen::Infinity>();
  const double cnorm = qp.c.lpNorm<Eigen::Infinity>();

  auto residuals = [&]() {
    matvec_h(d, Hd);
    matvec_at(y, Aty);
    matvec_a(d, Ad);
    rd = sigma * (Hd + delta * d + qp.g) + Aty - zl + zu;
    for (int i = 0; i < n; ++i)
      if (fixed[i]) rd(i) = 0;
    for (int j = 0; j < m; ++j) {
      if (freerow[j]) {
        ry(j) = rs(j) = rp(j) = rq(j) = 0;
        continue;
      }
      ry(j) = qp.c(j) + Ad(j) + p(j) - q(j) - (eq[j] ? qp.r_l(j) : s(j));
      rs(j) = eq[j] ? 0.0 : -y(j) - zsl(j) + zsu(j);
      rp(j) = nu + y(j) - zp(j);
      rq(j) = nu - y(j) - zq(j);
    }
  };
  auto complementarity = [&](double* mu_max) {
    double sum = 0, mx = 0;
    int cnt = 0;
    auto add = [&](double v) {
      sum += v;
      mx = std::max(mx, v);
      ++cnt;
    };
    for (int i = 0; i < n; ++i) {
      if (hl[i]) add((d(i) - qp.d_l(i)) * zl(i));
      if (hu[i]) add((qp.d_u(i) - d(i)) * zu(i));
    }
    for (int j = 0; j < m; ++j) {
      if (freerow[j]) continue;
      add(p(j) * zp(j));
      add(q(j) * zq(j));
      if (sl[j]) add((s(j) - qp.r_l(j)) * zsl(j));
      if (su[j]) add((qp.r_u(j) - s(j)) * zsu(j));
    }
    if (mu_max) *mu_max = mx;
    return cnt > 0 ? sum / cnt : 0.0;
  };

  // Direction for targets: tl etc. are given through a functor target(kind, index, w, z) (affine: 0).
  // kind: 0 d-lower, 1 d-upper, 2 s-lower, 3 s-upper, 4 p, 5 q.
  auto direction = [&](auto&& target, bool refine) -> bool {
    // reduced residuals
    for (int i = 0; i < n; ++i) {
      if (fixed[i]) {
        rhs(i) = 0;
        continue;
      }
      double r = rd(i);
      if (hl[i]) {
        const double w = d(i) - qp.d_l(i);
        r += zl(i) - target(0, i, w, zl(i)) / w;
      }
      if (hu[i]) {
        const double w = qp.d_u(i) - d(i);
        r += -zu(i) + target(1, i, w, zu(i)) / w;
      }
      rhs(i) = -r;
    }
    for (int j = 0; j < m; ++j) {
      if (freerow[j]) {
        rhs(n + j) = 0;
        continue;
      }
      const double rph = nu + y(j) - target(4, j, p(j), zp(j)) / p(j);
      const double rqh = nu - y(j) - target(5, j, q(j), zq(j)) / q(j);
      double r = ry(j) - rph / Sp(j) + rqh / Sq(j);
      if (!eq[j]) {
        double rsh = rs(j);
        if (sl[j]) {
          const double w = s(j) - qp.r_l(j);
          rsh += zsl(j) - target(2, j, w, zsl(j)) / w;
        }
        if (su[j]) {
          const double w = qp.r_u(j) - s(j);
          rsh += -zsu(j) + target(3, j, w, zsu(j)) / w;
        }
        r += rsh / Ss(j);
        dds(j) = rsh;  // keep r-hat_s for the back substitution
      }
      ddp(j) = rph;
      ddq(j) = rqh;
      rhs(n + j) = -r;
    }
    if (refine) {
      if (!solve_refined(rhs)) return false;
    } else {
      kkt_.solve(rhs);
      if (!rhs.allFinite()) return false;
    }
    ddx = rhs.head(n);
    ddy = rhs.tail(m);
    for (int i = 0; i < n; ++i) {
      if (fixed[i]) {
        ddx(i) = dzl(i) = dzu(i) = 0;
        continue;
      }
      if (hl[i]) {
        const double w = d(i) - qp.d_l(i);
        dzl(i) = (target(0, i, w, zl(i)) - w * zl(i) - zl(i) * ddx(i)) / w;
      } else {
        dzl(i) = 0;
      }
      if (hu[i]) {
        const double w = qp.d_u(i) - d(i);
        dzu(i) = (target(1, i, w, zu(i)) - w * zu(i) + zu(i) * ddx(i)) / w;
      } else {
        dzu(i) = 0;
      }
    }
    for (int j = 0; j < m; ++j) {
      if (freerow[j]) {
        ddy(j) = dds(j) = ddp(j) = ddq(j) = dzsl(j) = dzsu(j) = dzp(j) = dzq(j) = 0;
        continue;
      }
      const double dp = -(ddy(j) + ddp(j)) / Sp(j);
      const double dq = (ddy(j) - ddq(j)) / Sq(j);
      ddp(j) = dp;
      ddq(j) = dq;
      dzp(j) = (target(4, j, p(j), zp(j)) - p(j) * zp(j) - zp(j) * dp) / p(j);
      dzq(j) = (target(5, j, q(j), zq(j)) - q(j) * zq(j) - zq(j) * dq) / q(j);
      if (!eq[j]) {
        const double ds = (ddy(j) - dds(j)) / Ss(j);
        dds(j) = ds;
        if (sl[j]) {
          const double w = s(j) - qp.r_l(j);
          dzsl(j) = (target(2, j, w, zsl(j)) - w * zsl(j) - zsl(j) * ds) / w;
        } else {
          dzsl(j) = 0;
        }
        if (su[j]) {
          const double w = qp.r_u(j) - s(j);
          dzsu(j) = (target(3, j, w, zsu(j)) - w * zsu(j) + zsu(j) * ds) / w;
        } else {
          dzsu(j) = 0;
        }
      } else {
        dds(j) = dzsl(j) = dzsu(j) = 0;
      }
    }
    return true;
  };
  // Largest step in (0, 1] keeping the primal slacks and the duals at least (1 - tau) of their value.
  auto max_steps = [&](double tau, double* ap, double* ad) {
    double a_p = 1, a_d = 1;
    int kp = -1, kd = -1, ip = -1, id = -1;
    auto lim = [](double& a, double w, double dw, double tau_, int& kk, int& ii, int k, int i) {
      if (dw < 0 && -tau_ * w / dw < a) a = -tau_ * w / dw, kk = k, ii = i;
    };
    for (int i = 0; i < n; ++i) {
      if (hl[i]) lim(a_p, d(i) - qp.d_l(i), ddx(i), tau, kp, ip, 0, i), lim(a_d, zl(i), dzl(i), tau, kd, id, 0, i);
      if (hu[i]) lim(a_p, qp.d_u(i) - d(i), -ddx(i), tau, kp, ip, 1, i), lim(a_d, zu(i), dzu(i), tau, kd, id, 1, i);
    }
    for (int j = 0; j < m; ++j) {
      if (freerow[j]) continue;
      lim(a_p, p(j), ddp(j), tau, kp, ip, 4, j), lim(a_d, zp(j), dzp(j), tau, kd, id, 4, j);
      lim(a_p, q(j), ddq(j), tau, kp, ip, 5, j), lim(a_d, zq(j), dzq(j), tau, kd, id, 5, j);
      if (sl[j]) lim(a_p, s(j) - qp.r_l(j), dds(j), tau, kp, ip, 2, j), lim(a_d, zsl(j), dzsl(j), tau, kd, id, 2, j);
      if (su[j]) lim(a_p, qp.r_u(j) - s(j), -dds(j), tau, kp, ip, 3, j), lim(a_d, zsu(j), dzsu(j), tau, kd, id, 3, j);
    }
    if (opt_.print_level > 1) std::printf("        limit p: kind %d idx %d   d: kind %d idx %d\n", kp, ip, kd, id);
    *ap = a_p;
    *ad = a_d;
  };

  double delta_cur = qp.delta_floor, delta_before = 0;
  bool relaxed = false;
  int it = 0, relax_iter = -1, short_steps = 0, best_it = 0;
  double best_ratio = kInf;
  std::tuple<VectorXd, VectorXd, VectorXd, VectorXd, VectorXd, VectorXd, VectorXd, VectorXd, VectorXd, VectorXd,
             VectorXd, double>
      best;
  for (;; ++it) {
    delta = delta_cur;
    residuals();
    double mu_max = 0;
    const double mu = complementarity(&mu_max);
    const double ynorm = y.lpNorm<Eigen::Infinity>();
    // Stationarity in d and complementarity are held to the scale of the objective gradient alone
    // (the step's multipliers, with +-nu on elastic rows, may be far larger and must not loosen the
    // test); the rows' dual residuals (slacks, elastic variables) to the scale of nu and y.
    const double scale_d = 1 + gnorm;
    const double scale_e = 1 + std::max(nu, ynorm);
    double err_e = 0;
    for (int j = 0; j < m; ++j) err_e = std::max({err_e, std::abs(rs(j)), std::abs(rp(j)), std::abs(rq(j))});
    const double err_d = std::max(rd.lpNorm<Eigen::Infinity>(), err_e * scale_d / scale_e);
    const double err_p = ry.lpNorm<Eigen::Infinity>();
    // ... but never below what rounding leaves of the sums that make up the residuals
    const double floor_d = 1e-13 * std::max({Aty.lpNorm<Eigen::Infinity>(), zl.lpNorm<Eigen::Infinity>(),
                                             zu.lpNorm<Eigen::Infinity>(), sigma * Hd.lpNorm<Eigen::Infinity>()});
    const double floor_p = 1e-13 * (Ad.lpNorm<Eigen::Infinity>() + p.lpNorm<Eigen::Infinity>() +
                                    q.lpNorm<Eigen::Infinity>() + s.lpNorm<Eigen::Infinity>());
    if (!std::isfinite(err_d) || !std::isfinite(err_p) || !std::isfinite(mu)) {
      res.status = QpStatus::kFailed;
      res.message = "non-finite QP iterate";
      break;
    }
    if (opt_.print_level > 0)
      std::printf("   qp %3d  err_d %.2e  err_p %.2e  mu %.2e  mu_max %.2e  delta %.1e  |y| %.2e\n", it, err_d, err_p, mu,
                  mu_max, delta, ynorm);
    // Progress measure: how far the worst test is from passing. Where it stops improving within a
    // factor 1e3 of the tolerance the iterate is at the accuracy the linear algebra attains.
    const double ratio = std::max({err_d / (opt_.tol * scale_d + floor_d), err_p / (opt_.tol * (1 + cnorm) + floor_p),
                                   mu_max / (10 * opt_.tol * scale_d)});
    if (ratio < 0.9 * best_ratio) {
      best_ratio = ratio;
      best_it = it;
      best = {d, y, zl, zu, s, zsl, zsu, p, q, zp, zq, delta};
    }
    // No progress for a while (or out of iterations): the best iterate is the answer when it is
    // within 1e4 of the tolerances (the accuracy the factorization attains at extreme barrier scales).
    const bool stagnated = it - best_it >= 8 || it >= opt_.max_iter;
    if (stagnated && best_ratio <= 1e4 && ratio > 1) {
      std::tie(d, y, zl, zu, s, zsl, zsu, p, q, zp, zq, delta) = best;
      delta_cur = delta;
      res.status = QpStatus::kOptimal;
      res.message = "at the attainable accuracy";
      break;
    }
    if (ratio <= 1) {
      res.status = QpStatus::kOptimal;
      // Converged with a regularized Hessian: the regularization may only have been needed far from
      // the solution (where the bounds' barrier terms are still small). If the Newton matrix has the
      // right inertia without it here, finish without it, so the step is the unregularized SQP step.
      if (delta_cur > qp.delta_floor && !relaxed && qp.delta_floor == 0) {
        relaxed = true;
        relax_iter = it + 1;
        delta_before = delta_cur;
        delta_cur = 0;
        best_ratio = kInf;  // the residuals change with delta
        best_it = it + 1;
        continue;
      }
      break;
    }
    if (it >= opt_.max_iter) {
      res.status = QpStatus::kIterationLimit;
      res.message = "QP iteration limit";
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      res.status = QpStatus::kTimeLimit;
      res.message = "time limit in QP";
      break;
    }

    // ---- Newton matrix, with inertia correction ----
    for (int i = 0; i < n; ++i) {
      double S = 0;
      if (hl[i]) S += zl(i) / (d(i) - qp.d_l(i));
      if (hu[i]) S += zu(i) / (qp.d_u(i) - d(i));
      Sd(i) = S;
    }
    for (int j = 0; j < m; ++j) {
      if (freerow[j]) {
        Sp(j) = Sq(j) = Ss(j) = 1;
        dy_true_(j) = dy_(j) = 1;
        continue;
      }
      Sp(j) = zp(j) / p(j);
      Sq(j) = zq(j) / q(j);
      double D = 1 / Sp(j) + 1 / Sq(j);
      if (!eq[j]) {
        double S = 0;
        if (sl[j]) S += zsl(j) / (s(j) - qp.r_l(j));
        if (su[j]) S += zsu(j) / (qp.r_u(j) - s(j));
        Ss(j) = S;
        D += 1 / S;
      } else {
        Ss(j) = 1;
      }
      dy_true_(j) = D;
      dy_(j) = std::max(D, opt_.static_reg);
    }
    bool factored = false;
    for (int attempt = 0; attempt < 80; ++attempt) {
      dx_true_ = Sd.array() + sigma * delta_cur;
      if (qp.h_diag.size() == n) dx_true_ += sigma * qp.h_diag;
      dx_ = dx_true_;
      Inertia in;
      const bool ok = kkt_.factor(dx_, dy_, &in);
      if (ok && in.positive == n && in.negative == m && in.zero == 0) {
        factored = true;
        break;
      }
      if (it == relax_iter && delta_cur == 0) break;  // the regularization is needed: keep the converged point
      // wrong inertia: raise delta (Ipopt implementation paper, Algorithm IC)
      if (delta_cur == 0 || (delta_cur == qp.delta_floor && attempt == 0)) {
        delta_cur = std::max(qp.delta_floor, *delta_last == 0 ? opt_.delta_first
                                                              : std::max(opt_.delta_min, opt_.kappa_minus * *delta_last));
      } else {
        delta_cur *= *delta_last == 0 ? opt_.kappa_plus_first : opt_.kappa_plus;
      }
      if (delta_cur > opt_.delta_max) break;
    }
    if (!factored && it == relax_iter && delta_cur == 0) {
      delta = delta_cur = delta_before;
      res.status = QpStatus::kOptimal;
      break;
    }
    if (!factored) {
      res.status = QpStatus::kFailed;
      res.message = "KKT matrix could not be regularized";
      break;
    }
    if (delta_cur != delta) {
      *delta_last = delta_cur;
      delta = delta_cur;
      residuals();  // rd depends on delta
    }
    have_factor_ = true;

    // ---- predictor ----
    // The affine direction only sets the step lengths and the centering of the corrector (unless the
    // jump start takes it whole): it is not refined.
    if (!direction([](int, int, double, double) { return 0.0; }, it == 0 && jump_start)) {
      res.status = QpStatus::kFailed;
      res.message = "non-finite Newton step in QP";
      break;
    }
    if (it == 0 && jump_start) {
      // Starting point after Mehrotra (1992): take the full affine step from the initial guess, then
      // move every slack back into the interior and every dual above mu_bar / slack, so that the
      // iteration starts near the solution of the bound-free QP and roughly centered, instead of
      // creeping from the guess with tiny steps when the Newton step leaves the box.
      d += ddx;
      y += ddy;
      for (int i = 0; i < n; ++i)
        if (!fixed[i]) d(i) = push_into(d(i), qp.d_l(i), qp.d_u(i), hl[i], hu[i]);
      double wz = 0;
      int cnt = 0;
      auto acc = [&](double w, double z) {
        wz += w * std::max(z, 0.0);
        ++cnt;
      };
      for (int j = 0; j < m; ++j) {
        if (freerow[j]) continue;
        y(j) = std::clamp(y(j), -0.9 * nu, 0.9 * nu);
        if (!eq[j]) s(j) = push_into(s(j) + dds(j), qp.r_l(j), qp.r_u(j), sl[j], su[j]);
      }
      for (int i = 0; i < n; ++i) {
        if (hl[i]) zl(i) += dzl(i), acc(d(i) - qp.d_l(i), zl(i));
        if (hu[i]) zu(i) += dzu(i), acc(qp.d_u(i) - d(i), zu(i));
      }
      for (int j = 0; j < m; ++j) {
        if (freerow[j] || eq[j]) continue;
        if (sl[j]) zsl(j) += dzsl(j), acc(s(j) - qp.r_l(j), zsl(j));
        if (su[j]) zsu(j) += dzsu(j), acc(qp.r_u(j) - s(j), zsu(j));
      }
      const double mu_bar = std::max(cnt > 0 ? wz / cnt : 0.0, 1e-8 * (1 + gnorm));
      for (int i = 0; i < n; ++i) {
        if (hl[i]) zl(i) = std::max(zl(i), mu_bar / (d(i) - qp.d_l(i)));
        if (hu[i]) zu(i) = std::max(zu(i), mu_bar / (qp.d_u(i) - d(i)));
      }
      for (int j = 0; j < m; ++j) {
        if (freerow[j]) continue;
        zp(j) = nu + y(j);
        zq(j) = nu - y(j);
        p(j) = std::max(p(j) + ddp(j), mu_bar / zp(j));
        q(j) = std::max(q(j) + ddq(j), mu_bar / zq(j));
        if (sl[j]) zsl(j) = std::max(zsl(j), mu_bar / (s(j) - qp.r_l(j)));
        if (su[j]) zsu(j) = std::max(zsu(j), mu_bar / (qp.r_u(j) - s(j)));
      }
      continue;
    }
    double ap, ad;
    max_steps(1.0, &ap, &ad);
    double mu_aff = 0;
    {
      int cnt = 0;
      auto acc = [&](double w, double dw, double z, double dz) {
        mu_aff += (w + ap * dw) * (z + ad * dz);
        ++cnt;
      };
      for (int i = 0; i < n; ++i) {
        if (hl[i]) acc(d(i) - qp.d_l(i), ddx(i), zl(i), dzl(i));
        if (hu[i]) acc(qp.d_u(i) - d(i), -ddx(i), zu(i), dzu(i));
      }
      for (int j = 0; j < m; ++j) {
        if (freerow[j]) continue;
        acc(p(j), ddp(j), zp(j), dzp(j));
        acc(q(j), ddq(j), zq(j), dzq(j));
        if (sl[j]) acc(s(j) - qp.r_l(j), dds(j), zsl(j), dzsl(j));
        if (su[j]) acc(qp.r_u(j) - s(j), -dds(j), zsu(j), dzsu(j));
      }
      mu_aff = cnt > 0 ? mu_aff / cnt : 0;
    }
    const double sig_c = std::pow(std::clamp(mu_aff / std::max(mu, 1e-300), 0.0, 1.0), 3);
    adx = ddx, ads = dds, adp = ddp, adq = ddq;
    azl = dzl, azu = dzu, azsl = dzsl, azsu = dzsu, azp = dzp, azq = dzq;
    // Centering target; kept from falling far below the remaining infeasibility, so that the
    // complementarity does not reach the rounding level while the residuals are still large (the
    // iteration then jams against the bounds).
    const double r_rel = std::max(err_d / scale_d, err_p / (1 + cnorm));
    const double smu = std::max(sig_c * mu, std::min(0.1 * mu, 1e-2 * r_rel * scale_d));
    // ---- corrector (Mehrotra): targets sigma mu - dw_aff dz_aff ----
    auto corr = [&](int kind, int idx, double, double) {
      switch (kind) {
        case 0: return smu - adx(idx) * azl(idx);
        case 1: return smu + adx(idx) * azu(idx);
        case 2: return smu - ads(idx) * azsl(idx);
        case 3: return smu + ads(idx) * azsu(idx);
        case 4: return smu - adp(idx) * azp(idx);
        default: return smu - adq(idx) * azq(idx);
      }
    };
    if (!direction(corr, true)) {
      res.status = QpStatus::kFailed;
      res.message = "non-finite Newton step in QP";
      break;
    }
    const double tau = std::clamp(1 - mu, opt_.tau_min, 1 - 1e-8);
    max_steps(tau, &ap, &ad);
    const double a = std::min(ap, ad);
    short_steps = a < 1e-6 ? short_steps + 1 : 0;
    if (short_steps >= opt_.stall_iter) {
      res.status = QpStatus::kFailed;
      res.message = "interior-point QP stalled (step lengths below 1e-6)";
      break;
    }
    if (opt_.print_level > 0) std::printf("        sigma_c %.2e  alpha_p %.2e  alpha_d %.2e\n", sig_c, ap, ad);
    d += a * ddx;
    y += a * ddy;
    zl += a * dzl;
    zu += a * dzu;
    s += a * dds;
    zsl += a * dzsl;
    zsu += a * dzsu;
    p += a * ddp;
    q += a * ddq;
    zp += a * dzp;
    zq += a * dzq;
    // Keep every slack representable: d - d_l computed in floating point must stay positive.
    for (int i = 0; i < n; ++i) {
      if (hl[i]) d(i) = std::max(d(i), qp.d_l(i) + kTinySlack * std::max(1.0, std::abs(qp.d_l(i))));
      if (hu[i]) d(i) = std::min(d(i), qp.d_u(i) - kTinySlack * std::max(1.0, std::abs(qp.d_u(i))));
    }
    for (int j = 0; j < m; ++j) {
      if (sl[j]) s(j) = std::max(s(j), qp.r_l(j) + kTinySlack * std::max(1.0, std::abs(qp.r_l(j))));
      if (su[j]) s(j) = std::min(s(j), qp.r_u(j) - kTinySlack * std::max(1.0, std::abs(qp.r_u(j))));
      p(j) = std::max(p(j), 1e-300);
      q(j) = std::max(q(j), 1e-300);
    }
  }

  res.iterations = it;
  res.delta = delta;
  res.d = d;
  res.y = y;
  res.z_l = zl;
  res.z_u = zu;
  finish(res, &p, &q);
  return res;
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
    if (p && q) res.elastic(j) = (*p)(j) + (*q)(j);
    emax = std::max(emax, res.elastic(j));
    esum += res.elastic(j);
  }
  res.lin_infeasibility = viol;
  res.max_elastic = emax;
  res.elastic_l1 = esum;
}

// The equality-constrained QP on the active set the initial multipliers predict (Robinson 1974;
// near a solution the SQP's active set settles, and this is one factorization instead of an interior
// point's 10 or more). Accepted only if its point passes the interior point's own optimality test:
// stationarity and rows to tol, every bound and inactive row satisfied, multipliers of the right
// sign and within the elastic weight (so the elastic variables are zero at the QP's solution), and
// the Newton matrix of the right inertia (H itself positive definite on the active constraints' null
// space; no regularization is tried here).
bool InteriorPointQp::solve_predicted(const QpData& qp, QpResult* out) {
  using Eigen::VectorXd;
  const int n = n_, m = m_;
  const double sigma = qp.sigma, nu = qp.nu;
  // predicted active: multipliers above 1e-6 of the largest (the SQP's cut for the Hessian)
  double mult_max = sigma * 1.0;
  if (qp.y0.size() == m) mult_max = std::max(mult_max, qp.y0.lpNorm<Eigen::Infinity>());
  if (qp.z_l0.size() == n) mult_max = std::max(mult_max, qp.z_l0.lpNorm<Eigen::Infinity>());
  if (qp.z_u0.size() == n) mult_max = std::max(mult_max, qp.z_u0.lpNorm<Eigen::Infinity>());
  const double cut = 1e-6 * mult_max;
  std::vector<signed char> var_act(n, 0), row_act(m, 0);  // -1 lower, +1 upper, 0 free
  for (int i = 0; i < n; ++i) {
    const double zl0 = qp.z_l0.size() == n ? qp.z_l0(i) : 0.0, zu0 = qp.z_u0.size() == n ? qp.z_u0(i) : 0.0;
    if (hl_[i] && zl0 > cut && zl0 >= zu0) var_act[i] = -1;
    else if (hu_[i] && zu0 > cut) var_act[i] = 1;
  }
  for (int j = 0; j < m; ++j) {
    if (sl_[j] && qp.y0(j) < -cut) row_act[j] = -1;
    else if (su_[j] && qp.y0(j) > cut) row_act[j] = 1;
  }
  double hmax = 0;
  for (int k = 0; k < qp.h_pattern->nnz(); ++k) hmax = std::max(hmax, std::abs(qp.h_values[k]));
  if (qp.h_diag.size() == n) hmax = std::max(hmax, qp.h_diag.lpNorm<Eigen::Infinity>());
  // An active bound fixes d_i by a diagonal far above the Hessian's; an inactive row gets D_j so large
  // that its multiplier is zero to rounding.
  const double k_fix = 1e8 * std::max(1.0, sigma * hmax);
  constexpr double k_free = 1e20;

  VectorXd rhs(n + m), target(n);
  auto set_diagonals = [&](double delta) {
    for (int i = 0; i < n; ++i) {
      dx_true_(i) = (var_act[i] != 0 ? k_fix : 0.0) + sigma * delta;
      if (qp.h_diag.size() == n) dx_true_(i) += sigma * qp.h_diag(i);
    }
    for (int j = 0; j < m; ++j) dy_true_(j) = freerow_[j] ? 1.0 : (eq_[j] || row_act[j] != 0 ? 0.0 : k_free);
    dx_ = dx_true_;
    dy_ = dy_true_.cwiseMax(kPredictedReg);
  };
  // Unregularized only: where H needs delta on the active set's null space, the interior point's
  // inertia correction chooses it (a stale delta_last here gave steps ~ g / delta: paper-a2-torque70 then
  // crawled through 150 predicted steps of f -= 10).
  const double delta = 0;
  set_diagonals(delta);
  Inertia in;
  if (!kkt_.factor(dx_, dy_, &in) || in.positive != n || in.negative != m || in.zero != 0) return false;
  have_factor_ = true;
  // d = t + e with t the active bounds' values: the system is solved for e (zero on the active bounds),
  // so that no right-hand side carries k_fix and the refinement works at the scale of the problem.
  for (int i = 0; i < n; ++i) target(i) = var_act[i] < 0 ? qp.d_l(i) : var_act[i] > 0 ? qp.d_u(i) : 0.0;
  VectorXd Ht(n), At(m);
  matvec_h(target, Ht);
  matvec_a(target, At);
  for (int i = 0; i < n; ++i) {
    double h = Ht(i) + delta * target(i);
    if (qp.h_diag.size() == n) h += qp.h_diag(i) * target(i);
    rhs(i) = fixed_[i] || var_act[i] != 0 ? 0.0 : -sigma * (qp.g(i) + h);
  }
  for (int j = 0; j < m; ++j) {
    double t = 0;
    if (eq_[j] || row_act[j] < 0) t = qp.r_l(j) - qp.c(j) - At(j);
    else if (row_act[j] > 0) t = qp.r_u(j) - qp.c(j) - At(j);
    rhs(n + j) = freerow_[j] ? 0.0 : t;
  }
  // Iterative refinement against the system with e_i = 0 on the active bounds exactly (the factorized
  // matrix leaves e_i = -z_i / k_fix there, which moves the other variables by H_ji e_i): each
  // residual is taken with e zeroed on the active bounds and has no equation there. It also removes
  // the static regularization of the active rows' D_j (whose true value is 0).
  VectorXd x = rhs, r(n + m), Kx(n + m);
  kkt_.solve(x);
  // a bound the prediction left inactive and the unrefined step crosses by far: the set is wrong
  for (int i = 0; i < n; ++i) {
    if (var_act[i] != 0 || fixed_[i]) continue;
    if (hl_[i] && x(i) < qp.d_l(i) - 1e-3 * std::max(1.0, std::abs(qp.d_l(i)))) return false;
    if (hu_[i] && x(i) > qp.d_u(i) + 1e-3 * std::max(1.0, std::abs(qp.d_u(i)))) return false;
  }
  const double bnorm = rhs.lpNorm<Eigen::Infinity>();
  double r_last = kInf;
  for (int it = 0;; ++it) {
    for (int i = 0; i < n; ++i)
      if (var_act[i] != 0 || fixed_[i]) x(i) = 0;
    kkt_.multiply(dx_true_, dy_true_, x, Kx);
    r = rhs - Kx;
    for (int i = 0; i < n; ++i)
      if (var_act[i] != 0 || fixed_[i]) r(i) = 0;
    const double rn = r.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(rn)) return false;
    if (rn <= 1e-14 * (1 + bnorm) || rn > 0.5 * r_last || it >= kPredictedRefinement) break;  // done or stalled
    r_last = rn;
    kkt_.solve(r);
    x += r;
  }
  VectorXd d = x.head(n), y = x.tail(m);
  for (int i = 0; i < n; ++i)
    if (fixed_[i]) d(i) = 0;
    else if (var_act[i] != 0) d(i) = target(i);
    else d(i) += target(i);
  for (int j = 0; j < m; ++j)
    if (freerow_[j] || (!eq_[j] && row_act[j] == 0)) y(j) = 0;

  // the interior point's optimality test (see solve()), with the bound multipliers from stationarity
  VectorXd Hd(n), Aty(n), Ad(m), zl = VectorXd::Zero(n), zu = VectorXd::Zero(n);
  matvec_h(d, Hd);
  matvec_at(y, Aty);
  matvec_a(d, Ad);
  VectorXd rd = sigma * (Hd + delta * d + qp.g) + Aty;
  if (qp.h_diag.size() == n) rd += sigma * qp.h_diag.cwiseProduct(d);
  const double gnorm = sigma * qp.g.lpNorm<Eigen::Infinity>(), cnorm = qp.c.lpNorm<Eigen::Infinity>();
  const double scale_d = 1 + gnorm;
  double err_d = 0, err_p = 0;
  for (int i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    if (var_act[i] < 0) zl(i) = std::max(0.0, rd(i));
    if (var_act[i] > 0) zu(i) = std::max(0.0, -rd(i));
    err_d = std::max(err_d, std::abs(rd(i) - zl(i) + zu(i)));
    // an inactive bound must hold (to rounding): the active set was predicted wrong otherwise
    const double slack_tol = kTinySlack * 1e2;
    if (hl_[i] && var_act[i] == 0 && d(i) < qp.d_l(i) - slack_tol * std::max(1.0, std::abs(qp.d_l(i)))) return false;
    if (hu_[i] && var_act[i] == 0 && d(i) > qp.d_u(i) + slack_tol * std::max(1.0, std::abs(qp.d_u(i)))) return false;
    if (hl_[i]) d(i) = std::max(d(i), qp.d_l(i));
    if (hu_[i]) d(i) = std::min(d(i), qp.d_u(i));
  }
  for (int j = 0; j < m; ++j) {
    if (freerow_[j]) continue;
    const double t = qp.c(j) + Ad(j);
    err_p = std::max({err_p, qp.r_l(j) - t, t - qp.r_u(j)});
    if (eq_[j] || row_act[j] != 0) {
      err_p = std::max(err_p, std::abs(t - (row_act[j] > 0 ? qp.r_u(j) : qp.r_l(j))));
      // sign and size of the multiplier: y_j = z_su - z_sl, |y_j| <= nu leaves the elastic variables at zero
      const double wrong = row_act[j] < 0 ? y(j) : row_act[j] > 0 ? -y(j) : 0.0;
      if (wrong > opt_.tol * scale_d || std::abs(y(j)) >= nu) return false;
    }
  }
  const double floor_d = 1e-13 * std::max({Aty.lpNorm<Eigen::Infinity>(), zl.lpNorm<Eigen::Infinity>(),
                                           zu.lpNorm<Eigen::Infinity>(), sigma * Hd.lpNorm<Eigen::Infinity>()});
  const double floor_p = 1e-13 * Ad.lpNorm<Eigen::Infinity>();
  if (!(err_d <= opt_.tol * scale_d + floor_d) || !(err_p <= opt_.tol * (1 + cnorm) + floor_p)) return false;

  QpResult& res = *out;
  res.status = QpStatus::kOptimal;
  res.message = "predicted active set";
  res.predicted = true;
  res.iterations = 1;  // one Newton step (factorization) of the QP
  res.delta = delta;
  res.d = d;
  res.y = y;
  res.z_l = zl;
  res.z_u = zu;
  return true;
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
