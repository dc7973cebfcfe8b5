// One solver interface, one options struct, one summary and one termination enum for every backend
// (Ceres-style Options / Summary, CasADi-style unified status beside each solver's native code).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <limits>
#include <string>
#include <vector>

#include "backends/nlp/backend_options.hpp"
#include "backends/nlp/nlp.hpp"
#include "problem/common/clock.hpp"

namespace tb {

/// Unified termination status: the one list every backend's native statuses map onto (which native status
/// maps to which: docs/statuses.md; the names and meanings: termination_list()).
enum class Termination {
  kSuccess,           ///< the solver's own convergence test passed
  kIterationLimit,    ///< max_iter reached
  kTimeLimit,         ///< time_limit_s reached
  kInfeasible,        ///< a stationary point of the constraint violation (or a stall minimizing it), violation above tolerance
  kRestorationFailed, ///< the feasibility restoration found no acceptable point (no evidence of infeasibility)
  kNumericalTrouble,  ///< factorization, QP, line search or evaluation failure
  kDiverging,         ///< iterates diverging
  kInvalidInput,      ///< the problem or the options were rejected
  kUnknown,
};

/// One status of the list: its name in every CSV and JSON and what it means.
struct TerminationInfo {
  Termination status;
  const char* name;     ///< "success", "iteration_limit", ...
  const char* meaning;  ///< one line, for the data dictionary (COLUMNS.md) and the docs
};
/// Every Termination in the enum's order, each once.
const std::vector<TerminationInfo>& termination_list();

/// The status's name: "success", "iteration_limit", "time_limit", "infeasible", "restoration_failed",
/// "numerical_trouble", "diverging", "invalid_input", "unknown" (termination_list()).
std::string to_string(Termination t);
/// The status named `name`; throws std::invalid_argument naming it when no status has that name.
Termination parse_termination(const std::string& name);

enum class HessianMode { kExact, kQuasiNewton };
std::string to_string(HessianMode h);
/// Parses "exact" or "quasi-newton"; throws std::invalid_argument naming the value.
HessianMode parse_hessian_mode(const std::string& s);

struct IterationRecord;

/// Options every backend understands (each maps them onto its own knobs).
struct SolverOptions {
  double tol = 1e-6;           ///< KKT tolerance: scaled dual infeasibility and primal infeasibility
  double constr_viol_tol = -1; ///< primal infeasibility tolerance; < 0 means "same as tol"
  int max_iter = 3000;         ///< iteration limit
  double time_limit_s = 600;   ///< wall-clock limit for one solve [s]
  HessianMode hessian = HessianMode::kExact;  ///< exact Lagrangian Hessian or quasi-Newton
  int print_level = 0;         ///< 0 silent; larger prints the solver's own log to stdout
  /// Warm start: primal point (size n) and, when given, constraint multipliers (size m) and
  /// bound multipliers (size n each). Empty vectors mean "cold start from Nlp::initial_point".
  Eigen::VectorXd w0, lambda0, z_l0, z_u0;
  /// The backend's own options by its own names (Solver::check_options: checked before anything runs),
  /// applied over its defaults; what the common options above set cannot be set here.
  BackendOptions backend;
  /// Called with each iteration's record as the backend appends it to the history (e.g. a heartbeat on
  /// stderr during long solves); empty: none. Must not throw.
  std::function<void(const IterationRecord&)> on_iteration;

