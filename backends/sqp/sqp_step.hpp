// Step computation of the sqp backend: the QP model at the current iterate (exact Lagrangian Hessian,
// or block BFGS, backends/sqp/sqp_bfgs.hpp) and the calls into the interior-point QP solver, for the
// elastic QP of the step and for the feasibility QP (the violation alone, with a proximal term).
#pragma once

#include <Eigen/Core>

#include "backends/nlp/solver.hpp"
#include "backends/sqp/sqp_bfgs.hpp"
#include "backends/sqp/sqp_iterate.hpp"
#include "backends/sqp/sqp_qp.hpp"
#include "backends/sqp/sqp_solver.hpp"

namespace tb::sqp {

class StepComputation {
 public:
  /// Counters for the summary's message.
  struct Stats {
    long qp_solves = 0, qp_predicted = 0;  ///< QPs solved, of them on the predicted active set
    long qp_iterations = 0, qp_retries = 0;
    long zeroed = 0;   ///< multipliers dropped from the Hessian
    double t_qp = 0;   ///< seconds in the QP solver
  };

  /// Chooses the Hessian (exact when asked for and available, else BFGS) and analyzes the QP's pattern,
  /// once per NLP; throws InputError on a malformed Jacobian pattern.
  void setup(const SqpIterate& it, const SolverOptions& so, const SqpOptions& o, Clock::time_point deadline);
  bool exact() const { return exact_; }

  /// Evaluates the exact Hessian at the iterate (nothing for BFGS, which is updated on acceptance).
  void evaluate_hessian(const SqpIterate& it);
  /// The QP's data at the iterate: the step's model, or the feasibility model.
  void set_model(const SqpIterate& it, bool feasibility);
  /// The elastic QP with weight nu_qp (objective scaled down when nu_qp exceeds nu_ref), with the
  /// solver's fallbacks; multipliers come back unscaled.
  QpResult solve_qp(const SqpIterate& it, double nu_qp, double nu_ref);
  /// Best achievable linearized violation: the QP of the violation alone with a proximal term.
  QpResult solve_feasibility(const SqpIterate& it);
  /// Second-order correction for the row residual e with the last QP's final Newton matrix.
  Eigen::VectorXd correction(const Eigen::VectorXd& e) { return qp_solver_.correction(e); }

  /// BFGS: grad L at the iterate about to be left (the new multipliers).
  void before_move(const SqpIterate& it);
  /// BFGS: the update with the step taken and the gradient difference of the Lagrangian.
  void after_move(const SqpIterate& it, const Eigen::VectorXd& step);

  double delta_last() const { return delta_last_; }
  const Stats& stats() const { return stats_; }
  const KktSolver& kkt() const { return qp_solver_.kkt(); }

 private:
  const SqpOptions* o_ = nullptr;
  Clock::time_point deadline_;
  bool exact_ = true;
  bool warm_ = false;  // the solve was given start multipliers
  BlockBfgs bfgs_;
  InteriorPointQp qp_solver_;
  QpData qp_;
  Eigen::VectorXd hv_;         // exact Hessian values
  Eigen::VectorXd zero_h_;     // Hessian values of the feasibility QP
  Eigen::VectorXd lambda_h_;   // multipliers passed to the Hessian
  Eigen::VectorXd grad_l_old_, grad_l_;
  double delta_last_ = 0;
  Stats stats_;
};

}  // namespace tb::sqp
