#include "backends/nlp/kkt.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

namespace tb {
namespace {

using SpMat = Eigen::SparseMatrix<double>;  // column major
using Vec = Eigen::VectorXd;

// Distance tests of KktOptions::active_tol; a violated side is active too.
bool near_lower(double x, double b, double tol) {
  return std::isfinite(b) && x - b <= tol * std::max(1.0, std::abs(b));
}
bool near_upper(double x, double b, double tol) {
  return std::isfinite(b) && b - x <= tol * std::max(1.0, std::abs(b));
}

// One column of the least-squares matrix M (stationarity r = g + M y): a constraint gradient or a unit
// vector, oriented so that a sign-constrained multiplier is y >= 0.
struct Column {
  bool is_constraint = false;
  int index = 0;       // constraint row j or variable i
  double orient = 1;   // +1: y = lambda_j or z_u_i (or z_u - z_l); -1: y = -lambda_j or z_l_i
  bool is_signed = false;
  double scale = 1;    // 1 / ||column||_2, so that the scaled normal matrix has a unit diagonal
};

// Sign-constrained least squares  min ||g + Mh y||_2,  y_k >= 0 for signed columns k, on the column-scaled
// matrix Mh. Lawson-Hanson's active-set loop, started from the unconstrained solution with wrong signs
// clipped (at a near-KKT point that start is already right but for weakly active constraints, so few
// rounds are needed). The outer loop frees every clipped column that would reduce the residual at once
// (few rounds); when two of them block each other (one freed column's new value is negative, so the step
// is zero and the same columns would be freed again, a cycle), it falls back to Lawson-Hanson's own rule,
// one column at a time (the steepest), which strictly reduces the residual, and a column that still makes
// no progress is not freed again. Each round solves the normal equations restricted to the free set P with one
// numeric LDL^T factorization of the masked matrix (fixed pattern, one symbolic analysis), plus two
// steps of iterative refinement against the residual computed from Mh itself, which removes the
// regularization's bias and most of the normal equations' loss of accuracy.
class SignedLeastSquares {
 public:
  SignedLeastSquares(const SpMat& Mh, const Vec& g, std::vector<char> is_signed, double regularization)
      : Mh_(Mh), g_(g), signed_(std::move(is_signed)) {
    const int p = static_cast<int>(Mh_.cols());
    SpMat I(p, p);
    I.setIdentity();
    N_ = SpMat(Mh_.transpose() * Mh_) + regularization * I;
    N_.makeCompressed();
    masked_ = N_;
    ldlt_.analyzePattern(masked_);
    Mtg_ = Mh_.transpose() * g_;
  }

  /// Returns false when a factorization failed (non-finite data).
  bool run(int max_rounds, Vec* y_out, int* rounds) {
    const int p = static_cast<int>(Mh_.cols());
    std::vector<char> in_p(p, 1);
    Vec y;
    if (!solve(in_p, &y)) return false;
    *rounds = 1;
    for (int k = 0; k < p; ++k)
      if (signed_[k] && !(y(k) > 0)) y(k) = 0, in_p[k] = 0;
    bool clipped = std::find(in_p.begin(), in_p.end(), 0) != in_p.end();
    bool one_at_a_time = false;
    std::vector<char> excluded(p, 0);  // freed alone, still no progress: rounding; not freed again
    int freed_alone = -1;              // the column freed by the last one-at-a-time step
    while (clipped && *rounds < max_rounds) {
      // inner loop: the LS solution on P, or the farthest feasible point towards it
      Vec z;
      if (!solve(in_p, &z)) return false;
      ++*rounds;
      double alpha = 1;
      int blocking = -1;
      for (int k = 0; k < p; ++k)
        if (in_p[k] && signed_[k] && z(k) < 0) {
          const double a = y(k) / (y(k) - z(k));
          if (a < alpha) alpha = a, blocking = k;
        }
      if (blocking < 0) {
        y = z;
        // outer loop: free every clipped multiplier whose growth would still reduce the residual
        const Vec r = g_ + Mh_ * y;
        const Vec descent = -(Mh_.transpose() * r);
        const double threshold = 1e-6 * r.norm();
        int steepest = -1;
        for (int k = 0; k < p; ++k) {
          if (in_p[k] || excluded[k] || !(descent(k) > threshold && descent(k) > 0)) continue;
          if (!one_at_a_time) in_p[k] = 1;
          if (steepest < 0 || descent(k) > descent(steepest)) steepest = k;
        }
        if (steepest < 0) break;
        in_p[steepest] = 1;
        freed_alone = one_at_a_time ? steepest : -1;
        continue;
      }
      if (alpha == 0) {  // no progress: blocked by a column freed this round (its y is 0)
        if (blocking == freed_alone) excluded[blocking] = 1;
        one_at_a_time = true;
      }
      freed_alone = -1;
      y += alpha * (z - y);
      for (int k = 0; k < p; ++k)
        if (in_p[k] && signed_[k] && (k == blocking || !(y(k) > 0))) y(k) = 0, in_p[k] = 0;
    }
    *y_out = y;
    return true;
  }

