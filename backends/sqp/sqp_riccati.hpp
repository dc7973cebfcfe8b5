// The interior-point QP's Newton matrix K = [s H + diag(dx), A^T; A, -diag(dy)] (backends/sqp/sqp_kkt.hpp)
// factored by a backward Riccati recursion over the stages of a StageLayout (backends/nlp/stage_view.hpp)
// instead of a general sparse LDL^T. Same matrix, same contract (KktSolver), other linear algebra.
//
// With the dynamics rows of stage k normalized by their diagonal coefficient e on x_{k+1}
// (x_{k+1} = F_k z_k + r_k + D_k lambda_k, z_k = (x_k, u_k), lambda scaled by e), the tail of the
// stages after k reduces to lambda_k + P_{k+1} x_{k+1} = p_{k+1}. Eliminating x_{k+1} and lambda_k gives
//   P~ = (I + P D)^{-1} P = D^{-1} - D^{-1} G^{-1} D^{-1},   G = P + D^{-1} (Cholesky factor L),
// with (I + P D)^{-1} = D^{-1} G^{-1}: exact for any D > 0, and G is the pivot of x_{k+1} in the
// elimination (the LDL^T's dual-first order eliminates the same). The form P - W^T W with
// W = L^{-1} D^{1/2} P, L L^T = I + D^{1/2} P D^{1/2}, was tried first: its rounding is of the order
// eps |P|, and P carries the barrier terms of active bounds (1e16 near a QP's solution), which left the
// refinement short of the QP's tolerance (27 interior-point iterations instead of 19 on paper-a2's
// first QP); through G the rounding is of the order eps |D^{-1}|, which the tiny D of equality rows makes
// large (a wrong inertia verdict on paper-a2). So where P has a Cholesky factor L_P, P~ = Y^T Y with
// Y = R^{-1} L_P^T, R R^T = I + L_P^T D L_P: a product, accurate in both regimes; the G form otherwise.
// G and G^{-1} serve the solves either way. The path rows
// (inequalities, -D_j their diagonal weight) condense into the stage: C^T D^{-1} C. Then
//   M_k = s H_k + diag(dx) + C_k^T D_c^{-1} C_k + F_k^T P~ F_k,   u eliminated by the Cholesky factor of M_uu,
//   P_k = M_xx - Y_u^T Y_u, Y_u = L_uu^{-1} M_ux,   down to P_0 (Cholesky factor: x_0).
// An extra row whose entries all lie in one stage is condensed there like a path row. The others
// (coupling stages) are bordered: S_e = D_e + E K_s^{-1} E^T (one stage solve per extra row and
// factorization) and its Cholesky factor.
//
// Inertia: K has inertia (n, m, 0) exactly when s H + A^T D^{-1} A is positive definite, i.e. when every
// pivot block of this elimination is: G of every stage, M_uu of every stage and P_0 (and then K_s,
// the matrix without the bordered rows, has the right inertia), and S_e. A failed Cholesky factorization
// reports a wrong inertia, and the caller raises delta as with the LDL. With bordered rows the test is
// sufficient, not necessary: where the bordered rows alone remove a negative curvature (K right, K_s
// not) it reports a wrong inertia, so the caller regularizes more than the LDL would. The transcription
// has no such rows (its event rows depend on one knot each).
//
// Decoupled directions (fixed variables, free rows) are as in SparseKkt: diagonal +1 / -1, no coupling.
// A dynamics row whose x_{k+1} component is fixed has no coupling left to x_{k+1}: it becomes a path row
// of stage k. analyze() refuses (returns false with the reason) layouts the recursion does not cover:
// a free dynamics row, a dynamics row without its x_{k+1} entry, entries outside the stage blocks.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <string>
#include <vector>

#include "backends/nlp/stage_view.hpp"
#include "backends/sqp/sqp_kkt.hpp"

namespace tb::sqp {

class RiccatiKkt final : public KktSolver {
 public:
  /// Maps the patterns onto the stage blocks of `layout`; false (and *why, if given) when the layout
  /// does not fit them or the recursion.
  bool analyze(int n, int m, const Sparsity& hess, const Sparsity& jac, const std::vector<char>& var_fixed,
               const std::vector<char>& row_free, const StageLayout& layout, std::string* why = nullptr);

