// The interior-point QP's starting points: the default start (d pushed into its bounds, multipliers
// from the SQP's) and Mehrotra's jump start (the full affine step, then back into the interior).
#include <algorithm>
#include <cmath>

#include "backends/sqp/sqp_qp.hpp"

namespace tb::sqp {
namespace {

// v moved at least min(push * max(1, |b|), push * (u - l)) inside each finite bound b.
double push_into(double k, double v, double l, double u, bool has_l, bool has_u) {
  if (has_l && has_u) {
    const double pl = std::min(k * std::max(1.0, std::abs(l)), k * (u - l));
    const double pu = std::min(k * std::max(1.0, std::abs(u)), k * (u - l));
    return std::clamp(v, l + pl, u - pu);
  }
  if (has_l) return std::max(v, l + k * std::max(1.0, std::abs(l)));
  if (has_u) return std::min(v, u - k * std::max(1.0, std::abs(u)));
  return v;
}

}  // namespace

// d pushed into its bounds from 0, y from the SQP's multipliers (within nu / 2, so that both elastic
// multipliers nu -+ y stay positive), bound multipliers at least 1, and the elastic variables centred
// at the bounds' mean complementarity.
void InteriorPointQp::initial_point() {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  const double nu = qp.nu;
  QpIterate& x = x_;
  x.set_zero(n, m);
  for (int i = 0; i < n; ++i)
    if (!fixed_[i]) x.d(i) = push_into(opt_.bound_push, 0.0, qp.d_l(i), qp.d_u(i), hl_[i], hu_[i]);
  for (int j = 0; j < m; ++j)
    if (!freerow_[j] && qp.y0.size() == m) x.y(j) = std::clamp(qp.y0(j), -0.5 * nu, 0.5 * nu);
  matvec_a(x.d, r_.Ad);
  for (int i = 0; i < n; ++i) {
    const double zw = 1.0;
    if (hl_[i]) x.zl(i) = std::max(zw, qp.z_l0.size() == n ? qp.z_l0(i) : 0.0);
    if (hu_[i]) x.zu(i) = std::max(zw, qp.z_u0.size() == n ? qp.z_u0(i) : 0.0);
  }
  double mu0 = 0;
  int npairs0 = 0;
  for (int i = 0; i < n; ++i) {
    if (hl_[i]) mu0 += (x.d(i) - qp.d_l(i)) * x.zl(i), ++npairs0;
    if (hu_[i]) mu0 += (qp.d_u(i) - x.d(i)) * x.zu(i), ++npairs0;
  }
  mu0 = npairs0 > 0 ? mu0 / npairs0 : 1.0;
  for (int j = 0; j < m; ++j) {
    if (freerow_[j]) continue;
    x.zp(j) = nu + x.y(j);
    x.zq(j) = nu - x.y(j);
    x.p(j) = mu0 / x.zp(j);
    x.q(j) = mu0 / x.zq(j);
    if (!eq_[j]) {
      x.s(j) = push_into(opt_.bound_push, qp.c(j) + r_.Ad(j), qp.r_l(j), qp.r_u(j), sl_[j], su_[j]);
      if (sl_[j]) x.zsl(j) = std::max(1.0, -x.y(j));
      if (su_[j]) x.zsu(j) = std::max(1.0, x.y(j));
    }
  }
}

// Starting point after Mehrotra (1992), from the affine direction dir_ at the initial guess: take the
// full step, then move every slack back into the interior and every dual above mu_bar / slack, so that
// the iteration starts near the solution of the bound-free QP and roughly centered, instead of
// creeping from the guess with tiny steps when the Newton step leaves the box.
void InteriorPointQp::jump_start_point() {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  const double nu = qp.nu;
  QpIterate& x = x_;
  const QpIterate& dx = dir_;
  x.d += dx.d;
  x.y += dx.y;
  for (int i = 0; i < n; ++i)
    if (!fixed_[i]) x.d(i) = push_into(opt_.bound_push, x.d(i), qp.d_l(i), qp.d_u(i), hl_[i], hu_[i]);
  double wz = 0;
  int cnt = 0;
  auto acc = [&](double w, double z) {
    wz += w * std::max(z, 0.0);
    ++cnt;
  };
  for (int j = 0; j < m; ++j) {
    if (freerow_[j]) continue;
    x.y(j) = std::clamp(x.y(j), -0.9 * nu, 0.9 * nu);
    if (!eq_[j]) x.s(j) = push_into(opt_.bound_push, x.s(j) + dx.s(j), qp.r_l(j), qp.r_u(j), sl_[j], su_[j]);
  }
  for (int i = 0; i < n; ++i) {
    if (hl_[i]) x.zl(i) += dx.zl(i), acc(x.d(i) - qp.d_l(i), x.zl(i));
    if (hu_[i]) x.zu(i) += dx.zu(i), acc(qp.d_u(i) - x.d(i), x.zu(i));
  }
  for (int j = 0; j < m; ++j) {
    if (freerow_[j] || eq_[j]) continue;
    if (sl_[j]) x.zsl(j) += dx.zsl(j), acc(x.s(j) - qp.r_l(j), x.zsl(j));
    if (su_[j]) x.zsu(j) += dx.zsu(j), acc(qp.r_u(j) - x.s(j), x.zsu(j));
  }
  const double mu_bar = std::max(cnt > 0 ? wz / cnt : 0.0, 1e-8 * (1 + gnorm_));
  for (int i = 0; i < n; ++i) {
    if (hl_[i]) x.zl(i) = std::max(x.zl(i), mu_bar / (x.d(i) - qp.d_l(i)));
    if (hu_[i]) x.zu(i) = std::max(x.zu(i), mu_bar / (qp.d_u(i) - x.d(i)));
  }
  for (int j = 0; j < m; ++j) {
    if (freerow_[j]) continue;
    x.zp(j) = nu + x.y(j);
    x.zq(j) = nu - x.y(j);
    x.p(j) = std::max(x.p(j) + dx.p(j), mu_bar / x.zp(j));
    x.q(j) = std::max(x.q(j) + dx.q(j), mu_bar / x.zq(j));
    if (sl_[j]) x.zsl(j) = std::max(x.zsl(j), mu_bar / (x.s(j) - qp.r_l(j)));
    if (su_[j]) x.zsu(j) = std::max(x.zsu(j), mu_bar / (qp.r_u(j) - x.s(j)));
  }
}

}  // namespace tb::sqp