 private:
  bool solve(const std::vector<char>& in_p, Vec* y) {
    // masked copy: entries coupling P to the rest vanish, the rest gets a unit diagonal (y_k = 0)
    for (int col = 0; col < N_.outerSize(); ++col) {
      SpMat::InnerIterator src(N_, col);
      for (SpMat::InnerIterator dst(masked_, col); dst; ++dst, ++src) {
        const int row = static_cast<int>(dst.row());
        if (in_p[row] && in_p[col])
          dst.valueRef() = src.value();
        else
          dst.valueRef() = row == col ? 1.0 : 0.0;
      }
    }
    ldlt_.factorize(masked_);
    if (ldlt_.info() != Eigen::Success) return false;
    auto mask = [&](Vec v) {
      for (int k = 0; k < v.size(); ++k)
        if (!in_p[k]) v(k) = 0;
      return v;
    };
    *y = mask(ldlt_.solve(Vec(-mask(Mtg_))));
    for (int refine = 0; refine < 2; ++refine) {
      const Vec r = g_ + Mh_ * *y;
      *y += mask(ldlt_.solve(Vec(-mask(Mh_.transpose() * r))));
    }
    return y->allFinite();
  }

  const SpMat& Mh_;
  const Vec& g_;
  std::vector<char> signed_;
  SpMat N_, masked_;
  Vec Mtg_;
  Eigen::SimplicialLDLT<SpMat> ldlt_;
};

void set_all_infinite(KktMeasure* k, bool primal, bool dual, const std::string& why) {
  if (primal) k->primal_inf = k->bound_violation = kInf;
  if (dual) k->dual_inf = k->dual_inf_unscaled = k->complementarity = kInf;
  if (k->message.empty()) k->message = why;
}

// The NLP's data at w that every part of the measure reads.
struct PointData {
  Vec w_l, w_u, g_l, g_u, c, grad;
  Eigen::SparseMatrix<double, Eigen::RowMajor> J;  // m x n, duplicates summed (Ipopt's triplet convention)
  std::vector<char> fixed, act_lo, act_up;         // per variable: fixed, near its lower / upper bound
};

// Bounds, constraints, gradient and Jacobian at w, and the primal infeasibility (absolute). Returns false
// (with `out` set infinite where nothing can be said) when the NLP cannot be evaluated at w.
bool evaluate_point(Nlp& nlp, const Vec& w, double atol, PointData& d, KktMeasure& out) {
  const int n = nlp.num_variables();
  const int m = nlp.num_constraints();
  d.w_l.resize(n), d.w_u.resize(n), d.g_l.resize(m), d.g_u.resize(m), d.c.resize(m), d.grad.resize(n);
  nlp.bounds(d.w_l, d.w_u, d.g_l, d.g_u);
  for (int i = 0; i < n; ++i)
    out.bound_violation = std::max({out.bound_violation, d.w_l(i) - w(i), w(i) - d.w_u(i)});
  const Sparsity& sp = nlp.jacobian_sparsity();
  Vec jac(sp.nnz());
  bool have_c = false;
  try {
    nlp.constraints(w, d.c);
    if (!d.c.allFinite()) {
      set_all_infinite(&out, true, true, "the constraints are not finite at w");
      return false;
    }
    have_c = true;
    double cv = 0;
    for (int j = 0; j < m; ++j) cv = std::max({cv, d.g_l(j) - d.c(j), d.c(j) - d.g_u(j)});
    out.primal_inf = std::max(out.bound_violation, cv);
    nlp.gradient(w, d.grad);
    nlp.jacobian_values(w, jac);
  } catch (const std::exception& e) {
    set_all_infinite(&out, !have_c, true, std::string("the NLP threw at w: ") + e.what());
    return false;
  }
  if (!d.grad.allFinite() || !jac.allFinite()) {
    set_all_infinite(&out, false, true, "the gradient or the Jacobian is not finite at w");
    return false;
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(sp.nnz()));
  for (int k = 0; k < sp.nnz(); ++k) trip.emplace_back(sp.rows[k], sp.cols[k], jac(k));
  d.J.resize(m, n);
  d.J.setFromTriplets(trip.begin(), trip.end());
  d.fixed.assign(n, 0), d.act_lo.assign(n, 0), d.act_up.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    d.fixed[i] = d.w_l(i) == d.w_u(i);
    d.act_lo[i] = d.fixed[i] || near_lower(w(i), d.w_l(i), atol);
    d.act_up[i] = d.fixed[i] || near_upper(w(i), d.w_u(i), atol);
  }
  return true;
}

// Multipliers from the point alone: sign-constrained least squares on the epsilon-active set. Returns false
// when they cannot be computed.
bool least_squares_multipliers(const PointData& d, const KktOptions& options, KktMeasure& out) {
  const int n = static_cast<int>(d.grad.size());
  const int m = static_cast<int>(d.c.size());
  const double atol = options.active_tol;
  std::vector<Column> cols;
  for (int j = 0; j < m; ++j) {
    const bool eq = d.g_l(j) == d.g_u(j);
    const bool lo = near_lower(d.c(j), d.g_l(j), atol), up = near_upper(d.c(j), d.g_u(j), atol);
    if (!eq && !lo && !up) continue;
    ++out.active_constraints;
    const double norm = d.J.row(j).norm();
    if (!(norm > 0)) continue;  // a zero gradient cannot carry a multiplier
    Column col;
    col.is_constraint = true;
    col.index = j;
    col.is_signed = !eq && lo != up;
    col.orient = (col.is_signed && lo) ? -1 : 1;
    col.scale = 1 / norm;
    cols.push_back(col);
  }
  for (int i = 0; i < n; ++i) {
    if (!d.act_lo[i] && !d.act_up[i]) continue;
    ++out.active_bounds;
    Column col;
    col.index = i;
    col.is_signed = d.act_lo[i] != d.act_up[i];
    col.orient = (col.is_signed && d.act_lo[i]) ? -1 : 1;
    cols.push_back(col);
  }
  const int p = static_cast<int>(cols.size());
  if (p == 0) return true;
  std::vector<Eigen::Triplet<double>> mt;
  mt.reserve(static_cast<size_t>(d.J.nonZeros()) + static_cast<size_t>(n));
  std::vector<char> is_signed(p);
  for (int k = 0; k < p; ++k) {
    const Column& col = cols[k];
    is_signed[k] = col.is_signed;
    if (col.is_constraint) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(d.J, col.index); it; ++it)
        mt.emplace_back(static_cast<int>(it.col()), k, col.orient * col.scale * it.value());
    } else {
      mt.emplace_back(col.index, k, col.orient);
    }
  }
  SpMat Mh(n, p);
  Mh.setFromTriplets(mt.begin(), mt.end());
  SignedLeastSquares ls(Mh, d.grad, std::move(is_signed), options.ls_regularization);
  Vec y;
  if (!ls.run(std::max(1, options.max_ls_rounds), &y, &out.ls_rounds)) {
    set_all_infinite(&out, false, true, "the least-squares multipliers could not be computed");
    return false;
  }
  for (int k = 0; k < p; ++k) {
    const Column& col = cols[k];
    const double v = col.orient * col.scale * y(k);  // lambda_j, or z_u - z_l
    if (col.is_constraint) {
      out.lambda(col.index) = v;
    } else {
      out.z_u(col.index) = std::max(v, 0.0);
      out.z_l(col.index) = std::max(-v, 0.0);
    }
  }
  return true;
}

