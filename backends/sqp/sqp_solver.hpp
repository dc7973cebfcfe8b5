// The custom sparse SQP backend ("sqp"): line-search SQP on an l1 exact-penalty merit function.
//
// Per iteration at (w, lambda, z):
//  1. Termination on the KKT conditions measured as Ipopt measures them (implementation paper,
//     eq. 5-6): gradient-based NLP scaling (factors at the start point, max gradient 100), scaled
//     dual infeasibility over s_d, scaled primal infeasibility and complementarity over s_c all <= tol,
//     and the unscaled primal infeasibility <= primal_tol(), unscaled dual infeasibility and
//     complementarity <= s_max * tol (what the ipopt backend sets as dual_inf_tol, compl_inf_tol).
//  2. The QP model: exact Hessian of the Lagrangian (or block-diagonal damped BFGS,
//     backends/sqp/sqp_bfgs.hpp, for HessianMode::kQuasiNewton or when the NLP has no Hessian), plus
//     delta I from the inertia correction inside the QP solver (backends/sqp/sqp_qp.hpp).
//  3. The QP: elastic (Sl1QP) form, solved by a primal-dual interior-point method whose Newton
//     systems are solved by a Riccati recursion over the stages where the NLP offers a stage view
//     (Nlp::stage_layout(), backends/sqp/sqp_riccati.hpp), else (or with qp_linear_solver = "ldl") by
//     sparse LDL^T factorizations (SuiteSparse LDL, CAMD ordering computed once per NLP).
//     The elastic weight is nu_qp = max(nu_qp_factor * max(1, ||grad f||_inf), 10 ||lambda||_inf),
//     so the elastic variables stay at zero wherever the linearized constraints can be met. Where
//     they cannot and the step leaves more than steering_fraction (0.1) of theta in the elastic
//     variables (steering, after Byrd, Nocedal & Waltz 2008): the best achievable linearized
//     violation m_inf is computed (the QP of the violation alone with a proximal term), nu_qp is
//     raised x10 (up to 3 times) until the step achieves a tenth of the reduction theta - m_inf, and
//     failing that the feasibility step is taken. m_inf = theta > max(primal_tol, 1e-12) means a
//     stationary point of the infeasibility: kInfeasible. nu_qp <= 1e10 nu_ref (kPenaltyRange); three
//     steered iterations in a row with m_inf > theta / 2, or a weight at that bound, start the
//     restoration (4.), which decides between a feasible point and kInfeasible. Whether a row is violated by the step is read from its elastic
//     variables where its multiplier has reached the weight (|y_j| >= nu_qp / 2, QpResult::elastic), not from
//     the linearized row's value, which also holds the interior point's residual.
//     Each QP is first tried on the active set its initial multipliers (the last QP's) predict: one
//     factorization, kept only when it passes the QP's own optimality test (QpOptions::predict_active_set).
//     In a solve given start multipliers (a warm start from a neighbouring solution) a rejected face is
//     repaired, crossed bounds and rows added and wrong-signed multipliers dropped, up to
//     QpOptions::warm_face_repairs times before the interior point (QpOptions::warm_point: that may start
//     from the multipliers too).
//  4. Globalization: the filter line search of Waechter & Biegler (2006) on theta (l1 constraint
//     violation) and f, with Ipopt's constants, backtracking by 1/2, one second-order correction
//     (Maratos effect) with the QP's final Newton matrix (no new factorization) when the full step is
//     rejected and increases theta, and a restoration phase (proximal feasibility QP steps with a
//     line search on theta) when the step length falls below alpha_min. There is no merit penalty;
//     IterationRecord::penalty holds the QP's elastic weight nu_qp (inf for feasibility steps).
//  5. Multipliers: lambda, z <- the QP's (full step), in Ipopt's sign convention; rows the step leaves
//     violated (elastic) keep their previous estimate, since their QP multiplier is just +-nu_qp.
// Statuses (docs/statuses.md): kSuccess; kIterationLimit; kTimeLimit; kInfeasible (violation above
// max(primal_tol, 1e-12) and: no step reduces the linearized violation, in steering or restoration; or in
// the restoration, the first-order conditions of min theta (SqpIterate::measure_infeasibility; rows
// violated by at most max(primal_tol, 1e-4 of the largest violation) at their kink) to tol, or
// five steps in a row reducing theta by < 0.1 % with the feasibility QP unable to remove half of it);
// kRestorationFailed (the restoration found no acceptable point, or stalled at a feasible point);
// kNumericalTrouble for QP or line-search failure and for failed (throwing or non-finite) evaluations.
// The implementation, one file per concern: backends/sqp/sqp_run.hpp.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/nlp/solver.hpp"
#include "backends/sqp/sqp_kkt.hpp"
#include "backends/sqp/sqp_qp.hpp"

