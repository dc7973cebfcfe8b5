// The QP subproblem of the sqp backend and its primal-dual interior-point solver (Mehrotra
// predictor-corrector), on the fixed sparsity pattern of backends/sqp/sqp_kkt.hpp.
//
// The QP is the elastic (l1-penalized, Fletcher's Sl1QP) form of the SQP step problem, so it always
// has a solution, even where the linearized constraints are inconsistent:
//
//   min  sigma (g^T d + 1/2 d^T (H + delta I) d) + nu sum_j (p_j + n_j)
//   s.t. r_l <= c + A d + p - n <= r_u,   d_l <= d <= d_u,   p, n >= 0.
//
// The elastic variables p, n and the slacks of the inequality rows are eliminated from every Newton
// system, which leaves K = [sigma H + delta I + Sigma_d, A^T; A, -D] with D_j > 0 (the elastic
// variables make the (2,2) block negative definite). delta is the inertia-controlled regularization:
// whenever a factorization does not have inertia (n, m, 0), delta is raised (Ipopt's rule) and the
// QP continues with the new Hessian, so the step it returns minimizes a convex model.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <string>
#include <vector>

#include "backends/nlp/stage_view.hpp"
#include "backends/sqp/sqp_kkt.hpp"
#include "backends/sqp/sqp_riccati.hpp"
#include "backends/sqp/sqp_qp_iterate.hpp"

namespace tb::sqp {

/// The linear algebra of the QP's Newton systems.
enum class QpLinearSolver {
  kRiccati,  ///< RiccatiKkt where the NLP offers a stage view it accepts, else kLdl
  kLdl,      ///< SparseKkt: sparse LDL^T of the whole matrix
};

/// Settings of the interior-point QP solver (defaults tuned on the suite's OCPs).
struct QpOptions {
  int max_iter = 100;          ///< interior-point iterations per QP
  double tol = 1e-10;          ///< relative tolerance on the residuals and on the complementarity
  bool jump_start = false;     ///< Mehrotra-style starting point (full affine step, then back into the interior);
                               ///< the other start is tried when a QP fails with the first
  int stall_iter = 8;          ///< consecutive steps shorter than 1e-6 that end the QP as failed (stalled)
  double bound_push = 1e-2;    ///< initial distance of d from its bounds: min(push * max(1,|b|), push * (u - l))
  double tau_min = 0.99;       ///< fraction to the boundary: max(tau_min, 1 - mu)
  int refinement_steps = 3;    ///< iterative refinement steps per solve (stops early when converged)
  /// refinement stops once |K x - b|_inf <= refinement_factor * tol * (1 + |b|_inf), two orders below the
  /// QP's tolerance (a tighter stop costs solves without changing the SQP iterates; docs/decisions.md)
  double refinement_factor = 1e-2;
  double static_reg = 1e-9;    ///< lower bound on D_j and on the diagonal of decoupled directions
  // inertia correction of the Hessian (Ipopt implementation paper, Algorithm IC)
  double delta_first = 1e-4;   ///< first nonzero delta
  double delta_min = 1e-20;    ///< smallest delta tried
  double delta_max = 1e20;     ///< largest delta before the QP gives up
  double kappa_minus = 1.0 / 3.0;  ///< delta <- kappa_minus * delta_last on a new QP
  double kappa_plus = 8.0;     ///< delta <- kappa_plus * delta while the inertia is wrong
  double kappa_plus_first = 100.0;  ///< the same, when no delta has been needed before
  int print_level = 0;         ///< > 0 prints one line per interior-point iteration
  /// Before the interior point, try the equality-constrained QP on the active set that the initial
  /// multipliers (QpData::y0, z_l0, z_u0) predict: one factorization, kept only when its point passes
  /// the interior point's optimality test (see InteriorPointQp::solve_predicted).
  bool predict_active_set = true;
  // QPs marked QpData::warm (those of an SQP given start multipliers, i.e. warm-started from a
  // neighbouring solution); the other QPs are unaffected by these three.
  /// a warm QP whose predicted face fails only by bounds or rows its point crosses or by multipliers of
  /// the wrong sign corrects the face (adds or drops those) and tries again, up to this many times (one
  /// factorization each), before the interior point
  int warm_face_repairs = 4;
  /// a warm QP's interior point starts from d = 0 and the given multipliers, each complementarity pair
  /// shifted to a product >= mu_w (InteriorPointQp::warm_point), instead of the default start (off: on
  /// paper-a2 it does not save iterations, docs/decisions.md "Warm starts of the SQP")
  bool warm_point = false;
  double warm_mu = 1e-4;       ///< mu_w = warm_mu * (1 + sigma |g|_inf)
};

/// One QP: data as seen by the SQP iteration at its current point w.
struct QpData {
  int n = 0, m = 0;
  const double* h_values = nullptr;  ///< Hessian values (order of the KKT's Hessian pattern)
  const double* a_values = nullptr;  ///< Jacobian values (order of the Jacobian pattern)
  const Sparsity* h_pattern = nullptr;
  const Sparsity* a_pattern = nullptr;
  Eigen::VectorXd h_diag;    ///< optional (size n or empty): added to the diagonal of H
  Eigen::VectorXd g;         ///< objective gradient
  Eigen::VectorXd c;         ///< constraint values
  Eigen::VectorXd r_l, r_u;  ///< row bounds (equal for equality rows; +-inf where absent)
  Eigen::VectorXd d_l, d_u;  ///< step bounds w_l - w, w_u - w (+-inf where absent)
  std::vector<char> var_fixed, row_free;  ///< decoupled variables (d = 0) and rows without bounds
  double delta_floor = 0;    ///< smallest Hessian regularization delta to use (a fallback for hard QPs)
  double sigma = 1;          ///< objective scale
  double nu = 1e4;           ///< elastic weight
  // optional initial multipliers (in the QP's scaling: multiplied by sigma), empty for none
  Eigen::VectorXd y0, z_l0, z_u0;
  /// the multipliers come from a neighbouring solution (QpOptions::warm_face_repairs, warm_point)
  bool warm = false;
};

enum class QpStatus { kOptimal, kIterationLimit, kTimeLimit, kFailed };
std::string to_string(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::kFailed;
  std::string message;
  Eigen::VectorXd d;         ///< step
  Eigen::VectorXd y;         ///< row multipliers (Ipopt sign convention; in the QP's scaling)
  Eigen::VectorXd z_l, z_u;  ///< bound multipliers of d (>= 0; in the QP's scaling)
  double delta = 0;          ///< Hessian regularization used
  int iterations = 0;
  double qp_objective = 0;   ///< g^T d + 1/2 d^T (H + delta I) d (unscaled by sigma)
  double dHd = 0;            ///< d^T (H + delta I) d
  double lin_infeasibility = 0;  ///< l1 violation of the linearized rows at d
  double max_elastic = 0;    ///< max_j elastic(j)
  /// sum_j elastic(j): the l1 violation the QP itself accepts. Unlike lin_infeasibility it does not
  /// include the residual the interior point leaves in each row (up to tol (1 + ||c||) a row).
  double elastic_l1 = 0;
  /// p_j + n_j of every row whose multiplier has reached the elastic weight, |y_j| >= nu / 2; 0 on the
  /// other rows and on free rows. Elsewhere both elastic multipliers nu -+ y_j exceed nu / 2 (up to the dual
  /// residuals), so p_j + n_j <= 4 mu_max / nu is the interior point's complementarity remainder, not a violation the QP chose: summed
  /// over thousands of rows it reached the SQP's steering threshold (1e-9) on consistent linearizations.
  Eigen::VectorXd elastic;
  bool predicted = false;    ///< solved on the predicted active set (iterations: the factorizations, 1 unless repaired)
};

/// y = M x for a fixed triplet pattern, gathered by output: each output's entries in the pattern's order,
/// so that every sum is accumulated in the order of the triplet loops of backends/nlp/nlp.hpp (the same
/// rounding), without their scattered updates of y. The values are copied into that order once per QP.
class GatherProduct {
 public:
  enum class Kind { kRows, kColumns, kSymmetric };  ///< A x, A^T x, H x (H's lower triangle in the pattern)
  void build(const Sparsity& p, int n_out, Kind kind);
  void set_values(const double* v);
  void apply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;

