// Iteration data of the interior-point QP (backends/sqp/sqp_qp.hpp), internal to the sqp backend:
// the primal-dual iterate, its residuals, the diagonals of the reduced Newton matrix, the error
// measures of the termination test, and the counters of the iteration's fallbacks.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <utility>
#include <vector>

namespace tb::sqp {

/// Smallest slack kept, relative to max(1, |bound|): d - d_l computed in floating point stays positive.
inline constexpr double kTinySlack = 1e-14;

/// A point (or a direction) of the elastic QP: d with its bound multipliers z_l, z_u; per row the
/// multiplier y, the slack s of an inequality row with its multipliers z_sl, z_su, and the elastic
/// variables p, n (here p, q) with their multipliers z_p, z_q.
struct QpIterate {
  Eigen::VectorXd d, zl, zu;                      // size n
  Eigen::VectorXd y, s, zsl, zsu, p, q, zp, zq;  // size m

  void set_zero(int n, int m);
  void resize(int n, int m);
  /// this += a * dir, every component.
  void add_scaled(double a, const QpIterate& dir);
};

/// Residuals of the QP's optimality conditions at an iterate, and the products they are made of.
struct QpResiduals {
  Eigen::VectorXd Hd, Aty, Ad;      // H d, A^T y, A d
  Eigen::VectorXd rd;               // stationarity in d (size n)
  Eigen::VectorXd ry, rs, rp, rq;   // rows, slacks' and elastic variables' stationarity (size m)

  void resize(int n, int m);
};

/// Sigma = Z W^{-1} of the complementarity pairs, which eliminates slacks and elastic variables from
/// the Newton system: K's (1,1) block gets Sd, its (2,2) block -D with D = 1/Sp + 1/Sq + 1/Ss. The rows
/// keep the inverses, which the right-hand side and the back substitution multiply by.
struct QpNewtonDiagonals {
  Eigen::VectorXd Sd;                      // size n
  Eigen::VectorXd Ss_inv, Sp_inv, Sq_inv;  // size m; Ss_inv 0 on equality rows

  void resize(int n, int m);
};

/// The complementarity pairs w z of the QP, as they are named in a Newton step's targets.
enum class QpPair { kDLower, kDUpper, kSLower, kSUpper, kP, kQ };

/// Targets of the complementarity products in a Newton step: 0 for the affine (predictor) direction,
/// sigma mu - dw_aff dz_aff for Mehrotra's corrector (corrector_target() in sqp_qp_newton.cpp).
struct QpTargets {
  const QpIterate* aff = nullptr;  ///< affine direction; nullptr: the predictor
  double smu = 0;                  ///< centering target sigma mu
};

/// The measures of the termination test at one iterate.
struct QpErrors {
  double mu = 0, mu_max = 0;  // mean and largest complementarity product
  double ynorm = 0;           // |y|_inf
  double scale_d = 0;         // 1 + sigma |g|_inf: scale of stationarity and complementarity
  double err_d = 0, err_p = 0;
  double floor_d = 0, floor_p = 0;  // what rounding leaves of the sums in the residuals
  double ratio = 0;           // the worst test relative to its tolerance (<= 1: converged)
};

/// Counters of the interior-point iteration: regularization, the unregularized finish, stalls and the
/// best iterate so far (the answer at the attainable accuracy).
struct QpProgress {
  double delta = 0;         // delta of the current residuals
  double delta_cur = 0;     // delta of the next factorization
  double delta_before = 0;  // delta of the converged point while the unregularized finish is tried
  bool relaxed = false;     // the unregularized finish has been tried
  int relax_iter = -1;      // its iteration
  int short_steps = 0;      // consecutive steps below 1e-6
  int best_it = 0;
  double best_ratio = std::numeric_limits<double>::infinity();
  double best_delta = 0;
};

/// What the iteration does after a test.
enum class QpNext { kStep, kRestart, kStop };

/// The face of the feasible set that the initial multipliers predict, and its equality-constrained QP.
struct QpPredictedFace {
  std::vector<signed char> var_act, row_act;  // -1 lower, +1 upper, 0 inactive
  Eigen::VectorXd target;  // values of the active bounds (0 elsewhere)
  Eigen::VectorXd rhs, x;  // system for the step from target, and its solution
  Eigen::VectorXd d, y;    // the QP's point
  // what a rejected face got wrong (a warm-started QP corrects the face and tries again): bounds and rows
  // the face's point crosses, with the side (-1 lower, +1 upper), and active ones whose multiplier has
  // the wrong sign; `other`: a failure no change of the face addresses (inertia, accuracy, |y| >= nu)
  std::vector<std::pair<int, signed char>> var_add, row_add;
  std::vector<int> var_drop, row_drop;
  bool other = false;
  void clear_repairs() { var_add.clear(), row_add.clear(), var_drop.clear(), row_drop.clear(), other = false; }
};

}  // namespace tb::sqp
