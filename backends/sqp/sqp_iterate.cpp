// Iteration data of the sqp backend: problem, scaling, evaluations and the KKT measure.
#include "backends/sqp/sqp_iterate.hpp"

#include <algorithm>
#include <cmath>

#include "backends/nlp/nlp_scaling.hpp"

namespace tb::sqp {

using Eigen::VectorXd;

std::string SqpIterate::read_problem() {
  n = nlp.num_variables();
  m = nlp.num_constraints();
  if (n <= 0 || m < 0) return "sqp: the NLP has no variables";
  wl.resize(n), wu.resize(n), gl.resize(m), gu.resize(m);
  nlp.bounds(wl, wu, gl, gu);
  for (int i = 0; i < n; ++i)
    if (!(wl(i) <= wu(i))) return "sqp: variable " + std::to_string(i) + " has w_l > w_u";
  for (int j = 0; j < m; ++j)
    if (!(gl(j) <= gu(j))) return "sqp: constraint " + std::to_string(j) + " has g_l > g_u";
  fixed.assign(n, 0);
  free_row.assign(m, 0);
  for (int i = 0; i < n; ++i) {
    fixed[i] = wl(i) == wu(i);
    if (!fixed[i]) nz_bounds += std::isfinite(wl(i)) + std::isfinite(wu(i));
  }
  for (int j = 0; j < m; ++j) {
    free_row[j] = !std::isfinite(gl(j)) && !std::isfinite(gu(j));
    if (!free_row[j] && gl(j) != gu(j)) nv_bounds += std::isfinite(gl(j)) + std::isfinite(gu(j));
  }
  return {};
}

void SqpIterate::start(const SolverOptions& so) {
  w.resize(n);
  if (so.w0.size() > 0) {
    if (so.w0.size() != n) throw InputError("options.w0 has the wrong size");
    w = so.w0;
  } else {
    nlp.initial_point(w);
  }
  clip(w);
  lambda = VectorXd::Zero(m);
  zl = VectorXd::Zero(n);
  zu = VectorXd::Zero(n);
  if (so.lambda0.size() > 0) {
    if (so.lambda0.size() != m) throw InputError("options.lambda0 has the wrong size");
    lambda = so.lambda0;
  }
  if (so.z_l0.size() > 0) {
    if (so.z_l0.size() != n) throw InputError("options.z_l0 has the wrong size");
    zl = so.z_l0.cwiseMax(0.0);
  }
  if (so.z_u0.size() > 0) {
    if (so.z_u0.size() != n) throw InputError("options.z_u0 has the wrong size");
    zu = so.z_u0.cwiseMax(0.0);
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(wl(i))) zl(i) = 0;
    if (!std::isfinite(wu(i))) zu(i) = 0;
  }
}

void SqpIterate::evaluate_start(double max_gradient) {
  g.resize(n);
  c.resize(m);
  jv.resize(nlp.jacobian_sparsity().nnz());
  sc = VectorXd::Ones(m);
  f = eval_f(w);
  eval_c(w, c);
  eval_first(w);
  compute_scaling(max_gradient);
}

void SqpIterate::compute_scaling(double max_gradient) {
  // Ipopt's gradient-based scaling (nlp_scaling_method = gradient-based, max gradient 100).
  const Sparsity& p = nlp.jacobian_sparsity();
  const NlpScaling scaling = gradient_based_scaling(g, jv, p, m, fixed, max_gradient);
  sf = scaling.s_f;
  sc = scaling.s_c;
  // the values at hand (unscaled so far) and the bounds and warm-start multipliers
  f *= sf;
  g *= sf;
  c.array() *= sc.array();
  gl.array() *= sc.array();
  gu.array() *= sc.array();
  for (int k = 0; k < p.nnz(); ++k) jv(k) *= sc(p.rows[k]);
  lambda.array() *= sf / sc.array();
  zl *= sf;
  zu *= sf;
}

double SqpIterate::eval_f(const VectorXd& x) {
  const double fx = nlp.objective(x);
  if (!std::isfinite(fx)) throw EvalError("objective is not finite");
  return sf * fx;
}

void SqpIterate::eval_c(const VectorXd& x, VectorXd& cx) {
  nlp.constraints(x, cx);
  if (!cx.allFinite()) throw EvalError("constraint values are not finite");
  cx.array() *= sc.array();
}

void SqpIterate::eval_first(const VectorXd& x) {
  nlp.gradient(x, g);
  if (!g.allFinite()) throw EvalError("objective gradient is not finite");
  g *= sf;
  nlp.jacobian_values(x, jv);
  if (!jv.allFinite()) throw EvalError("constraint Jacobian is not finite");
  const Sparsity& p = nlp.jacobian_sparsity();
  for (int k = 0; k < p.nnz(); ++k) jv(k) *= sc(p.rows[k]);
}

