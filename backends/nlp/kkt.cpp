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
// rounds are needed). Each round solves the normal equations restricted to the free set P with one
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
        bool added = false;
        for (int k = 0; k < p; ++k)
          if (!in_p[k] && descent(k) > threshold && descent(k) > 0) in_p[k] = 1, added = true;
        if (!added) break;
        continue;
      }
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

  Vec w_l(n), w_u(n), g_l(m), g_u(m);
  nlp.bounds(w_l, w_u, g_l, g_u);
  const double atol = options.active_tol;

  // ---- primal infeasibility (absolute) ----
  for (int i = 0; i < n; ++i)
    out.bound_violation = std::max({out.bound_violation, w_l(i) - w(i), w(i) - w_u(i)});
  Vec c(m), grad(n);
  const Sparsity& sp = nlp.jacobian_sparsity();
  Vec jac(sp.nnz());
  bool have_c = false;
  try {
    nlp.constraints(w, c);
    if (!c.allFinite()) {
      set_all_infinite(&out, true, true, "the constraints are not finite at w");
      return out;
    }
    have_c = true;
    double cv = 0;
    for (int j = 0; j < m; ++j) cv = std::max({cv, g_l(j) - c(j), c(j) - g_u(j)});
    out.primal_inf = std::max(out.bound_violation, cv);
    nlp.gradient(w, grad);
    nlp.jacobian_values(w, jac);
  } catch (const std::exception& e) {
    set_all_infinite(&out, !have_c, true, std::string("the NLP threw at w: ") + e.what());
    return out;
  }
  if (!grad.allFinite() || !jac.allFinite()) {
    set_all_infinite(&out, false, true, "the gradient or the Jacobian is not finite at w");
    return out;
  }

  // J (m x n), duplicates summed as in Ipopt's triplet convention
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(sp.nnz()));
  for (int k = 0; k < sp.nnz(); ++k) trip.emplace_back(sp.rows[k], sp.cols[k], jac(k));
  Eigen::SparseMatrix<double, Eigen::RowMajor> J(m, n);
  J.setFromTriplets(trip.begin(), trip.end());

  // ---- activity ----
  std::vector<char> fixed(n, 0), act_lo(n, 0), act_up(n, 0);
  for (int i = 0; i < n; ++i) {
    fixed[i] = w_l(i) == w_u(i);
    act_lo[i] = fixed[i] || near_lower(w(i), w_l(i), atol);
    act_up[i] = fixed[i] || near_upper(w(i), w_u(i), atol);
  }

  if (lambda) {
    out.lambda = *lambda;
  } else {
    // ---- least-squares multipliers ----
    std::vector<Column> cols;
    for (int j = 0; j < m; ++j) {
      const bool eq = g_l(j) == g_u(j);
      const bool lo = near_lower(c(j), g_l(j), atol), up = near_upper(c(j), g_u(j), atol);
      if (!eq && !lo && !up) continue;
      ++out.active_constraints;
      const double norm = J.row(j).norm();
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
      if (!act_lo[i] && !act_up[i]) continue;
      ++out.active_bounds;
      Column col;
      col.index = i;
      col.is_signed = act_lo[i] != act_up[i];
      col.orient = (col.is_signed && act_lo[i]) ? -1 : 1;
      cols.push_back(col);
    }
    const int p = static_cast<int>(cols.size());
    if (p > 0) {
      std::vector<Eigen::Triplet<double>> mt;
      mt.reserve(static_cast<size_t>(J.nonZeros()) + static_cast<size_t>(n));
      std::vector<char> is_signed(p);
      for (int k = 0; k < p; ++k) {
        const Column& col = cols[k];
        is_signed[k] = col.is_signed;
        if (col.is_constraint) {
          for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(J, col.index); it; ++it)
            mt.emplace_back(static_cast<int>(it.col()), k, col.orient * col.scale * it.value());
        } else {
          mt.emplace_back(col.index, k, col.orient);
        }
      }
      SpMat Mh(n, p);
      Mh.setFromTriplets(mt.begin(), mt.end());
      SignedLeastSquares ls(Mh, grad, std::move(is_signed), options.ls_regularization);
      Vec y;
      if (!ls.run(std::max(1, options.max_ls_rounds), &y, &out.ls_rounds)) {
        set_all_infinite(&out, false, true, "the least-squares multipliers could not be computed");
        return out;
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
    }
  }

  // ---- stationarity: r = grad f + J^T lambda - z_l + z_u ----
  Vec r = grad + J.transpose() * out.lambda;
  if (lambda) {
    // bound multipliers from the residual on the active bounds
    for (int i = 0; i < n; ++i) {
      if (act_lo[i]) out.z_l(i) = std::max(r(i), 0.0);
      if (act_up[i]) out.z_u(i) = std::max(-r(i), 0.0);
    }
  }
  r += out.z_u - out.z_l;
  double sum = out.lambda.lpNorm<1>();
  int count = m;
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) continue;  // Ipopt's make_parameter: fixed variables leave the problem
    out.dual_inf_unscaled = std::max(out.dual_inf_unscaled, std::abs(r(i)));
    sum += out.z_l(i) + out.z_u(i);
    ++count;
  }
  // Ipopt implementation paper, eq. (5): large multipliers (degenerate problems) relax the test.
  out.s_d = count > 0 ? std::max(options.s_max, sum / count) / options.s_max : 1.0;
  out.dual_inf = out.dual_inf_unscaled / out.s_d;

  // ---- complementarity ----
  for (int j = 0; j < m; ++j) {
    if (g_l(j) == g_u(j)) continue;
    const double l = out.lambda(j);
    if (l > 0 && std::isfinite(g_u(j)))
      out.complementarity = std::max(out.complementarity, l * std::abs(g_u(j) - c(j)));
    if (l < 0 && std::isfinite(g_l(j)))
      out.complementarity = std::max(out.complementarity, -l * std::abs(c(j) - g_l(j)));
  }
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) continue;
    if (out.z_l(i) > 0 && std::isfinite(w_l(i)))
      out.complementarity = std::max(out.complementarity, out.z_l(i) * std::abs(w(i) - w_l(i)));
    if (out.z_u(i) > 0 && std::isfinite(w_u(i)))
      out.complementarity = std::max(out.complementarity, out.z_u(i) * std::abs(w_u(i) - w(i)));
  }
  if (!std::isfinite(out.dual_inf)) set_all_infinite(&out, false, true, "the stationarity residual is not finite");
  return out;
}

}  // namespace tb