  void set_values(const double* hess_values, double hess_scale, const double* jac_values) override;
  bool factor(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, Inertia* inertia) override;
  void solve(Eigen::VectorXd& x) override;
  void multiply(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, const Eigen::VectorXd& x,
                Eigen::VectorXd& y) const override;
  /// Smallest squared diagonal entry of the Cholesky factors relative to the largest.
  double min_pivot_ratio() const override { return min_pivot_ratio_; }
  std::string describe() const override {
    return "Riccati " + std::to_string(num_stages()) + " stages, " + std::to_string(num_extra_rows()) + " extra rows";
  }

  int num_stages() const { return static_cast<int>(st_.size()); }
  int num_extra_rows() const { return static_cast<int>(extra_.size()); }

 private:
  using Mat = Eigen::MatrixXd;
  using Vec = Eigen::VectorXd;
  struct Stage {
    int nx = 0, nu = 0, nz = 0, ns = 0;
    int kernel = 0;           // the fixed-size kernel that fits the stage's sizes (sqp_riccati.cpp), 0: dynamic
    std::vector<int> var;     // w index of z_k = (x_k, u_k), in that order
    int var0 = -1;            // var[0] where var is contiguous (var[a] = var0 + a), else -1
    std::vector<int> dyn;     // dynamics rows kept (their x_{k+1} component not fixed)
    std::vector<int> comp;    // their component of x_{k+1}
    bool comp_all = false;    // comp is 0, 1, ..., nx_{k+1} - 1 (every component kept, in order)
    std::vector<int> path;    // path rows (not free), with the dynamics rows of fixed components
    std::vector<char> fixed;  // per z entry
    // values
    Mat H;                    // s H_k (base)
    Mat F;                    // -G / e (ns x nz)
    Vec e;                    // coefficient of x_{k+1}[comp] in each kept dynamics row
    Vec einv;                 // 1 / e
    Mat Ct;                   // path rows, transposed (nz x np): one contiguous column per row
    // factorization (Cholesky factors as their lower triangles)
    Vec dinv;                 // D^{-1} of the normalized dynamics rows (D = dy / e^2)
    Vec lg;                   // the diagonal of the Cholesky factor of the pivot G = P_{k+1} + D^{-1}
    Mat Ps;                   // P_{k+1} on the kept components
    Mat W;                    // G^{-1}
    Mat Pt;                   // P~
    Mat M;                    // the stage's reduced Hessian
    Mat Luu;                  // of M_uu
    Mat Muinv;                // M_uu^{-1}
    Mat K;                    // M_uu^{-1} M_ux
    Mat P;                    // the value function's Hessian at x_k
    Mat L0;                   // of P (stage 0 only)
    Vec w;                    // 1 / D of the path rows
    // solve workspace
    Vec tu, p, z, lam, ps;
  };
  template <int NX, int NU, int NS>
  friend struct RiccatiStageKernel;
  struct HessEntry { int stage = -1, a = 0, b = 0; };
  struct JacEntry { int kind = -1, stage = 0, row = 0, col = 0; };  // kind: 0 F, 1 e, 2 C, 3 E; -1 dropped

  void solve_stages(Vec& x);   // K_s^{-1} on the stage rows (extra rows' entries left as they are)
  bool chol(Eigen::LLT<Mat>& llt, const Mat& A);
  template <class V>
  void track_pivots(const V& d) {  // d: the diagonal of a Cholesky factor
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      pmin_ = std::min(pmin_, d(i) * d(i));
      pmax_ = std::max(pmax_, d(i) * d(i));
    }
  }

  int n_ = 0, m_ = 0;
  std::vector<Stage> st_;
  std::vector<int> extra_;      // extra rows (not free)
  std::vector<int> free_rows_;  // all free rows
  std::vector<int> fixed_vars_;
  std::vector<HessEntry> hmap_;
  std::vector<JacEntry> jmap_;
  std::vector<int> path_pos_;   // per row: its index in its stage's path list (-1 otherwise)
  std::vector<char> decoupled_; // per K index
  Mat E_;                       // extra rows (ne x n)
  Mat X_;                       // K_s^{-1} [E^T; 0] ((n + m) x ne)
  Eigen::LLT<Mat> Le_;          // of S_e
  Vec dy_;                      // the last factorization's D (for the solves)
  Vec v0_;                      // solve(): the right-hand side at the extra rows, then the free rows
  double min_pivot_ratio_ = 0, pmin_ = 0, pmax_ = 0;
};

}  // namespace tb::sqp
