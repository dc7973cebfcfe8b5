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

struct WarmValue {
  double x, z_l, z_u;
};

// A value v between its bounds l (where has_l) and u (where has_u) with the multipliers z_l, z_u, each pair
// shifted by warm_pair: the value moved inside by the shifted slacks (the midpoint where the two bounds
// leave no room), the multipliers raised to mu_w over the new slacks.
WarmValue warm_within(double mu_w, double v, double l, double u, bool has_l, bool has_u, double z_l, double z_u) {
  double t_l = has_l ? v - l : kInf, t_u = has_u ? u - v : kInf;
  if (has_l) warm_pair(mu_w, t_l, z_l);
  if (has_u) warm_pair(mu_w, t_u, z_u);
  double x = v;
  if (has_l) x = std::max(x, l + t_l);
  if (has_u) x = std::min(x, u - t_u);
  if (has_l && has_u && !(x > l && x < u)) x = 0.5 * (l + u);
  return {x, has_l ? std::max(z_l, mu_w / (x - l)) : 0.0, has_u ? std::max(z_u, mu_w / (u - x)) : 0.0};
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
    const WarmValue w = warm_within(mu_w, 0.0, qp.d_l(i), qp.d_u(i), hl_[i], hu_[i],
                                    qp.z_l0.size() == n ? qp.z_l0(i) : 0.0, qp.z_u0.size() == n ? qp.z_u0(i) : 0.0);
    x.d(i) = w.x;
    if (hl_[i]) x.zl(i) = w.z_l;
    if (hu_[i]) x.zu(i) = w.z_u;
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
    const WarmValue w = warm_within(mu_w, qp.c(j) + r_.Ad(j), qp.r_l(j), qp.r_u(j), sl_[j], su_[j],
                                    std::max(0.0, -x.y(j)), std::max(0.0, x.y(j)));
    x.s(j) = w.x;
    if (sl_[j]) x.zsl(j) = w.z_l;
    if (su_[j]) x.zsu(j) = w.z_u;
  }
}

}  // namespace tb::sqp
