// The interior-point QP's warm starting point, for the QPs of an SQP started from a neighbouring
// solution: the step d = 0 and the multipliers the SQP passes (QpData::y0, z_l0, z_u0), which near a
// solution already say which bounds are active, with every complementarity pair moved just far enough
// from its bound that its product is at least a small mu_w (the shift of warm-started interior points,
// Gondzio 1998; John & Yildirim 2008), instead of the default start's bound multipliers >= 1 and
// slacks of bound_push, whose mean product (about 20 on paper-a2) the iteration must first reduce.
#include <algorithm>
#include <cmath>

#include "backends/sqp/sqp_qp.hpp"

namespace tb::sqp {
namespace {

// A slack t (distance to a bound, may be <= 0) and its multiplier z shifted so that t z >= mu_w: a
// multiplier that marks the bound active (z >= sqrt(mu_w)) keeps its value and the slack becomes
// mu_w / z, an inactive bound keeps its slack and gets z = mu_w / t.
void warm_pair(double mu_w, double& t, double& z) {
  z = std::max(z, 0.0);
  t = std::max(t, mu_w / std::max(z, std::sqrt(mu_w)));
  z = std::max(z, mu_w / t);
}

}  // namespace

void InteriorPointQp::warm_point() {
  const QpData& qp = *qp_;
  const int n = n_, m = m_;
  const double nu = qp.nu;
  const double mu_w = opt_.warm_mu * (1 + qp.sigma * qp.g.lpNorm<Eigen::Infinity>());
  QpIterate& x = x_;
  x.set_zero(n, m);
  for (int i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    double zl = qp.z_l0.size() == n ? qp.z_l0(i) : 0.0, zu = qp.z_u0.size() == n ? qp.z_u0(i) : 0.0;
    double tl = hl_[i] ? -qp.d_l(i) : kInf, tu = hu_[i] ? qp.d_u(i) : kInf;
    if (hl_[i]) warm_pair(mu_w, tl, zl);
    if (hu_[i]) warm_pair(mu_w, tu, zu);
    double d = 0;
    if (hl_[i]) d = std::max(d, qp.d_l(i) + tl);
    if (hu_[i]) d = std::min(d, qp.d_u(i) - tu);
    if (hl_[i] && hu_[i] && !(d > qp.d_l(i) && d < qp.d_u(i))) d = 0.5 * (qp.d_l(i) + qp.d_u(i));
    x.d(i) = d;
    if (hl_[i]) x.zl(i) = std::max(zl, mu_w / (d - qp.d_l(i)));
    if (hu_[i]) x.zu(i) = std::max(zu, mu_w / (qp.d_u(i) - d));
  }
  matvec_a(x.d, r_.Ad);
  for (int j = 0; j < m; ++j) {
    if (freerow_[j]) continue;
    x.y(j) = qp.y0.size() == m ? std::clamp(qp.y0(j), -0.5 * nu, 0.5 * nu) : 0.0;
    x.zp(j) = nu + x.y(j);
    x.zq(j) = nu - x.y(j);
    x.p(j) = mu_w / x.zp(j);
    x.q(j) = mu_w / x.zq(j);
    if (eq_[j]) continue;
    // the row's slack at its linearized value, its multipliers from y = z_su - z_sl
    const double v = qp.c(j) + r_.Ad(j);
    double zsl = std::max(0.0, -x.y(j)), zsu = std::max(0.0, x.y(j));
    double tl = sl_[j] ? v - qp.r_l(j) : kInf, tu = su_[j] ? qp.r_u(j) - v : kInf;
    if (sl_[j]) warm_pair(mu_w, tl, zsl);
    if (su_[j]) warm_pair(mu_w, tu, zsu);
    double s = v;
    if (sl_[j]) s = std::max(s, qp.r_l(j) + tl);
    if (su_[j]) s = std::min(s, qp.r_u(j) - tu);
    if (sl_[j] && su_[j] && !(s > qp.r_l(j) && s < qp.r_u(j))) s = 0.5 * (qp.r_l(j) + qp.r_u(j));
    x.s(j) = s;
    if (sl_[j]) x.zsl(j) = std::max(zsl, mu_w / (s - qp.r_l(j)));
    if (su_[j]) x.zsu(j) = std::max(zsu, mu_w / (qp.r_u(j) - s));
  }
  dir_.resize(n, m);
  aff_.resize(n, m);
  r_.resize(n, m);
  nd_.resize(n, m);
  rhs_.resize(n + m);
}

}  // namespace tb::sqp