 private:
  std::vector<int> start_, src_, in_;  // output i: entries [start_[i], start_[i+1]), value src_[e], input in_[e]
  std::vector<double> val_;
};

class InteriorPointQp {
 public:
  /// Analyzes the pattern once per NLP. With QpLinearSolver::kRiccati and a stage layout that
  /// RiccatiKkt accepts, the Newton systems are solved by the Riccati recursion; else by the sparse LDL^T.
  void analyze(int n, int m, const Sparsity& h_pattern, const Sparsity& a_pattern, const std::vector<char>& var_fixed,
               const std::vector<char>& row_free, KktOrdering ordering, const QpOptions& options,
               QpLinearSolver linear_solver = QpLinearSolver::kLdl, const StageLayout* layout = nullptr);

  /// Solves one QP. delta_last is the last nonzero delta of earlier QPs (updated). deadline bounds the time.
  /// alternate_start: use the starting point that QpOptions::jump_start does not select.
  QpResult solve(const QpData& qp, double* delta_last, std::chrono::steady_clock::time_point deadline,
                 bool alternate_start = false);

  /// Solves K [dd; dy] = [0; -e] with the final matrix of the last solve() (second-order correction):
  /// the smallest correction in the metric of the final Newton matrix that removes the residual e of
  /// the rows that are active or equality (their D_j is tiny), leaving active bounds nearly unmoved.
  Eigen::VectorXd correction(const Eigen::VectorXd& e);

