// The SLSQP problem's row set-up, scaling and NLopt callbacks (declared in slsqp_problem.hpp).
#include "backends/slsqp/slsqp_problem.hpp"

#include <nlopt.h>

#include <algorithm>
#include <exception>

#include "backends/nlp/nlp_scaling.hpp"
#include "problem/common/clock.hpp"

namespace tb::slsqp_detail {

void Problem::force_stop(ForcedReason why, const std::string& msg) {
  if (forced == ForcedReason::kNone) forced = why, error = msg;
  nlopt_force_stop(opt);
}

std::string Problem::set_up_rows() {
  Problem& p = *this;
  std::vector<int> up_pos(p.m, -1), lo_pos(p.m, -1), eq_pos(p.m, -1);
  for (int j = 0; j < p.m; ++j) {
    if (p.g_l(j) == p.g_u(j)) {
      eq_pos[j] = static_cast<int>(p.eq_rows.size());
      p.eq_rows.push_back(j);
      continue;
    }
    if (std::isfinite(p.g_u(j))) {
      up_pos[j] = static_cast<int>(p.ineq_rows.size());
      p.ineq_rows.push_back(j), p.ineq_sign.push_back(1);
    }
    if (std::isfinite(p.g_l(j))) {
      lo_pos[j] = static_cast<int>(p.ineq_rows.size());
      p.ineq_rows.push_back(j), p.ineq_sign.push_back(-1);
    }
  }
  p.jac_sp = &nlp->jacobian_sparsity();
  const int nnz = p.jac_sp->nnz();
  p.nz_eq.assign(nnz, -1), p.nz_up.assign(nnz, -1), p.nz_lo.assign(nnz, -1);
  for (int k = 0; k < nnz; ++k) {
    const int row = p.jac_sp->rows[k], col = p.jac_sp->cols[k];
    if (row < 0 || row >= p.m || col < 0 || col >= p.n)
      return "slsqp: NLP '" + nlp->name() + "': Jacobian entry " + std::to_string(k) + " is out of range";
    p.nz_eq[k] = eq_pos[row], p.nz_up[k] = up_pos[row], p.nz_lo[k] = lo_pos[row];
  }
  p.x = Vec::Zero(p.n);
  p.grad = Vec::Zero(p.n);
  p.c = Vec::Zero(p.m);
  p.jac = Vec::Zero(nnz);
  return "";
}

void Problem::scale_at(const double* x0) {
  Problem& p = *this;
  p.sc = Vec::Ones(p.m);
  p.move_to(x0);
  p.derivatives();
  std::vector<char> fixed(static_cast<size_t>(p.n));
  for (int i = 0; i < p.n; ++i) fixed[static_cast<size_t>(i)] = p.w_l(i) == p.w_u(i);
  const NlpScaling scaling = gradient_based_scaling(p.grad, p.jac, *p.jac_sp, p.m, fixed);
  p.sf = scaling.s_f;
  p.sc = scaling.s_c;
}

// Runs a callback's body; an exception of the NLP stops NLopt with an evaluation error (false), as NLopt's C
// callbacks must not throw.
template <class Body>
bool guarded(Problem& p, Body&& body) {
  try {
    body();
    return true;
  } catch (const std::exception& e) {
    p.force_stop(ForcedReason::kEvaluationError, std::string("evaluation failed: ") + e.what());
  } catch (...) {
    p.force_stop(ForcedReason::kEvaluationError, "evaluation failed: unknown exception");
  }
  return false;
}

double objective_cb(unsigned /*n*/, const double* x, double* grad, void* data) {
  Problem& p = *static_cast<Problem*>(data);
  ScopedTimer timer(p.t_callbacks);
  double value = std::numeric_limits<double>::infinity();  // what an exception leaves
  guarded(p, [&] {
    const bool seen = p.at(x);
    if (grad && !seen) p.accept_pending();
    // After iterate max_iter was accepted and NLopt's own test did not stop, any further request
    // belongs to iteration max_iter + 1.
    if (p.accepted >= p.max_iter) {
      p.force_stop(ForcedReason::kIterationLimit, "");
      return;
    }
    p.move_to(x);
    p.values();
    if (!grad) {
      p.evaluated_since_gp = true;
      value = p.sf * p.f;
      return;
    }
    p.derivatives();
    Eigen::Map<Vec>(grad, p.n) = p.sf * p.grad;
    const bool already = p.gp_valid && p.gp_recorded && p.x_gp == p.x;
    if (!already) {
      p.x_gp = p.x, p.f_gp = p.f, p.viol_gp = p.violation();
      p.gp_valid = true, p.gp_recorded = false, p.evaluated_since_gp = false;
      if (p.accepted < 0 || (seen && std::isfinite(p.f))) {  // the start, or an accepted backtracking step
        p.record(p.x_gp, p.f_gp, p.viol_gp);
        p.gp_recorded = true;
      }
    }
    value = p.sf * p.f;
  });
  return value;
}

// One constraint block of NLopt (its rows `count`, dense row-major Jacobian: grad[i * n + j] = d result_i / d x_j)
// at x: row_value(i) the value of its row i, scatter(k, v, grad) adds the Jacobian entry k, scaled to v, to its
// row(s). A failed evaluation leaves the values at 0 (NLopt stops on the forced stop).
template <class RowValue, class Scatter>
void constraint_block(Problem& p, unsigned count, double* result, unsigned n, const double* x, double* grad,
                      RowValue row_value, Scatter scatter) {
  ScopedTimer timer(p.t_callbacks);
  const bool ok = guarded(p, [&] {
    p.move_to(x);
    p.values();
    for (unsigned i = 0; i < count; ++i) result[i] = row_value(i);
    if (grad) {
      p.derivatives();
      std::fill(grad, grad + static_cast<size_t>(count) * n, 0.0);
      for (int k = 0; k < p.jac_sp->nnz(); ++k) scatter(k, p.sc(p.jac_sp->rows[k]) * p.jac(k), grad);
    }
  });
  if (!ok) std::fill(result, result + count, 0.0);
}

void equality_cb(unsigned meq, double* result, unsigned n, const double* x, double* grad, void* data) {
  Problem& p = *static_cast<Problem*>(data);
  constraint_block(
      p, meq, result, n, x, grad,
      [&](unsigned i) {
        const int j = p.eq_rows[i];
        return p.sc(j) * (p.c(j) - p.g_l(j));
      },
      [&](int k, double v, double* g) {
        if (p.nz_eq[k] >= 0) g[static_cast<size_t>(p.nz_eq[k]) * n + p.jac_sp->cols[k]] += v;
      });
}

// Two-sided rows are two rows of this block, the lower side's sign flipped (NLopt's c(x) <= 0).
void inequality_cb(unsigned mineq, double* result, unsigned n, const double* x, double* grad, void* data) {
  Problem& p = *static_cast<Problem*>(data);
  constraint_block(
      p, mineq, result, n, x, grad,
      [&](unsigned i) {
        const int j = p.ineq_rows[i];
        return p.sc(j) * (p.ineq_sign[i] > 0 ? p.c(j) - p.g_u(j) : p.g_l(j) - p.c(j));
      },
      [&](int k, double v, double* g) {
        const size_t col = p.jac_sp->cols[k];
        if (p.nz_up[k] >= 0) g[static_cast<size_t>(p.nz_up[k]) * n + col] += v;
        if (p.nz_lo[k] >= 0) g[static_cast<size_t>(p.nz_lo[k]) * n + col] -= v;
      });
}

}  // namespace tb::slsqp_detail
