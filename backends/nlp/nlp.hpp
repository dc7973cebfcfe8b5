// The NLP contract every backend consumes (in the spirit of Ipopt's TNLP): dimensions, bounds and
// sparsity once, then values many times. Nothing here knows about robots.
//
//   min f(w)  s.t.  g_l <= c(w) <= g_u,  w_l <= w <= w_u
//
// Equality constraints have g_l == g_u. Infinite bounds are +-std::numeric_limits<double>::infinity().
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace tb {

struct StageLayout;  // backends/nlp/stage_view.hpp

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Fixed sparsity pattern in triplet form (0-based row and column indices).
struct Sparsity {
  std::vector<int> rows;
  std::vector<int> cols;
  int nnz() const { return static_cast<int>(rows.size()); }
};

// Products with a matrix given as a pattern and its values (duplicates add up), shared by the backends.
/// y += A x.
inline void add_times(const Sparsity& p, const double* v, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  for (int k = 0; k < p.nnz(); ++k) y(p.rows[k]) += v[k] * x(p.cols[k]);
}
/// y += A^T x.
inline void add_transpose_times(const Sparsity& p, const double* v, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  for (int k = 0; k < p.nnz(); ++k) y(p.cols[k]) += v[k] * x(p.rows[k]);
}
/// y += H x, H symmetric with its lower triangle in p (the convention of hessian_sparsity()).
inline void add_symmetric_times(const Sparsity& p, const double* v, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  for (int k = 0; k < p.nnz(); ++k) {
    const int r = p.rows[k], c = p.cols[k];
    y(r) += v[k] * x(c);
    if (r != c) y(c) += v[k] * x(r);
  }
}

using VecRef = Eigen::Ref<Eigen::VectorXd>;
using CVecRef = Eigen::Ref<const Eigen::VectorXd>;

class Nlp {
 public:
  virtual ~Nlp() = default;
  virtual std::string name() const = 0;

  // ---- structure, asked once ----
  virtual int num_variables() const = 0;
  virtual int num_constraints() const = 0;
  /// Variable bounds w_l, w_u and constraint bounds g_l, g_u (sizes n and m).
  virtual void bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const = 0;
  /// The start point the problem proposes (a backend's warm start may override it).
  virtual void initial_point(VecRef w0) const = 0;
  /// Jacobian of c: the pattern of its nonzeros (fixed).
  virtual const Sparsity& jacobian_sparsity() const = 0;
  /// Hessian of the Lagrangian: lower triangle (row >= col) of its nonzeros (fixed).
  virtual const Sparsity& hessian_sparsity() const = 0;
  /// False when hessian_values() is not available (e.g. CVODES gives no second derivatives):
  /// backends then use a quasi-Newton Hessian.
  virtual bool has_exact_hessian() const = 0;
  /// The optional stage-wise view of the rows and variables (backends/nlp/stage_view.hpp), or nullptr:
  /// index sets over the same values, for a backend that exploits the stage structure.
  virtual const StageLayout* stage_layout() const { return nullptr; }

  // ---- values, asked many times ----
  virtual double objective(CVecRef w) = 0;
  virtual void gradient(CVecRef w, VecRef grad) = 0;
  virtual void constraints(CVecRef w, VecRef c) = 0;
  /// Values in the order of jacobian_sparsity().
  virtual void jacobian_values(CVecRef w, VecRef values) = 0;
  /// Values of sigma * grad^2 f + sum_j lambda_j grad^2 c_j in the order of hessian_sparsity().
  virtual void hessian_values(CVecRef w, double sigma, CVecRef lambda, VecRef values) = 0;
};

}  // namespace tb