  /// The linear solver in use (after analyze()).
  const KktSolver& kkt() const { return riccati_on_ ? static_cast<const KktSolver&>(riccati_) : ldl_; }

 private:
  void matvec_h(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  void matvec_a(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  void matvec_at(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  bool solve_refined(Eigen::VectorXd& rhs);
  void classify(const QpData& qp);
  void finish(QpResult& res, const Eigen::VectorXd* p, const Eigen::VectorXd* q) const;

  // the interior point (sqp_qp.cpp: the iteration; sqp_qp_start.cpp, sqp_qp_residuals.cpp,
  // sqp_qp_newton.cpp: its parts)
  void interior_point(double* delta_last, std::chrono::steady_clock::time_point deadline, bool jump_start,
                      QpResult& res);
  bool predictor_corrector(const QpErrors& e, QpProgress& pr, QpResult& res);
  void initial_point();
  void warm_point();  // sqp_qp_warm.cpp
  void jump_start_point();
  void compute_residuals(double delta);
  double complementarity(double* mu_max) const;
  QpErrors measure() const;
  QpNext check_termination(const QpErrors& e, int it, std::chrono::steady_clock::time_point deadline,
                           QpProgress& pr, QpResult& res);
  QpNext factorize(int it, double* delta_last, QpProgress& pr, QpResult& res);
  void newton_diagonals();
  bool factor_with_inertia_correction(int it, const double* delta_last, QpProgress& pr);
  bool direction(const QpTargets& target, bool refine, double tau = 1.0, double* ap = nullptr, double* ad = nullptr);
  void reduced_rhs(const QpTargets& target);
  template <bool kCorrector>
  void reduced_rhs_for(const QpTargets& target);
  void back_substitute(const QpTargets& target, double tau, double* ap, double* ad);
  template <bool kCorrector>
  void back_substitute_for(const QpTargets& target, double tau, double* ap, double* ad);
  void print_step_limits(double tau) const;
  void update_slacks();
  double affine_complementarity(double ap, double ad) const;
  void take_step(double a);

  // the predicted active set (sqp_qp_predict.cpp)
  bool solve_predicted(QpResult* out);
  void predict_active_set(QpPredictedFace& f) const;
  bool factor_predicted(const QpPredictedFace& f);
  void predicted_rhs(QpPredictedFace& f) const;
  bool refine_predicted(QpPredictedFace& f);
  bool accept_predicted(QpPredictedFace& f, QpResult* out) const;
  bool repair_face(QpPredictedFace& f) const;

  std::vector<char> fixed_, hl_, hu_, eq_, freerow_, sl_, su_;  // classification of the current QP
  std::vector<int> fixed_idx_, free_idx_;  // the fixed variables and free rows
  Eigen::VectorXd d_lo_, d_hi_, s_lo_, s_hi_;  // take_step()'s floors of d and s (-inf / +inf: no bound)
  Eigen::VectorXd b_dl_, b_du_, b_rl_, b_ru_;  // the bounds d_l, d_u, r_l, r_u where they exist, else -inf / +inf
  Eigen::VectorXd row_ineq_, row_eq_;  // per row: 1 on inequality rows (else 0); the bound of equality rows (else 0)

  QpOptions opt_;
  SparseKkt ldl_;
  RiccatiKkt riccati_;
  bool riccati_on_ = false;
  KktSolver& lin() { return riccati_on_ ? static_cast<KktSolver&>(riccati_) : ldl_; }
  int n_ = 0, m_ = 0;
  const QpData* qp_ = nullptr;
  double gnorm_ = 0, cnorm_ = 0;  // sigma |g|_inf and |c|_inf of the current QP
  QpIterate x_, dir_, aff_, best_;  // iterate, Newton direction, affine direction, best iterate
  // slacks of x_ (update_slacks(), with the residuals): d - d_l, d_u - d, s - r_l, r_u - s where the bound
  // exists, +inf elsewhere (so that the step lengths need no test of the bound's existence); their
  // reciprocals (0 where the bound is missing) and those of the elastic variables p, q: the Newton
  // steps multiply by them, one division per pair and iterate instead of several per direction
  Eigen::VectorXd wl_, wu_, wsl_, wsu_;
  Eigen::VectorXd wl_inv_, wu_inv_, wsl_inv_, wsu_inv_, p_inv_, q_inv_;
  QpIterate z_inv_;  // the multipliers' reciprocals (zl, zu, zsl, zsu, zp, zq; finite where the pair is missing)
  int npairs_ = 0;  // complementarity pairs of the current QP
  GatherProduct h_mul_, a_mul_, at_mul_;
  QpResiduals r_;
  QpNewtonDiagonals nd_;
  Eigen::VectorXd rhs_;  // reduced Newton system's right-hand side and solution
  Eigen::VectorXd dx_, dy_, dy_true_, dx_true_, res_, rhs_copy_;
  bool have_factor_ = false;
  bool warm_ = false;  // this QP is warm (QpData::warm)
};

}  // namespace tb::sqp
