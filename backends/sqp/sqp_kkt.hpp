// The sparse symmetric KKT matrix of the sqp backend and its LDL^T factorization (SuiteSparse LDL,
// ordering by AMD or CAMD), used by the interior-point QP solver (backends/sqp/sqp_qp.hpp).
//
//   K = [ s H + diag(dx)      A^T      ]      (n primal rows, m constraint rows)
//       [      A          -diag(dy)    ]
//
// The pattern of H (lower triangle, triplets, duplicates allowed) and A (triplets) is fixed for the
// life of one NLP, so the ordering and the symbolic factorization are computed once (analyze()) and
// every factor() is numeric only, into preallocated arrays (no allocation per QP iteration).
//
// SuiteSparse's LDL does not pivot. The inertia of K is that of D (Sylvester's law), so a factor()
// also tells whether H is positive definite on the null space of A in the sense needed by the QP
// (inertia (n, m, 0)); the caller regularizes until it is. With the default dual-first ordering
// (CAMD, constraint rows eliminated before primal rows) the first m pivots are exactly -dy and the
// rest is the Cholesky factorization of s H + diag(dx) + A^T diag(dy)^{-1} A, which is positive
// definite exactly when the inertia is right: each pivot then has a known sign and the factorization
// is as stable as a Cholesky factorization (Vanderbei's quasi-definite argument), while the fill is
// that of H + A^T A, block banded for multiple shooting.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "backends/nlp/nlp.hpp"

namespace tb::sqp {

enum class KktOrdering {
  kDualFirst,  ///< CAMD with every constraint row before every primal row (default; see above)
  kAmd,        ///< unconstrained AMD on the whole pattern (less fill, no pivot-sign guarantee)
};

struct Inertia {
  int positive = 0, negative = 0, zero = 0;
};

/// The linear algebra of the interior-point QP: K above with given diagonals, factored once per
/// Newton matrix and solved several times. Two implementations: SparseKkt (sparse LDL^T of any pattern)
/// and RiccatiKkt (backends/sqp/sqp_riccati.hpp, a recursion over the stages of a StageLayout).
class KktSolver {
 public:
  virtual ~KktSolver() = default;
  /// Sets the base values: hess_scale * H (values in the order of the hess pattern) and A.
  virtual void set_values(const double* hess_values, double hess_scale, const double* jac_values) = 0;
  /// Numeric factorization of K with diagonal dx (size n, added to s H) and dy (size m, K's (2,2)
  /// block is -diag(dy)). Returns false if it broke down (a zero or non-finite pivot); fills *inertia,
  /// which is (n, m, 0) exactly when the regularization is sufficient.
  virtual bool factor(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, Inertia* inertia) = 0;
  /// x <- K^{-1} x with the last factorization (x has size n + m).
  virtual void solve(Eigen::VectorXd& x) = 0;
  /// y = K x with the base values and the given diagonals (for iterative refinement).
  virtual void multiply(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, const Eigen::VectorXd& x,
                        Eigen::VectorXd& y) const = 0;
  /// Smallest pivot of the last factorization relative to the largest (diagnostics).
  virtual double min_pivot_ratio() const = 0;
  /// One phrase for the summary: the method and its size.
  virtual std::string describe() const = 0;
  /// Seconds spent in factor() and solve() since construction, and their counts.
  double seconds() const { return seconds_; }
  long factorizations() const { return factorizations_; }
  long solves() const { return solves_; }

 protected:
  double seconds_ = 0;
  long factorizations_ = 0, solves_ = 0;
};

class SparseKkt final : public KktSolver {
 public:
  /// Builds the pattern, the ordering and the symbolic factorization.
  /// hess: lower-triangle pattern of H over n variables; jac: pattern of A (m x n).
  /// var_fixed[i] / row_free[j] (size n / m, may be empty) mark rows and columns that are decoupled:
  /// their off-diagonal entries are held at zero and the diagonal is +1 (variables) or -1 (rows).
  void analyze(int n, int m, const Sparsity& hess, const Sparsity& jac, const std::vector<char>& var_fixed,
               const std::vector<char>& row_free, KktOrdering ordering = KktOrdering::kDualFirst);

  void set_values(const double* hess_values, double hess_scale, const double* jac_values) override;
  /// Returns false if a pivot is exactly zero or not finite.
  bool factor(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, Inertia* inertia) override;
  void solve(Eigen::VectorXd& x) override;
  void multiply(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, const Eigen::VectorXd& x,
                Eigen::VectorXd& y) const override;

  int dim() const { return N_; }
  int nnz_K() const { return static_cast<int>(Ai_.size()); }
  int nnz_L() const { return Lp_.empty() ? 0 : Lp_[N_]; }
  /// Smallest |D_k| of the last factorization, relative to the largest.
  double min_pivot_ratio() const override { return min_pivot_ratio_; }
  std::string describe() const override {
    return "LDL nnz(K) " + std::to_string(nnz_K()) + ", nnz(L) " + std::to_string(nnz_L());
  }

 private:
  int n_ = 0, m_ = 0, N_ = 0;
  // permuted upper triangle of K in CSC form
  std::vector<int> Ap_, Ai_;
  std::vector<double> Ax0_, Ax_;
  std::vector<int> P_, Pinv_;
  std::vector<int> hess_pos_, jac_pos_, diag_pos_;  // position in Ax of each source entry (-1: dropped)
  std::vector<double> diag_fixed_;  // +1 / -1 for decoupled indices, else 0 (by original index)
  std::vector<char> decoupled_;
  // LDL
  std::vector<int> Lp_, Parent_, Lnz_, Li_, Pattern_, Flag_;
  std::vector<double> Lx_, D_, Y_;
  Eigen::VectorXd work_;
  mutable Eigen::VectorXd xp_, yp_;  // multiply(): x and K x in the permuted order
  double min_pivot_ratio_ = 0;
};

}  // namespace tb::sqp