double SqpIterate::violation(const VectorXd& cx) const {
  double h = 0;
  for (int j = 0; j < m; ++j) {
    if (cx(j) < gl(j)) h += gl(j) - cx(j);
    if (cx(j) > gu(j)) h += cx(j) - gu(j);
  }
  return h;
}

double SqpIterate::unscaled_max_violation(const VectorXd& cx) const {
  double h = 0;
  for (int j = 0; j < m; ++j) h = std::max({h, (gl(j) - cx(j)) / sc(j), (cx(j) - gu(j)) / sc(j)});
  return h;
}

void SqpIterate::jt_times(const VectorXd& v, VectorXd& out) const {
  out.setZero(n);
  add_transpose_times(nlp.jacobian_sparsity(), jv.data(), v, out);
}

void SqpIterate::j_times(const VectorXd& v, VectorXd& out) const {
  out.setZero(m);
  add_times(nlp.jacobian_sparsity(), jv.data(), v, out);
}

void SqpIterate::clip(VectorXd& x) const {
  for (int i = 0; i < n; ++i) x(i) = std::clamp(x(i), wl(i), wu(i));
}

InfeasibilityError SqpIterate::measure_infeasibility(const VectorXd& y, const VectorXd& z_l, const VectorXd& z_u,
                                                    double row_tol, VectorXd& y_hat) const {
  InfeasibilityError e;
  y_hat.resize(m);
  for (int j = 0; j < m; ++j) {
    if (c(j) > gu(j) + row_tol) {
      y_hat(j) = 1;
    } else if (c(j) < gl(j) - row_tol) {
      y_hat(j) = -1;
    } else {
      y_hat(j) = std::clamp(y(j), -1.0, 1.0);
      if (gl(j) == gu(j)) continue;
      // a multiplier belongs to the bound its sign names; on a row without that bound it must vanish
      const double b = y_hat(j) > 0 ? gu(j) : gl(j);
      const double slack = std::isfinite(b) ? std::max(0.0, std::abs(b - c(j)) - row_tol) : 1.0;
      e.complementarity = std::max(e.complementarity, std::abs(y_hat(j)) * slack);
    }
  }
  VectorXd jty(n);
  jt_times(y_hat, jty);
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) continue;
    e.stationarity = std::max(e.stationarity, std::abs(jty(i) - z_l(i) + z_u(i)));
    e.subgradient = std::max(e.subgradient, std::abs(jty(i)));
    if (std::isfinite(wl(i))) e.complementarity = std::max(e.complementarity, z_l(i) * (w(i) - wl(i)));
    if (std::isfinite(wu(i))) e.complementarity = std::max(e.complementarity, z_u(i) * (wu(i) - w(i)));
  }
  return e;
}

KktError SqpIterate::measure(double s_max) const {
  KktError e;
  VectorXd r(n);
  jt_times(lambda, r);
  r += g - zl + zu;
  double asum_y = 0, asum_z = 0, asum_v = 0;
  double dual = 0, compl_ = 0, primal_scaled = 0;
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) continue;
    dual = std::max(dual, std::abs(r(i)));
    if (std::isfinite(wl(i))) compl_ = std::max(compl_, zl(i) * (w(i) - wl(i))), asum_z += std::abs(zl(i));
    if (std::isfinite(wu(i))) compl_ = std::max(compl_, zu(i) * (wu(i) - w(i))), asum_z += std::abs(zu(i));
  }
  for (int j = 0; j < m; ++j) {
    const double v = std::max({0.0, gl(j) - c(j), c(j) - gu(j)});
    e.primal = std::max(e.primal, v / sc(j));
    primal_scaled = std::max(primal_scaled, v);
    const double lam = lambda(j);
    asum_y += std::abs(lam);
    if (gl(j) == gu(j) || free_row[j]) continue;
    // inequality row: the multiplier's sign says which bound it belongs to
    asum_v += std::abs(lam);
    double slack;
    if (lam > 0) slack = std::isfinite(gu(j)) ? std::max(0.0, gu(j) - c(j)) : 1.0;
    else if (lam < 0) slack = std::isfinite(gl(j)) ? std::max(0.0, c(j) - gl(j)) : 1.0;
    else slack = 0;
    compl_ = std::max(compl_, std::abs(lam) * slack);
  }
  e.dual = dual / sf;
  e.compl_ = compl_ / sf;
  e.dual_scaled = dual;
  const int ny = m, nzv = nz_bounds + nv_bounds;
  const double s_d = std::max(s_max, (asum_y + asum_z + asum_v) / std::max(1, ny + nzv)) / s_max;
  const double s_c = std::max(s_max, (asum_z + asum_v) / std::max(1, nzv)) / s_max;
  e.error_scaled = std::max({dual / s_d, primal_scaled, compl_ / s_c});
  return e;
}

}  // namespace tb::sqp