// Stationarity r = grad f + J^T lambda - z_l + z_u, unscaled and scaled by Ipopt's s_d. With given
// constraint multipliers, the bound multipliers come from the residual on the active bounds.
void stationarity(const PointData& d, bool lambda_given, const KktOptions& options, KktMeasure& out) {
  const int n = static_cast<int>(d.grad.size());
  const int m = static_cast<int>(d.c.size());
  Vec r = d.grad + d.J.transpose() * out.lambda;
  if (lambda_given) {
    for (int i = 0; i < n; ++i) {
      if (d.act_lo[i]) out.z_l(i) = std::max(r(i), 0.0);
      if (d.act_up[i]) out.z_u(i) = std::max(-r(i), 0.0);
    }
  }
  r += out.z_u - out.z_l;
  double sum = out.lambda.lpNorm<1>();
  int count = m;
  for (int i = 0; i < n; ++i) {
    if (d.fixed[i]) continue;  // Ipopt's make_parameter: fixed variables leave the problem
    out.dual_inf_unscaled = std::max(out.dual_inf_unscaled, std::abs(r(i)));
    sum += out.z_l(i) + out.z_u(i);
    ++count;
  }
  // Ipopt implementation paper, eq. (5): large multipliers (degenerate problems) relax the test.
  out.s_d = count > 0 ? std::max(options.s_max, sum / count) / options.s_max : 1.0;
  out.dual_inf = out.dual_inf_unscaled / out.s_d;
}

