// The sqp backend's iteration (see backends/sqp/sqp_solver.hpp for the method and its rules).
#include "backends/sqp/sqp_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "backends/nlp/nlp_scaling.hpp"
#include "backends/nlp/run_solve.hpp"
#include "backends/sqp/sqp_bfgs.hpp"

namespace tb {
namespace {

using Clock = std::chrono::steady_clock;
using Eigen::VectorXd;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// An evaluation that returned NaN or Inf.
struct EvalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A problem or warm start this backend rejects (status kInvalidInput).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// KKT error of a primal-dual point, measured as Ipopt measures it (see the header).
struct KktError {
  double primal = 0;           ///< max constraint violation (unscaled)
  double dual = 0;             ///< ||grad f + J^T lambda - z_l + z_u||_inf over non-fixed variables (unscaled)
  double compl_ = 0;           ///< max complementarity (unscaled)
  double dual_scaled = 0;      ///< NLP-scaled stationarity (what Ipopt prints as inf_du)
  double error_scaled = 0;     ///< Ipopt's E_0 on the scaled NLP
};

/// The filter of (theta, f) pairs (Waechter & Biegler 2006), margins already applied by the caller.
class Filter {
 public:
  bool acceptable(double theta, double f) const {
    for (const auto& e : entries_)
      if (theta >= e.first && f >= e.second) return false;
    return true;
  }
  void add(double theta, double f) {
    std::erase_if(entries_, [&](const auto& e) { return e.first >= theta && e.second >= f; });
    entries_.emplace_back(theta, f);
  }

 private:
  std::vector<std::pair<double, double>> entries_;
};

class SqpRun {
 public:
  SqpRun(Nlp& nlp, const SolverOptions& so, const SqpOptions& o, Clock::time_point t0)
      : nlp_(nlp), so_(so), o_(o), t0_(t0), deadline_(t0 + std::chrono::duration_cast<Clock::duration>(
                                                           std::chrono::duration<double>(so.time_limit_s))) {}
  void run(SolveSummary& s);
  /// Last iterate into the summary (also after an exception).
  void fill(SolveSummary& s);

 private:
  // ---- evaluations (throw EvalError on NaN / Inf) ----
  // The iteration works on the scaled NLP (Ipopt's gradient-based scaling, compute_scaling()):
  // f~ = s_f f, c~_j = s_j c_j; multipliers lambda~_j = s_f lambda_j / s_j, z~ = s_f z.
  double eval_f(const VectorXd& w) {
    const double f = nlp_.objective(w);
    if (!std::isfinite(f)) throw EvalError("objective is not finite");
    return sf_ * f;
  }
  void eval_c(const VectorXd& w, VectorXd& c) {
    nlp_.constraints(w, c);
    if (!c.allFinite()) throw EvalError("constraint values are not finite");
    c.array() *= sc_.array();
  }
  void eval_first(const VectorXd& w) {
    nlp_.gradient(w, g_);
    if (!g_.allFinite()) throw EvalError("objective gradient is not finite");
    g_ *= sf_;
    nlp_.jacobian_values(w, jv_);
    if (!jv_.allFinite()) throw EvalError("constraint Jacobian is not finite");
    const Sparsity& p = nlp_.jacobian_sparsity();
    for (int k = 0; k < p.nnz(); ++k) jv_(k) *= sc_(p.rows[k]);
  }
  double violation(const VectorXd& c) const {
    double h = 0;
    for (int j = 0; j < m_; ++j) {
      if (c(j) < gl_(j)) h += gl_(j) - c(j);
      if (c(j) > gu_(j)) h += c(j) - gu_(j);
    }
    return h;
  }
  double unscaled_max_violation(const VectorXd& c) const {
    double h = 0;
    for (int j = 0; j < m_; ++j) h = std::max({h, (gl_(j) - c(j)) / sc_(j), (c(j) - gu_(j)) / sc_(j)});
    return h;
  }
  void jt_times(const VectorXd& v, VectorXd& out) const {  // out = J^T v
    out.setZero(n_);
    add_transpose_times(nlp_.jacobian_sparsity(), jv_.data(), v, out);
  }
  void j_times(const VectorXd& v, VectorXd& out) const {  // out = J v
    out.setZero(m_);
    add_times(nlp_.jacobian_sparsity(), jv_.data(), v, out);
  }
  void clip(VectorXd& w) const {
    for (int i = 0; i < n_; ++i) w(i) = std::clamp(w(i), wl_(i), wu_(i));
  }
  void compute_scaling();
  KktError measure();
  bool time_up() const { return Clock::now() > deadline_; }

