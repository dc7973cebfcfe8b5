// The sqp backend's filter line search with a second-order correction.
#include "backends/sqp/sqp_line_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace tb::sqp {

using Eigen::VectorXd;

void FilterLineSearch::init(double theta0) {
  theta_max_ = 1e4 * std::max(1.0, theta0);
  theta_min_ = 1e-4 * std::max(1.0, theta0);
}

double FilterLineSearch::alpha_min() const {
  const double gth = o_.gamma_theta;
  if (gd_ < 0 && theta_ <= theta_min_)
    return o_.gamma_alpha * std::min({gth, o_.gamma_phi * theta_ / -gd_, std::pow(theta_, 1.1) / std::pow(-gd_, 2.3)});
  if (gd_ < 0) return o_.gamma_alpha * std::min(gth, o_.gamma_phi * theta_ / -gd_);
  return o_.gamma_alpha * gth;
}

int FilterLineSearch::acceptance(double th, double ft, double alpha) const {
  if (th > theta_max_ || !filter_.acceptable(th, ft)) return kRejected;
  const bool switching = gd_ < 0 && alpha * std::pow(-gd_, 2.3) > std::pow(theta_, 1.1);
  if (switching && theta_ <= theta_min_) return ft <= f_ + o_.eta_phi * alpha * gd_ + noise_ ? kFStep : kRejected;
  if (th <= (1 - o_.gamma_theta) * theta_ || ft <= f_ - o_.gamma_phi * theta_ + noise_) {
    return switching && ft <= f_ + o_.eta_phi * alpha * gd_ + noise_ ? kFStep : kHStep;
  }
  return kRejected;
}

FilterLineSearch::Result FilterLineSearch::search(SqpIterate& it, StepComputation& step, const VectorXd& d,
                                                  double theta) {
  theta_ = theta;
  f_ = it.f;
  gd_ = it.g.dot(d);
  const double amin = alpha_min();
  constexpr double eps = std::numeric_limits<double>::epsilon();
  noise_ = 10 * eps * std::max(1.0, std::abs(f_));
  const bool tiny_step = d.lpNorm<Eigen::Infinity>() <= 10 * eps * (1 + it.w.lpNorm<Eigen::Infinity>());
  Result r;
  ft_ = 0;
  ct_.resize(it.m);
  while (r.alpha >= amin || tiny_step) {
    if (Clock::now() > deadline_) break;
    wt_ = it.w + r.alpha * d;
    it.clip(wt_);
    ++stats_.trials;
    try {
      ft_ = it.eval_f(wt_);
      it.eval_c(wt_, ct_);
    } catch (const EvalError& ex) {
      r.eval_problem = ex.what();
      r.alpha *= o_.backtrack;
      continue;
    }
    const double th = it.violation(ct_);
    if (tiny_step) {
      r.kind = kHStep;
      break;
    }
    r.kind = acceptance(th, ft_, r.alpha);
    if (so_.print_level > 1)
      std::printf("     ls alpha %.3e  theta %.6e -> %.6e  f %.10e -> %.10e  gd %.3e  kind %d  filter %d\n", r.alpha, theta_,
                  th, f_, ft_, gd_, r.kind, filter_.acceptable(th, ft_) ? 1 : 0);
    if (r.kind) break;
    if (r.alpha == 1 && o_.second_order_correction && th >= theta_ && correct(it, step, d, th, r)) break;
    r.alpha *= o_.backtrack;
  }
  if (r.kind != kRejected && !r.used_soc) r.step = r.alpha * d;
  return r;
}

bool FilterLineSearch::correct(SqpIterate& it, StepComputation& step, const VectorXd& d, double th, Result& r) {
  ++stats_.soc_tried;
  it.j_times(d, ad_);
  const VectorXd e = ct_ - (it.c + ad_);
  const VectorXd dc = step.correction(e);
  VectorXd ws = it.w + d + dc;
  it.clip(ws);
  VectorXd cs(it.m);
  double fs = 0;
  bool ok = dc.allFinite();
  if (ok) {
    try {
      ++stats_.trials;
      fs = it.eval_f(ws);
      it.eval_c(ws, cs);
    } catch (const EvalError&) {
      ok = false;
    }
  }
  // Ipopt's rule: the correction must reduce the violation of the rejected trial point.
  if (ok && it.violation(cs) <= o_.kappa_soc * th && (r.kind = acceptance(it.violation(cs), fs, 1.0)) != kRejected) {
    r.used_soc = true;
    ++stats_.soc_accepted;
    wt_ = ws;
    ct_ = cs;
    ft_ = fs;
    r.step = ws - it.w;
    return true;
  }
  r.kind = kRejected;
  return false;
}

}  // namespace tb::sqp