// Largest |multiplier x distance to its side| over the inequality sides and the free variables' bounds.
void complementarity(const PointData& d, const Vec& w, KktMeasure& out) {
  const int n = static_cast<int>(d.grad.size());
  const int m = static_cast<int>(d.c.size());
  for (int j = 0; j < m; ++j) {
    if (d.g_l(j) == d.g_u(j)) continue;
    const double l = out.lambda(j);
    if (l > 0 && std::isfinite(d.g_u(j)))
      out.complementarity = std::max(out.complementarity, l * std::abs(d.g_u(j) - d.c(j)));
    if (l < 0 && std::isfinite(d.g_l(j)))
      out.complementarity = std::max(out.complementarity, -l * std::abs(d.c(j) - d.g_l(j)));
  }
  for (int i = 0; i < n; ++i) {
    if (d.fixed[i]) continue;
    if (out.z_l(i) > 0 && std::isfinite(d.w_l(i)))
      out.complementarity = std::max(out.complementarity, out.z_l(i) * std::abs(w(i) - d.w_l(i)));
    if (out.z_u(i) > 0 && std::isfinite(d.w_u(i)))
      out.complementarity = std::max(out.complementarity, out.z_u(i) * std::abs(d.w_u(i) - w(i)));
  }
}

}  // namespace

KktMeasure measure_kkt(Nlp& nlp, const Eigen::VectorXd& w, const Eigen::VectorXd* lambda,
                       const KktOptions& options) {
  const int n = nlp.num_variables();
  const int m = nlp.num_constraints();
  if (w.size() != n)
    throw std::invalid_argument("measure_kkt: w has " + std::to_string(w.size()) + " entries, the NLP '" +
                                nlp.name() + "' has " + std::to_string(n) + " variables");
  if (lambda && lambda->size() != m)
    throw std::invalid_argument("measure_kkt: lambda has " + std::to_string(lambda->size()) +
                                " entries, the NLP '" + nlp.name() + "' has " + std::to_string(m) + " constraints");

  KktMeasure out;
  out.lambda = Vec::Zero(m);
  out.z_l = Vec::Zero(n);
  out.z_u = Vec::Zero(n);
  if (!w.allFinite()) {
    set_all_infinite(&out, true, true, "w has non-finite entries");
    return out;
  }
  PointData d;
  if (!evaluate_point(nlp, w, options.active_tol, d, out)) return out;
  if (lambda) {
    out.lambda = *lambda;
  } else if (!least_squares_multipliers(d, options, out)) {
    return out;
  }
  stationarity(d, lambda != nullptr, options, out);
  complementarity(d, w, out);
  if (!std::isfinite(out.dual_inf)) set_all_infinite(&out, false, true, "the stationarity residual is not finite");
  return out;
}

}  // namespace tb