  Nlp& nlp_;
  const SolverOptions& so_;
  const SqpOptions& o_;
  Clock::time_point t0_, deadline_;
  int n_ = 0, m_ = 0;
  VectorXd wl_, wu_, gl_, gu_;
  std::vector<char> fixed_, free_row_;
  VectorXd w_, lambda_, zl_, zu_, g_, c_, jv_, hv_;
  double f_ = 0;
  double sf_ = 1;      // objective scaling
  VectorXd sc_;        // row scaling
  int nz_bounds_ = 0;  // finite bounds of non-fixed variables
  int nv_bounds_ = 0;  // finite bounds of inequality rows
  sqp::InteriorPointQp qpsolver_;
  VectorXd lambda_h_;  // multipliers passed to the Hessian
  long zeroed_ = 0;
  int iterations_ = 0;
  long qp_solves_ = 0, qp_predicted_ = 0;  // QPs solved, of them on the predicted active set
  long qp_iters_total_ = 0, ls_trials_ = 0, soc_tried_ = 0, soc_accepted_ = 0, steering_ = 0, restoration_steps_ = 0, qp_retries_ = 0;
  double t_qp_ = 0;
};

void SqpRun::compute_scaling() {
  // Ipopt's gradient-based scaling (nlp_scaling_method = gradient-based, max gradient 100).
  const Sparsity& p = nlp_.jacobian_sparsity();
  const NlpScaling scaling = gradient_based_scaling(g_, jv_, p, m_, fixed_, o_.nlp_scaling_max_gradient);
  sf_ = scaling.s_f;
  sc_ = scaling.s_c;
  // the values at hand (unscaled so far) and the bounds and warm-start multipliers
  f_ *= sf_;
  g_ *= sf_;
  c_.array() *= sc_.array();
  gl_.array() *= sc_.array();
  gu_.array() *= sc_.array();
  for (int k = 0; k < p.nnz(); ++k) jv_(k) *= sc_(p.rows[k]);
  lambda_.array() *= sf_ / sc_.array();
  zl_ *= sf_;
  zu_ *= sf_;
}

KktError SqpRun::measure() {
  // All quantities are those of the scaled NLP; the unscaled ones follow from s_f and s_j.
  KktError e;
  VectorXd r(n_);
  jt_times(lambda_, r);
  r += g_ - zl_ + zu_;
  double asum_y = 0, asum_z = 0, asum_v = 0;
  double dual = 0, compl_ = 0, primal_scaled = 0;
  for (int i = 0; i < n_; ++i) {
    if (fixed_[i]) continue;
    dual = std::max(dual, std::abs(r(i)));
    if (std::isfinite(wl_(i))) compl_ = std::max(compl_, zl_(i) * (w_(i) - wl_(i))), asum_z += std::abs(zl_(i));
    if (std::isfinite(wu_(i))) compl_ = std::max(compl_, zu_(i) * (wu_(i) - w_(i))), asum_z += std::abs(zu_(i));
  }
  for (int j = 0; j < m_; ++j) {
    const double v = std::max({0.0, gl_(j) - c_(j), c_(j) - gu_(j)});
    e.primal = std::max(e.primal, v / sc_(j));
    primal_scaled = std::max(primal_scaled, v);
    const double lam = lambda_(j);
    asum_y += std::abs(lam);
    if (gl_(j) == gu_(j) || free_row_[j]) continue;
    // inequality row: the multiplier's sign says which bound it belongs to
    asum_v += std::abs(lam);
    double slack;
    if (lam > 0) slack = std::isfinite(gu_(j)) ? std::max(0.0, gu_(j) - c_(j)) : 1.0;
    else if (lam < 0) slack = std::isfinite(gl_(j)) ? std::max(0.0, c_(j) - gl_(j)) : 1.0;
    else slack = 0;
    compl_ = std::max(compl_, std::abs(lam) * slack);
  }
  e.dual = dual / sf_;
  e.compl_ = compl_ / sf_;
  e.dual_scaled = dual;
  const double smax = o_.s_max;
  const int ny = m_, nzv = nz_bounds_ + nv_bounds_;
  const double s_d = std::max(smax, (asum_y + asum_z + asum_v) / std::max(1, ny + nzv)) / smax;
  const double s_c = std::max(smax, (asum_z + asum_v) / std::max(1, nzv)) / smax;
  e.error_scaled = std::max({dual / s_d, primal_scaled, compl_ / s_c});
  return e;
}

void SqpRun::run(SolveSummary& s) {
  n_ = nlp_.num_variables();
  m_ = nlp_.num_constraints();
  if (n_ <= 0 || m_ < 0) {
    s.status = Termination::kInvalidInput;
    s.native_status = "invalid_problem";
    s.message = "sqp: the NLP has no variables";
    return;
  }
  wl_.resize(n_), wu_.resize(n_), gl_.resize(m_), gu_.resize(m_);
  nlp_.bounds(wl_, wu_, gl_, gu_);
  for (int i = 0; i < n_; ++i)
    if (!(wl_(i) <= wu_(i))) {
      s.status = Termination::kInvalidInput;
      s.native_status = "invalid_problem";
      s.message = "sqp: variable " + std::to_string(i) + " has w_l > w_u";
      return;
    }
  for (int j = 0; j < m_; ++j)
    if (!(gl_(j) <= gu_(j))) {
      s.status = Termination::kInvalidInput;
      s.native_status = "invalid_problem";
      s.message = "sqp: constraint " + std::to_string(j) + " has g_l > g_u";
      return;
    }
  fixed_.assign(n_, 0);
  free_row_.assign(m_, 0);
  for (int i = 0; i < n_; ++i) {
    fixed_[i] = wl_(i) == wu_(i);
    if (!fixed_[i]) nz_bounds_ += std::isfinite(wl_(i)) + std::isfinite(wu_(i));
  }
  for (int j = 0; j < m_; ++j) {
    free_row_[j] = !std::isfinite(gl_(j)) && !std::isfinite(gu_(j));
    if (!free_row_[j] && gl_(j) != gu_(j)) nv_bounds_ += std::isfinite(gl_(j)) + std::isfinite(gu_(j));
  }

  // ---- start point (warm start when given) ----
  w_.resize(n_);
  if (so_.w0.size() > 0) {
    if (so_.w0.size() != n_) throw InputError("options.w0 has the wrong size");
    w_ = so_.w0;
  } else {
    nlp_.initial_point(w_);
  }
  clip(w_);
  lambda_ = VectorXd::Zero(m_);
  zl_ = VectorXd::Zero(n_);
  zu_ = VectorXd::Zero(n_);
  if (so_.lambda0.size() > 0) {
    if (so_.lambda0.size() != m_) throw InputError("options.lambda0 has the wrong size");
    lambda_ = so_.lambda0;
  }
  if (so_.z_l0.size() > 0) {
    if (so_.z_l0.size() != n_) throw InputError("options.z_l0 has the wrong size");
    zl_ = so_.z_l0.cwiseMax(0.0);
  }
  if (so_.z_u0.size() > 0) {
    if (so_.z_u0.size() != n_) throw InputError("options.z_u0 has the wrong size");
    zu_ = so_.z_u0.cwiseMax(0.0);
  }
  for (int i = 0; i < n_; ++i) {
    if (!std::isfinite(wl_(i))) zl_(i) = 0;
    if (!std::isfinite(wu_(i))) zu_(i) = 0;
  }

  const bool exact = so_.hessian == HessianMode::kExact && nlp_.has_exact_hessian();
  const Sparsity& jp = nlp_.jacobian_sparsity();
  sqp::BlockBfgs bfgs;
  if (!exact) bfgs.init(n_, nlp_.hessian_sparsity());
  const Sparsity& hp = exact ? nlp_.hessian_sparsity() : bfgs.pattern();
  if (jp.nnz() != static_cast<int>(jp.cols.size())) throw InputError("bad Jacobian pattern");

  sqp::InteriorPointQp& qpsolver = qpsolver_;
  sqp::QpOptions qpo = o_.qp;
  if (so_.print_level > 1) qpo.print_level = so_.print_level - 1;
  qpsolver.analyze(n_, m_, hp, jp, fixed_, free_row_, o_.ordering, qpo);
  g_.resize(n_);
  c_.resize(m_);
  jv_.resize(jp.nnz());
  hv_.resize(hp.nnz());

  sc_ = VectorXd::Ones(m_);
  f_ = eval_f(w_);
  eval_c(w_, c_);
  eval_first(w_);
  compute_scaling();  // from here on everything is scaled

  double delta_last = 0;
  double last_alpha = 0, last_nu_qp = kNaN;
  int last_qp_iters = 0;
  VectorXd d(n_), wt(n_), ct(m_), Ad(m_), grad_l_old(n_), tmp(n_), zero_h(hp.nnz());
  zero_h.setZero();
  sqp::QpData qp;
  qp.n = n_;
  qp.m = m_;
  qp.h_pattern = &hp;
  qp.a_pattern = &jp;
  qp.var_fixed = fixed_;
  qp.row_free = free_row_;
  qp.r_l = gl_;
  qp.r_u = gu_;

  // Filter (Waechter & Biegler 2006, with Ipopt's constants), on theta = l1 violation and f.
  const double theta0 = violation(c_);
  const double theta_max = 1e4 * std::max(1.0, theta0);
  const double theta_min = 1e-4 * std::max(1.0, theta0);
  Filter filter;

  auto set_model = [&](bool feasibility) {
    qp.g = feasibility ? VectorXd::Zero(n_) : g_;
    qp.c = c_;
    qp.d_l = wl_ - w_;
    qp.d_u = wu_ - w_;
    if (feasibility) {
      // proximal term zeta/2 ||D_R d||^2, D_R = diag(1 / max(1, |w_i|)) (Ipopt's restoration phase)
      qp.h_values = zero_h.data();
      qp.h_diag = (o_.restoration_zeta * (1.0 / w_.cwiseAbs().cwiseMax(1.0).array()).square()).matrix();
    } else {
      qp.h_values = exact ? hv_.data() : bfgs.values().data();
      qp.h_diag.resize(0);
    }
    qp.a_values = jv_.data();
  };
  // Solves the QP with elastic weight nu_qp (objective scaled down when nu_qp is large); multipliers
  // come back unscaled.
  const auto solve_qp = [&](double nu_qp, double nu_ref) {
    const double sig = std::min(1.0, nu_ref / nu_qp);
    qp.sigma = sig;
    qp.nu = sig * nu_qp;
    qp.y0 = sig * lambda_;
    qp.z_l0 = sig * zl_;
    qp.z_u0 = sig * zu_;
    const auto tq = Clock::now();
    sqp::QpResult r = qpsolver.solve(qp, &delta_last, deadline_);
    qp_iters_total_ += r.iterations;
    qp_predicted_ += r.predicted;
    ++qp_solves_;
    // Fallbacks for a QP the interior-point method does not solve: the other starting point, then a
    // proximal regularization delta >= delta_floor (a shorter, better conditioned step).
    for (int k = 0; k < 3 && (r.status == sqp::QpStatus::kIterationLimit || r.status == sqp::QpStatus::kFailed); ++k) {
      ++qp_retries_;
      qp.delta_floor = k == 0 ? 0.0 : std::max(1.0, 100 * std::max(delta_last, r.delta)) * (k == 2 ? 100.0 : 1.0);
      r = qpsolver.solve(qp, &delta_last, deadline_, k == 0);
      qp_iters_total_ += r.iterations;
    }
    qp.delta_floor = 0;
    t_qp_ += seconds_since(tq);
    r.y /= sig;
    r.z_l /= sig;
    r.z_u /= sig;
    return r;
  };
  // Best achievable linearized violation: the QP of the violation alone with a proximal term.
  const auto solve_feasibility = [&]() {
    set_model(true);
    sqp::QpResult r = solve_qp(1.0, 1.0);
    set_model(false);
    return r;
  };
  auto qp_failed = [&](const sqp::QpResult& r, SolveSummary& out) {
    if (r.status == sqp::QpStatus::kOptimal) return false;
    if (r.status == sqp::QpStatus::kTimeLimit) {
      out.status = Termination::kTimeLimit;
      out.native_status = "time_limit";
      out.message = "wall-clock limit of " + std::to_string(so_.time_limit_s) + " s reached (in a QP)";
    } else {
      out.status = Termination::kNumericalTrouble;
      out.native_status = "qp_failure";
      out.message = "QP subproblem: " + sqp::to_string(r.status) + (r.message.empty() ? "" : ", " + r.message);
    }
    return true;
  };
  // Rows whose linearization the step does not meet (they carry elastic multipliers +-nu_qp), read
  // from the QP's elastic variables: the linearized rows' values also hold the interior point's own
  // residual, up to tol (1 + ||c||) a row (aggressive-c1-s1: 2.4e-7 in 61 rows whose elastic
  // variables are below 1e-14; freezing those multipliers stalled the iteration at du 1.6e4).
  std::vector<char> elastic_row(m_, 0);
  auto mark_elastic = [&](const sqp::QpResult& r) {
    for (int j = 0; j < m_; ++j)
      elastic_row[j] = r.elastic.size() == m_ && r.elastic(j) > 1e-9 * (1 + std::abs(c_(j)));
  };
  // Accepts a new point: multipliers of the QP except on elastic rows, which keep their estimate.
  auto accept_point = [&](const VectorXd& w_new, const VectorXd& c_new, double f_new, const sqp::QpResult* r,
                          const VectorXd& step) {
    if (r) {
      for (int j = 0; j < m_; ++j)
        if (!elastic_row[j]) lambda_(j) = r->y(j);
      zl_ = r->z_l;
      zu_ = r->z_u;
    }
    if (!exact) {
      jt_times(lambda_, grad_l_old);
      grad_l_old += g_;
    }
    w_ = w_new;
    c_ = c_new;
    f_ = f_new;
    eval_first(w_);
    if (!exact) {
      // y = grad L(w+) - grad L(w), the new multipliers on both sides
      jt_times(lambda_, tmp);
      tmp += g_;
      bfgs.update(step, tmp - grad_l_old);
    }
  };

  int iter = 0;
  KktError err;
  auto record = [&](double alpha, double nu_qp, int qp_its) {
    err = measure();
    IterationRecord r;
    r.iter = iter;
    r.objective = f_ / sf_;
    r.primal_inf = err.primal;
    r.dual_inf = err.dual_scaled;
    r.step = alpha;
    r.penalty = nu_qp;
    r.qp_iterations = qp_its;
    s.history.push_back(r);
    if (so_.print_level > 0)
      std::printf("sqp %4d  f %+.10e  pr %.2e  du %.2e  E %.2e  alpha %.2e  nu %.2e  qp %d  delta %.1e\n", iter, f_ / sf_,
                  err.primal, err.dual_scaled, err.error_scaled, alpha, nu_qp, qp_its, delta_last);
  };
  auto limits = [&](SolveSummary& out) {
    if (iter >= so_.max_iter) {
      out.status = Termination::kIterationLimit;
      out.native_status = "max_iter";
      out.message = "iteration limit of " + std::to_string(so_.max_iter) + " reached";
      return true;
    }
    if (time_up()) {
      out.status = Termination::kTimeLimit;
      out.native_status = "time_limit";
      out.message = "wall-clock limit of " + std::to_string(so_.time_limit_s) + " s reached";
      return true;
    }
    return false;
  };

  for (;; ++iter) {
    iterations_ = iter;
    record(last_alpha, last_nu_qp, last_qp_iters);
    const double tol = so_.tol;
    if (err.error_scaled <= tol && err.primal <= so_.primal_tol() && err.dual <= o_.s_max * tol &&
        err.compl_ <= o_.s_max * tol) {
      s.status = Termination::kSuccess;
      s.native_status = "converged";
      break;
    }
    if (limits(s)) break;

    // ---- QP model ----
    if (exact) {
      // Multipliers of inactive inequalities are zero at a solution; the interior-point QP leaves
      // mu / slack there. The Hessian takes those below 1e-6 of the largest multiplier as exact zeros,
      // so that the NLP can skip their second derivatives (the KKT measure keeps the QP's values).
      lambda_h_ = lambda_;
      const double cut = 1e-6 * std::max(1.0, lambda_.lpNorm<Eigen::Infinity>());
      for (int j = 0; j < m_; ++j)
        if (gl_(j) != gu_(j) && std::abs(lambda_h_(j)) <= cut && lambda_h_(j) != 0) lambda_h_(j) = 0, ++zeroed_;
      lambda_h_.array() *= sc_.array();  // Hessian of s_f f + sum_j lambda~_j s_j c_j
      nlp_.hessian_values(w_, sf_, lambda_h_, hv_);
      if (!hv_.allFinite()) throw EvalError("Hessian values are not finite");
    }
    set_model(false);
    const double theta = violation(c_);
    const double gmax = std::max(1.0, g_.lpNorm<Eigen::Infinity>());
    const double nu_ref = o_.nu_qp_factor * gmax;
    const double elastic_tol = 1e-9 * std::max(1.0, theta);
    double nu_qp = std::max(nu_ref, 10 * lambda_.lpNorm<Eigen::Infinity>());
    sqp::QpResult res = solve_qp(nu_qp, nu_ref);
    if (qp_failed(res, s)) break;
    // Whether the step leaves the linearized rows violated is read from the elastic variables, not
    // from the rows' residuals: those also hold the interior point's own error, up to the QP
    // tolerance in every row, which summed over hundreds of rows exceeds elastic_tol on a consistent
    // linearization (paper-a2, iteration 8: 5.9e-9 in the rows, elastic variables below 1e-14).
    if (res.elastic_l1 > elastic_tol && o_.steering) {
      // Steering (after Byrd, Nocedal & Waltz 2008): compare with the best achievable linearized
      // violation and raise the elastic weight until the step achieves a tenth of that reduction;
      // failing that, take the feasibility step itself.
      ++steering_;
      sqp::QpResult feas = solve_feasibility();
      if (qp_failed(feas, s)) break;
      const double m_inf = feas.elastic_l1;
      if (err.primal > so_.primal_tol() && theta - m_inf <= 1e-8 * std::max(1.0, theta)) {
        s.status = Termination::kInfeasible;
        s.native_status = "infeasible_stationary";
        s.message = "no step reduces the linearized constraint violation (l1 " + std::to_string(theta) +
                    "): a stationary point of the infeasibility";
        break;
      }
      auto enough = [&](const sqp::QpResult& r) {
        return m_inf <= elastic_tol ? r.elastic_l1 <= elastic_tol : theta - r.elastic_l1 >= 0.1 * (theta - m_inf);
      };
      bool failed = false;
      for (int k = 0; k < 3 && !enough(res); ++k) {
        nu_qp *= 10;
        sqp::QpResult r2 = solve_qp(nu_qp, nu_ref);
        if (qp_failed(r2, s)) {
          failed = true;
          break;
        }
        res = std::move(r2);
      }
      if (failed) break;
      if (!enough(res)) {
        res = std::move(feas);
        nu_qp = kInf;
      }
    }
    last_qp_iters = res.iterations;
    last_nu_qp = nu_qp;
    d = res.d;
    mark_elastic(res);
    const double gd = g_.dot(d);

    // ---- filter line search with a second-order correction ----
    const double alpha_min = [&] {
      const double gth = o_.gamma_theta;
      if (gd < 0 && theta <= theta_min)
        return o_.gamma_alpha * std::min({gth, o_.gamma_phi * theta / -gd, std::pow(theta, 1.1) / std::pow(-gd, 2.3)});
      if (gd < 0) return o_.gamma_alpha * std::min(gth, o_.gamma_phi * theta / -gd);
      return o_.gamma_alpha * gth;
    }();
    const double noise = 10 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(f_));
    const bool tiny_step = d.lpNorm<Eigen::Infinity>() <= 10 * std::numeric_limits<double>::epsilon() *
                                                              (1 + w_.lpNorm<Eigen::Infinity>());
    // 0: rejected, 1: accepted as an f-step (Armijo), 2: accepted as an h-step (augments the filter)
    auto acceptable = [&](double th, double ft, double alpha) {
      if (th > theta_max || !filter.acceptable(th, ft)) return 0;
      const bool switching = gd < 0 && alpha * std::pow(-gd, 2.3) > std::pow(theta, 1.1);
      if (switching && theta <= theta_min) return ft <= f_ + o_.eta_phi * alpha * gd + noise ? 1 : 0;
      if (th <= (1 - o_.gamma_theta) * theta || ft <= f_ - o_.gamma_phi * theta + noise) {
        return switching && ft <= f_ + o_.eta_phi * alpha * gd + noise ? 1 : 2;
      }
      return 0;
    };
    double alpha = 1, ft = 0;
    int kind = 0;
    bool used_soc = false;
    VectorXd step = d;
    std::string eval_problem;
    while (alpha >= alpha_min || tiny_step) {
      if (time_up()) break;
      wt = w_ + alpha * d;
      clip(wt);
      ++ls_trials_;
      try {
        ft = eval_f(wt);
        eval_c(wt, ct);
      } catch (const EvalError& ex) {
        eval_problem = ex.what();
        alpha *= o_.backtrack;
        continue;
      }
      const double th = violation(ct);
      if (tiny_step) {
        kind = 2;
        break;
      }
      kind = acceptable(th, ft, alpha);
      if (so_.print_level > 1)
        std::printf("     ls alpha %.3e  theta %.6e -> %.6e  f %.10e -> %.10e  gd %.3e  kind %d  filter %d\n", alpha, theta,
                    th, f_, ft, gd, kind, filter.acceptable(th, ft) ? 1 : 0);
      if (kind) break;
      if (alpha == 1 && o_.second_order_correction && th >= theta) {
        ++soc_tried_;
        j_times(d, Ad);
        const VectorXd e = ct - (c_ + Ad);
        const VectorXd dc = qpsolver.correction(e);
        VectorXd ws = w_ + d + dc;
        clip(ws);
        VectorXd cs(m_);
        double fs = 0;
        bool ok = dc.allFinite();
        if (ok) {
          try {
            ++ls_trials_;
            fs = eval_f(ws);
            eval_c(ws, cs);
          } catch (const EvalError&) {
            ok = false;
          }
        }
        // Ipopt's rule: the correction must reduce the violation of the rejected trial point.
        if (ok && violation(cs) <= o_.kappa_soc * th && (kind = acceptable(violation(cs), fs, 1.0)) != 0) {
          used_soc = true;
          ++soc_accepted_;
          wt = ws;
          ct = cs;
          ft = fs;
          step = ws - w_;
          break;
        }
        kind = 0;
      }
      alpha *= o_.backtrack;
    }
    if (time_up()) {
      s.status = Termination::kTimeLimit;
      s.native_status = "time_limit";
      s.message = "wall-clock limit of " + std::to_string(so_.time_limit_s) + " s reached (in the line search)";
      break;
    }
    if (kind != 0) {
      if (kind == 2) filter.add((1 - o_.gamma_theta) * theta, f_ - o_.gamma_phi * theta);
      last_alpha = used_soc ? 1.0 : alpha;
      if (!used_soc) step = alpha * d;
      accept_point(wt, ct, ft, &res, step);
      continue;
    }

    // ---- feasibility restoration: proximal feasibility QP steps until the filter accepts ----
    if (err.primal <= so_.primal_tol() * 1e-2) {
      s.status = Termination::kNumericalTrouble;
      s.native_status = "line_search_failure";
      s.message = "line search failed at a feasible point" + (eval_problem.empty() ? "" : " (" + eval_problem + ")");
      break;
    }
    filter.add((1 - o_.gamma_theta) * theta, f_ - o_.gamma_phi * theta);
    const double theta_r0 = theta;
    bool restored = false, stop = false;
    for (int r = 0; r < o_.max_restoration_steps; ++r) {
      ++restoration_steps_;
      const double th0 = violation(c_);
      sqp::QpResult feas = solve_feasibility();
      if (qp_failed(feas, s)) {
        stop = true;
        break;
      }
      if (th0 - feas.lin_infeasibility <= 1e-8 * std::max(1.0, th0)) {
        s.status = unscaled_max_violation(c_) > so_.primal_tol() ? Termination::kInfeasible
                                                                  : Termination::kNumericalTrouble;
        s.native_status = "restoration_failure";
        s.message = "restoration: no step reduces the constraint violation (l1 " + std::to_string(th0) + ")";
        stop = true;
        break;
      }
      std::fill(elastic_row.begin(), elastic_row.end(), 1);  // restoration multipliers are not estimates
      double a = 1;
      bool ok = false;
      while (a >= 1e-12 && !time_up()) {
        wt = w_ + a * feas.d;
        clip(wt);
        ++ls_trials_;
        try {
          ft = eval_f(wt);
          eval_c(wt, ct);
        } catch (const EvalError&) {
          a *= 0.5;
          continue;
        }
        if (violation(ct) <= th0 - 1e-4 * a * (th0 - feas.lin_infeasibility)) {
          ok = true;
          break;
        }
        a *= 0.5;
      }
      if (!ok) {
        s.status = time_up() ? Termination::kTimeLimit : Termination::kNumericalTrouble;
        s.native_status = time_up() ? "time_limit" : "restoration_failure";
        s.message = time_up() ? "wall-clock limit reached in the restoration phase"
                              : "restoration: the line search on the constraint violation failed";
        stop = true;
        break;
      }
      accept_point(wt, ct, ft, nullptr, a * feas.d);
      ++iter;
      iterations_ = iter;
      record(a, kInf, feas.iterations);
      const double th = violation(c_);
      if (filter.acceptable(th, f_) && th <= 0.9 * theta_r0) {
        restored = true;
        break;
      }
      if (limits(s)) {
        stop = true;
        break;
      }
    }
    if (stop) break;
    if (!restored) {
      s.status = Termination::kNumericalTrouble;
      s.native_status = "restoration_failure";
      s.message = "restoration: no point acceptable to the filter after " + std::to_string(o_.max_restoration_steps) +
                  " steps";
      break;
    }
    // the restoration's last point is the next iterate (its record is already in the history)
    last_nu_qp = kInf;
    last_alpha = s.history.back().step;
    last_qp_iters = s.history.back().qp_iterations;
    s.history.pop_back();
    --iter;
  }