  double primal_tol() const { return constr_viol_tol < 0 ? tol : constr_viol_tol; }
  /// Returns false and fills *error when the options are invalid.
  bool IsValid(std::string* error) const;
};

/// Evaluation counts, as every backend is measured through the same counting wrapper.
struct EvalCounts {
  long f = 0, grad = 0, con = 0, jac = 0, hess = 0;
};

/// One row of the per-iteration history: one meaning per field, NaN where the backend does not report it.
struct IterationRecord {
  int iter = 0;
  double objective = 0;
  double primal_inf = 0;   ///< max constraint / bound violation
  double dual_inf = 0;     ///< (scaled) stationarity error; NaN when the backend cannot tell
  /// The line search's accepted step length alpha in [0, 1] that led to this iterate (Ipopt's alpha_pr, the
  /// SQP's alpha); NaN when the backend does not report one (NLopt's SLSQP).
  double step_length = std::numeric_limits<double>::quiet_NaN();
  /// ||w_k - w_{k-1}||_inf, the step actually taken in the NLP's variables (SQP, SLSQP; 0 at the start
  /// point); NaN when the backend does not report its iterates (Ipopt 3.11's callback).
  double step_norm = std::numeric_limits<double>::quiet_NaN();
  double barrier_mu = std::numeric_limits<double>::quiet_NaN();  ///< barrier parameter (interior point)
  double penalty = std::numeric_limits<double>::quiet_NaN();     ///< merit-function penalty parameter (SQP)
  int qp_iterations = 0;   ///< inner QP iterations (SQP) or 0
  /// Seconds since the solve's start when the iterate was recorded: the steady wall clock and the process's
  /// CPU time (the Stopwatch of run_solve), so that convergence can be drawn against time.
  double wall_s = std::numeric_limits<double>::quiet_NaN();
  double cpu_s = std::numeric_limits<double>::quiet_NaN();
  /// The verified measures at this iterate (measure_kkt with least-squares multipliers and the verified
  /// rule's options, taken after the solve by the caller from `w`): one scaling for every backend. NaN where
  /// the backend gives no iterate (Ipopt's restoration phase).
  double kkt_primal_inf = std::numeric_limits<double>::quiet_NaN();
  double kkt_dual_inf = std::numeric_limits<double>::quiet_NaN();
  /// The iterate in the NLP's own variables, kept until those measures are taken and then emptied; empty when
  /// the backend does not give one.
  Eigen::VectorXd w = Eigen::VectorXd();
};

/// Stamps r with the solve's elapsed wall and CPU time and keeps the iterate w (n values; nullptr: none).
void stamp_iteration(IterationRecord& r, const Stopwatch& clock, const double* w, long n);

struct SolveSummary {
  std::string backend;                ///< "ipopt", "slsqp", "sqp"
  Termination status = Termination::kUnknown;
  std::string native_status;          ///< the solver's own status code/name
  std::string message;                ///< human-readable detail
  /// The Hessian asked for (SolverOptions::hessian) and the one the backend iterated with: quasi-Newton when
  /// the NLP has no second derivatives (CVODES) or the backend has no exact mode (SLSQP), as Ceres records
  /// its *_given / *_used options.
  HessianMode hessian_given = HessianMode::kExact, hessian_used = HessianMode::kExact;
  Eigen::VectorXd w;                  ///< final primal point
  Eigen::VectorXd lambda;             ///< constraint multipliers (may be empty: SLSQP)
  Eigen::VectorXd z_l, z_u;           ///< bound multipliers (may be empty)
  double objective = 0;
  double primal_inf = 0;              ///< as the solver reports it
  double dual_inf = 0;                ///< as the solver reports it (NaN when it cannot)
  int iterations = 0;
  double wall_s = 0, cpu_s = 0;
  double t_eval_s = 0;                ///< time inside NLP evaluations
  double t_linalg_s = 0;              ///< time in the solver's linear algebra (where measurable)
  EvalCounts evals;
  std::vector<IterationRecord> history;

  bool solver_says_success() const { return status == Termination::kSuccess; }
  /// One line: backend, status, iterations, objective, infeasibilities, time.
  std::string BriefReport() const;
  /// Several lines: everything above plus the Hessian given / used, evaluation counts and time split.
  std::string FullReport() const;
};

/// A backend. Implementations are double-only and robot-agnostic.
class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string name() const = 0;
  /// Whether the backend can iterate with the exact Lagrangian Hessian (SLSQP: never, its BFGS is NLopt's).
  virtual bool uses_exact_hessian() const { return true; }
  /// The options of its own that the backend declares (name, type, range, default, meaning); empty where it
  /// passes options through to the solver's own checks (Ipopt).
  virtual std::vector<OptionSpec> option_specs() const { return {}; }
  /// Checks options given by the backend's own names: returns them in canonical text, or throws
  /// std::invalid_argument("<backend>.<key>: <reason>") for an unknown name or a bad value.
  virtual BackendOptions check_options(const BackendOptions& options) const {
    return check_declared_options(option_specs(), options, name() + ".");
  }
  /// Every setting of a solve with `options` that differs from the solver's own default: the user's backend
  /// options and, where the backend maps the common options onto the solver's own (Ipopt), those mappings.
  virtual std::vector<OptionSetting> non_default_settings(const SolverOptions& options) const;
  /// The linear solver of its steps, as configured by `options` (e.g. "MUMPS", "SuiteSparse LDL").
  virtual std::string linear_solver(const BackendOptions& options) const = 0;
  virtual SolveSummary solve(Nlp& nlp, const SolverOptions& options) = 0;
};

}  // namespace tb
