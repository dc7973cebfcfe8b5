// KKT measurement of a point, by one code path for every backend (the suite's verified success and
// SLSQP's dual infeasibility come from here).
//
// Sign convention (Ipopt's): at a KKT point of  min f  s.t.  g_l <= c(w) <= g_u,  w_l <= w <= w_u,
//   grad f(w) + J(w)^T lambda - z_l + z_u = 0,   z_l, z_u >= 0,
// lambda_j >= 0 where c_j sits at g_u, lambda_j <= 0 where it sits at g_l, free for equalities.
#pragma once

#include <Eigen/Core>
#include <string>

#include "backends/nlp/nlp.hpp"

namespace tb {

struct KktOptions {
  /// A bound or inequality side b counts as active (may carry a multiplier) when the point is within
  /// active_tol * max(1, |b|) of it or beyond it. Equalities and fixed variables (w_l == w_u) are always
  /// active. A point returned at a loose tolerance may sit farther from its active bounds (interior
  /// point slacks ~ mu / z): pass an active_tol of the order of the run's tolerance then.
  double active_tol = 1e-6;
  /// Ipopt's s_max for scaling the dual infeasibility (Ipopt implementation paper, eq. 5).
  double s_max = 100.0;
  /// Least-squares multipliers: at most this many active-set rounds (one sparse factorization each) of
  /// the sign-constrained least-squares loop; the multipliers of the last round are used. 300: with the
  /// balance rows at interval ends and at sub-points a thousand rows are active and a point may need
  /// hundreds of rounds (measured: 80 at aggressive-c1-s2's converged point with 3 sub-points, up to 234 at
  /// aggressive-c2-s2's iterates; cut at 30, that converged point read stationarity 0.24 where its own is
  /// 8e-8; docs/decisions.md).
  int max_ls_rounds = 300;
  /// Tikhonov term added to the column-scaled normal equations (unit diagonal), removed again by
  /// iterative refinement where the active columns are independent.
  double ls_regularization = 1e-10;
};

struct KktMeasure {
  double primal_inf = 0;       ///< max violation of variable bounds and constraint bounds (absolute)
  double bound_violation = 0;  ///< max violation of variable bounds alone
  /// Scaled stationarity ||grad f + J^T lambda - z_l + z_u||_inf / s_d, with Ipopt's
  /// s_d = max(s_max, (||lambda||_1 + ||z_l||_1 + ||z_u||_1) / (m + n)) / s_max (implementation paper,
  /// eq. 5). Fixed variables are treated as Ipopt does by default (make_parameter): their rows of the
  /// stationarity condition are dropped and they count neither in the sums nor in n.
  double dual_inf = 0;
  double dual_inf_unscaled = 0;  ///< the same infinity norm without the division by s_d
  double s_d = 1;                ///< the scaling used
  /// max |multiplier * slack| over inequality sides and non-fixed variable bounds (multipliers pair with
  /// the side their sign selects; a multiplier on an infinite side is not counted here).
  double complementarity = 0;
  Eigen::VectorXd lambda;      ///< constraint multipliers used (sign convention above)
  Eigen::VectorXd z_l, z_u;    ///< bound multipliers used (>= 0)
  int active_constraints = 0;  ///< constraint rows that were allowed a multiplier (equalities included)
  int active_bounds = 0;       ///< variable bounds that were allowed a multiplier (fixed variables count once)
  int ls_rounds = 0;           ///< sparse factorizations spent on least-squares multipliers (0 when given)
  /// Empty, or why the measures are +infinity: the NLP threw or returned non-finite values at w.
  std::string message;
};

/// Measures the KKT conditions at w.
///
/// lambda == nullptr: least-squares multipliers from w alone. The active set comes from active_tol; the
/// multipliers minimize ||grad f + J_A^T lambda_A - z_l + z_u||_2 subject to their signs (an NNLS-style
/// active-set loop on sparse normal equations, SimplicialLDLT with one symbolic analysis per call), so
/// every backend's point is judged the same way whatever multipliers it reports.
/// lambda given (size m): used as is; z is still estimated from the residual grad f + J^T lambda on the
/// active bounds (its positive part on an active lower bound, negative part on an active upper bound).
///
/// Throws std::invalid_argument when w or lambda has the wrong size. Never throws for what the NLP does:
/// an exception or a non-finite value from it makes the affected measures +infinity (see message).
KktMeasure measure_kkt(Nlp& nlp, const Eigen::VectorXd& w, const Eigen::VectorXd* lambda = nullptr,
                       const KktOptions& options = {});

}  // namespace tb