  iterations_ = iter;
  s.primal_inf = err.primal;
  s.dual_inf = err.dual;
  fill(s);
}

void SqpRun::fill(SolveSummary& s) {
  s.iterations = iterations_;
  if (w_.size() != n_ || g_.size() != n_ || lambda_.size() != m_ || jv_.size() == 0 || sc_.size() != m_) return;
  s.w = w_;
  s.objective = f_ / sf_;
  // Bound multipliers of fixed variables: whatever balances the stationarity (Ipopt convention).
  VectorXd zl = zl_, zu = zu_;
  {
    VectorXd r(n_);
    jt_times(lambda_, r);
    r += g_;
    for (int i = 0; i < n_; ++i)
      if (fixed_[i]) zl(i) = std::max(0.0, r(i)), zu(i) = std::max(0.0, -r(i));
  }
  s.lambda = (lambda_.array() * sc_.array() / sf_).matrix();
  s.z_l = zl / sf_;
  s.z_u = zu / sf_;
  s.t_linalg_s = qpsolver_.kkt().seconds();
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "qps %ld (%ld on the predicted active set), qp iterations %ld, factorizations %ld, solves %ld, nnz(K) %d, "
                "nnz(L) %d, line-search trials %ld, soc %ld/%ld, steering %ld, restoration %ld, qp retries %ld, "
                "multipliers dropped from the Hessian %ld, t_qp %.4f s",
                qp_solves_, qp_predicted_, qp_iters_total_, qpsolver_.kkt().factorizations(), qpsolver_.kkt().solves(), qpsolver_.kkt().nnz_K(),
                qpsolver_.kkt().nnz_L(), ls_trials_, soc_accepted_, soc_tried_, steering_, restoration_steps_, qp_retries_, zeroed_, t_qp_);
  s.message = s.message.empty() ? std::string(buf) : s.message + "; " + buf;
}

