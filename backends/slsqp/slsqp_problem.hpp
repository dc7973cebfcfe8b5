// NLopt's view of the NLP for SLSQP (backends/slsqp/slsqp_solver.cpp explains the mapping): the problem
// the callbacks share (cached values at one point, the row blocks, the gradient-based scaling, the iterate
// bookkeeping) and the three callbacks. Internal to the slsqp backend; declared here so that the tests can
// check the callbacks' rows and derivatives against finite differences.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/nlp/counting_nlp.hpp"
#include "backends/nlp/solver.hpp"

struct nlopt_opt_s;

namespace tb::slsqp_detail {

using Vec = Eigen::VectorXd;
// Why we stopped NLopt ourselves (NLOPT_FORCED_STOP).
enum class ForcedReason { kNone, kIterationLimit, kEvaluationError };

// Everything NLopt's callbacks need. NLopt evaluates the objective and then each constraint block at the
// same point; values are evaluated once per point and shared.
struct Problem {
  CountingNlp* nlp = nullptr;
  const Stopwatch* clock = nullptr;  // the solve's (run_solve), for the records' times
  nlopt_opt_s* opt = nullptr;  // NLopt's handle (nlopt_opt), for force_stop
  int n = 0, m = 0;
  Vec w_l, w_u, g_l, g_u;
  std::vector<int> eq_rows;          // rows with g_l == g_u: c_j - g_l_j = 0
  std::vector<int> ineq_rows;        // inequality sides, in order: ...
  std::vector<double> ineq_sign;     // +1: c_j - g_u_j <= 0, -1: g_l_j - c_j <= 0
  // per Jacobian nonzero: its position in the equality block / in up to two inequality sides (or -1)
  std::vector<int> nz_eq, nz_up, nz_lo;
  const Sparsity* jac_sp = nullptr;
  // SLSQP iterates on the gradient-scaled NLP (nlp_scaling.hpp, the rule of Ipopt and the sparse SQP):
  // the callbacks hand it s_f f and s_j (c_j - bound); the cache, the history and the result stay unscaled.
  double sf = 1;
  Vec sc;
  int max_iter = 0;
  int print_level = 0;
  const std::function<void(const IterationRecord&)>* on_iteration = nullptr;  // SolverOptions::on_iteration

  // cache at one point
  Vec x;
  bool have_x = false, have_f = false, have_c = false, have_d = false;
  double f = 0;
  Vec grad, c, jac;

  // bookkeeping of iterates. SLSQP asks for gradients (1) at the start, (2) at the full step of each
  // line search (NLopt's mode -2, a trial point that may be rejected) and (3) at the point a
  // backtracking line search accepted (already evaluated). So a gradient point is an accepted iterate
  // when its gradient is asked again at it (3), or when the next gradient request comes at a new point
  // with no function-only evaluation in between (the full step was accepted and the next QP solved).
  // A point with a non-finite value is never an iterate (NLopt then asks for gradients at every trial).
  int accepted = -1;                 // index of the last accepted iterate
  Vec x_accepted;                    // the last accepted iterate
  Vec x_prev_accepted;               // the one before it (its step gives the restart's curvature scale)
  double f_accepted = 0, viol_accepted = 0;
  Vec x_gp;                          // the last gradient point
  double f_gp = 0, viol_gp = 0;
  bool gp_valid = false, gp_recorded = false, evaluated_since_gp = false;
  std::vector<IterationRecord> history;
  ForcedReason forced = ForcedReason::kNone;
  int restarts = 0;                  // SLSQP runs after the first (fresh BFGS matrix each)
  std::string error;
  double t_callbacks = 0;

  /// Records why (the first reason only) and asks NLopt to stop.
  void force_stop(ForcedReason why, const std::string& msg);

  bool at(const double* xp) const {
    return have_x && std::memcmp(x.data(), xp, sizeof(double) * static_cast<size_t>(n)) == 0;
  }
  void move_to(const double* xp) {
    if (at(xp)) return;
    std::memcpy(x.data(), xp, sizeof(double) * static_cast<size_t>(n));
    have_x = true;
    have_f = have_c = have_d = false;
  }

