// Iteration data of the sqp backend: the NLP's bounds and their classification, Ipopt's gradient-based
// scaling, the current iterate (w, lambda, z) and its evaluations, and the KKT error measured on them.
//
// Everything here is on the scaled NLP: f~ = s_f f, c~_j = s_j c_j, multipliers lambda~_j = s_f lambda_j / s_j,
// z~ = s_f z (bounds of the rows scaled with them). The unscaled quantities follow from s_f and s_j.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/nlp/nlp.hpp"
#include "backends/nlp/solver.hpp"

namespace tb::sqp {

using Clock = std::chrono::steady_clock;

/// An evaluation that returned NaN or Inf.
struct EvalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A problem or warm start this backend rejects (status kInvalidInput).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// KKT error of a primal-dual point, measured as Ipopt measures it (see backends/sqp/sqp_solver.hpp).
struct KktError {
  double primal = 0;           ///< max constraint violation (unscaled)
  double dual = 0;             ///< ||grad f + J^T lambda - z_l + z_u||_inf over non-fixed variables (unscaled)
  double compl_ = 0;           ///< max complementarity (unscaled)
  double dual_scaled = 0;      ///< NLP-scaled stationarity (what Ipopt prints as inf_du)
  double error_scaled = 0;     ///< Ipopt's E_0 on the scaled NLP
};

/// First-order optimality of the infeasibility problem min theta(w) over the variable bounds (theta: l1
/// row violation), measured at w: theta's subgradient J^T y with y_j = +-1 on the violated rows, in [-1, 1]
/// on the others, balanced by bound multipliers (Byrd, Curtis & Nocedal 2010, "Infeasibility detection and
/// SQP methods for nonlinear optimization", eq. 2.4).
struct InfeasibilityError {
  double stationarity = 0;     ///< ||J^T y - z_l + z_u||_inf over non-fixed variables (scaled NLP)
  double complementarity = 0;  ///< max of |y_j| times the slack of a non-violated row, z times the bound's slack
  double subgradient = 0;      ///< ||J^T y||_inf: the size stationarity is measured against
};

/// The iterate and the problem data every part of the iteration reads. Evaluations throw EvalError
/// on NaN / Inf.
struct SqpIterate {
  explicit SqpIterate(Nlp& problem) : nlp(problem) {}

  /// Sizes, bounds and their classification. Returns an empty string, or why the problem is invalid.
  std::string read_problem();
  /// The start point (options.w0, else the NLP's) clipped into the bounds, and the warm-start
  /// multipliers; throws InputError on a warm start of the wrong size.
  void start(const SolverOptions& so);
  /// f, c, grad f and J at the start point, then the scaling: from here on everything is scaled.
  void evaluate_start(double max_gradient);

  double eval_f(const Eigen::VectorXd& x);
  void eval_c(const Eigen::VectorXd& x, Eigen::VectorXd& cx);
  /// g and the Jacobian values at x.
  void eval_first(const Eigen::VectorXd& x);
  /// theta: l1 violation of the (scaled) row bounds.
  double violation(const Eigen::VectorXd& cx) const;
  /// max violation of the unscaled row bounds.
  double unscaled_max_violation(const Eigen::VectorXd& cx) const;
  void jt_times(const Eigen::VectorXd& v, Eigen::VectorXd& out) const;  ///< out = J^T v
  void j_times(const Eigen::VectorXd& v, Eigen::VectorXd& out) const;   ///< out = J v
  void clip(Eigen::VectorXd& x) const;  ///< into the variable bounds
  /// The infeasibility problem's optimality error at w with row multipliers y (the feasibility QP's, whose
  /// elastic weight 1 bounds them by 1) and bound multipliers z_l, z_u; y_hat: y as measured (the
  /// violation's sign on rows violated by more than row_tol, clipped to [-1, 1] elsewhere: a row met to
  /// row_tol is at its kink, where any y in [-1, 1] is a subgradient).
  InfeasibilityError measure_infeasibility(const Eigen::VectorXd& y, const Eigen::VectorXd& z_l,
                                           const Eigen::VectorXd& z_u, double row_tol, Eigen::VectorXd& y_hat) const;
  /// KKT error at (w, lambda, z) with Ipopt's s_max.
  KktError measure(double s_max) const;

  Nlp& nlp;
  int n = 0, m = 0;
  Eigen::VectorXd wl, wu, gl, gu;  ///< variable bounds, row bounds (scaled)
  std::vector<char> fixed, free_row;
  int nz_bounds = 0;  ///< finite bounds of non-fixed variables
  int nv_bounds = 0;  ///< finite bounds of inequality rows
  Eigen::VectorXd w, lambda, zl, zu;  ///< the iterate
  Eigen::VectorXd g, c, jv;           ///< grad f, c and the Jacobian values at w
  double f = 0;
  double sf = 1;       ///< objective scaling
  Eigen::VectorXd sc;  ///< row scaling

 private:
  void compute_scaling(double max_gradient);
};

}  // namespace tb::sqp