class SqpSolver final : public Solver {
 public:
  explicit SqpSolver(const SqpOptions& o) : o_(o) {}
  std::string name() const override { return "sqp"; }

  SolveSummary solve(Nlp& inner, const SolverOptions& options) override {
    return run_solve("sqp", inner, options, [&](CountingNlp& nlp, const Stopwatch& clock, SolveSummary& s) {
      SqpRun run(nlp, options, o_, clock.started());
      try {
        run.run(s);
      } catch (const InputError& e) {
        s.status = Termination::kInvalidInput;
        s.native_status = "invalid_input";
        s.message = std::string("sqp: ") + e.what();
      } catch (const std::exception& e) {
        // Evaluations that throw or return NaN / Inf end the solve with the last accepted point.
        s.status = Termination::kNumericalTrouble;
        s.native_status = "evaluation_error";
        s.message = std::string("sqp: ") + e.what();
        try {
          run.fill(s);
        } catch (...) {
        }
      } catch (...) {
        s.status = Termination::kNumericalTrouble;
        s.native_status = "evaluation_error";
        s.message = "sqp: unknown exception";
      }
    });
  }

 private:
  SqpOptions o_;
};

}  // namespace

std::unique_ptr<Solver> make_sqp_solver(const SqpOptions& options) { return std::make_unique<SqpSolver>(options); }
std::unique_ptr<Solver> make_sqp_solver() { return make_sqp_solver(SqpOptions{}); }

}  // namespace tb