  // f and c together: NLopt asks for c right after every finite f. A non-finite value is reported to
  // SLSQP as f = +inf, which its line search treats as a rejected trial point.
  void values() {
    if (!have_f) {
      f = nlp->objective(x);
      have_f = true;
    }
    if (!have_c && m > 0 && std::isfinite(f)) {
      nlp->constraints(x, c);
      have_c = true;
    }
    if (!std::isfinite(f) || (m > 0 && !c.allFinite())) f = std::numeric_limits<double>::infinity();
  }

  void derivatives() {
    if (have_d) return;
    nlp->gradient(x, grad);
    if (m > 0) nlp->jacobian_values(x, jac);
    have_d = true;
    if (!grad.allFinite() || !jac.allFinite())
      throw std::runtime_error("the gradient or the constraint Jacobian is not finite where SLSQP needs them");
  }

  double violation() const {
    double v = 0;
    for (int i = 0; i < n; ++i) v = std::max({v, w_l(i) - x(i), x(i) - w_u(i)});
    if (m > 0 && have_c)
      for (int j = 0; j < m; ++j) v = std::max({v, g_l(j) - c(j), c(j) - g_u(j)});
    return v;
  }

  void record(const Vec& xr, double fr, double viol) {
    ++accepted;
    IterationRecord r;
    r.iter = accepted;
    r.objective = fr;
    r.primal_inf = viol;
    r.dual_inf = std::numeric_limits<double>::quiet_NaN();
    r.step_norm = accepted == 0 ? 0.0 : (xr - x_accepted).lpNorm<Eigen::Infinity>();  // NLopt reports no alpha
    r.qp_iterations = 0;
    // Stamped when SLSQP has moved on from the point (accept_pending): one trial evaluation after it.
    stamp_iteration(r, *clock, xr.data(), xr.size());
    if (on_iteration && *on_iteration) (*on_iteration)(r);
    history.push_back(std::move(r));
    if (accepted > 0) x_prev_accepted = x_accepted;
    x_accepted = xr, f_accepted = fr, viol_accepted = viol;
    if (print_level > 0)
      std::printf("slsqp %5d  f = %.10e  primal_inf = %.3e  step = %.3e\n", r.iter, r.objective, r.primal_inf,
                  r.step_norm);
  }

  /// Records the last gradient point if SLSQP has moved on from it without rejecting it.
  void accept_pending() {
    if (gp_valid && !gp_recorded && !evaluated_since_gp && std::isfinite(f_gp)) {
      record(x_gp, f_gp, viol_gp);
      gp_recorded = true;
    }
  }

  /// The equality and inequality blocks and each Jacobian entry's place in them, from n, m, the row bounds
  /// and nlp's pattern; the reason when the pattern is out of range. Sizes the caches.
  std::string set_up_rows();
  /// The gradient-based scaling s_f, s_c (nlp_scaling.hpp) from the derivatives at x, which stay cached
  /// (SLSQP's first gradient request reuses them).
  void scale_at(const double* x0);

};

/// NLopt's objective: s_f f, and its gradient when grad is given; records accepted iterates.
double objective_cb(unsigned n, const double* x, double* grad, void* data);
/// NLopt's equality block: s_j (c_j - g_l_j) for the rows with g_l = g_u, and their dense row-major Jacobian.
void equality_cb(unsigned meq, double* result, unsigned n, const double* x, double* grad, void* data);
/// NLopt's inequality block (<= 0): s_j (c_j - g_u_j) for a finite upper bound, s_j (g_l_j - c_j) for a finite
/// lower one (a two-sided row gives both), and their dense row-major Jacobian.
void inequality_cb(unsigned mineq, double* result, unsigned n, const double* x, double* grad, void* data);

}  // namespace tb::slsqp_detail