namespace tb {

/// Options of the sqp backend beyond SolverOptions, with documented defaults.
struct SqpOptions {
  sqp::QpOptions qp;                                 ///< interior-point QP solver settings
  sqp::KktOrdering ordering = sqp::KktOrdering::kDualFirst;  ///< fill-reducing ordering of the KKT matrix (ldl)
  /// the QP's Newton systems: (riccati) a Riccati recursion over the NLP's stage view where it offers one, else
  /// the sparse LDL; or (ldl) always the sparse LDL (docs/decisions.md, "The Riccati recursion as the default")
  sqp::QpLinearSolver qp_linear_solver = sqp::QpLinearSolver::kRiccati;
  double backtrack = 0.5;          ///< step-length reduction factor per rejected trial
  bool second_order_correction = true;  ///< try a second-order correction when the full step is rejected
  double nu_qp_factor = 1e3;       ///< elastic weight floor relative to max(1, ||grad f||_inf)
  bool steering = true;            ///< raise the elastic weight where the linearization is not met (see above)
  /// steering starts only where the QP's step leaves more than this fraction of theta in its elastic
  /// variables (QpResult::elastic_l1); a step below it already achieves (1 - fraction) of any reduction the
  /// linearization allows, which is the steering's own goal. 0: steer wherever elastic_l1 exceeds
  /// 1e-9 max(1, theta) (Byrd, Nocedal & Waltz's first rule). At most sqp::kSteeringFractionMax
  /// (docs/decisions.md "Elastic rows and steering: the interior point's remainder is no violation")
  double steering_fraction = 0.1;
  // filter line search (Ipopt's names and defaults)
  double gamma_theta = 1e-5;       ///< sufficient decrease of theta
  double gamma_phi = 1e-8;         ///< sufficient decrease of f against theta
  double eta_phi = 1e-8;           ///< Armijo fraction for f-steps
  double gamma_alpha = 0.05;       ///< safety factor of the smallest step length
  double kappa_soc = 0.99;         ///< a second-order correction must reduce the trial point's theta by this factor
  double restoration_zeta = 1e-3;  ///< weight of the proximal term of the feasibility QP
  int max_restoration_steps = 100; ///< restoration steps before giving up
  double s_max = 100;              ///< Ipopt's s_max of the KKT error scaling
  double nlp_scaling_max_gradient = 100;  ///< Ipopt's gradient-based scaling of the measured KKT error
  /// Called before every QP solve (steering's, the feasibility QPs and the retries included) with the QP, the
  /// inertia correction's delta_last it starts from and whether it uses the alternate start; the pointers in
  /// QpData are valid during the call only. For observers (bench/micro's QP corpus); empty: none.
  std::function<void(const sqp::QpData& qp, double delta_last, bool alternate_start)> on_qp;
};

/// The sqp backend with explicit options (create_solver("sqp") uses the defaults).
std::unique_ptr<Solver> make_sqp_solver(const SqpOptions& options);
/// The sqp backend with the default SqpOptions.
std::unique_ptr<Solver> make_sqp_solver();

/// The sqp backend's native statuses (SolveSummary::native_status), each with its unified status: the
/// backend's one mapping (docs/statuses.md).
const std::vector<std::pair<std::string, Termination>>& sqp_statuses();
/// The unified status of a native one; throws std::logic_error for a name not in sqp_statuses().
Termination sqp_termination(const std::string& native_status);

}  // namespace tb
