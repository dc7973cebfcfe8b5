// KKT measurement of a point, by one code path for every backend (the suite's verified success and
// SLSQP's dual infeasibility come from here).
#pragma once

#include <Eigen/Core>

#include "backends/nlp.hpp"

namespace tb {

struct KktOptions {
  /// A bound or inequality counts as active (may carry a multiplier) when within this distance.
  double active_tol = 1e-6;
  /// Ipopt's s_max for scaling the dual infeasibility (Ipopt implementation paper, eq. 5).
  double s_max = 100.0;
};

struct KktMeasure {
  double primal_inf = 0;       ///< max violation of variable bounds and constraint bounds (absolute)
  double bound_violation = 0;  ///< max violation of variable bounds alone
  double dual_inf = 0;         ///< scaled stationarity ||grad f + J^T lambda - z||_inf / s_d
  double dual_inf_unscaled = 0;
  double complementarity = 0;  ///< max |multiplier * slack| over inequalities and bounds
  Eigen::VectorXd lambda;      ///< constraint multipliers used (Ipopt sign convention: grad f + J^T lambda - z_l + z_u = 0)
  Eigen::VectorXd z_l, z_u;    ///< bound multipliers used (>= 0)
};

/// Measures the KKT conditions at w. When lambda is null, least-squares multipliers are computed from w
/// alone (active set from active_tol, signs enforced), so every backend's point is judged the same way.
KktMeasure measure_kkt(Nlp& nlp, const Eigen::VectorXd& w, const Eigen::VectorXd* lambda = nullptr,
                       const KktOptions& options = {});

}  // namespace tb
