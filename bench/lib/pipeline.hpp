// Runs an approach's pipeline of NLPs (spec section 7) with one backend and one integrator, each NLP
// handing its result to the next, and assembles the whole motion. Shared by `solve`, `suite` and `max-range`.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backends/nlp/kkt.hpp"
#include "bench/execute/execute.hpp"
#include "backends/nlp/solver.hpp"
#include "integrators/integrator.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"
#include "problem/ocp/validation.hpp"

namespace tb {

/// The verified-success rule, the verdict nlp_solved, one for every backend and every command (README
/// "Verdicts"): at the
/// returned point, the largest violation of variable bounds and constraints (path constraints,
/// multiple-shooting defects, events) and the scaled stationarity error with least-squares multipliers
/// (measure_kkt with verification_options) are both at most kVerifyFactor times the run's tolerance, and
/// the objective is finite. The factor allows for the different scalings under which backends test the
/// same tolerance (Ipopt, e.g., relaxes bounds by 1e-8 relative and scales its constraints).
inline constexpr double kVerifyFactor = 10.0;
/// The tolerances a run may ask for (`--tol`, a matrix's `tol`): [kTolMin, kTolMax]. Below 1e-12 the
/// scaled KKT measures of these NLPs sit at rounding level (paper-a2's verified figures bottom out near
/// 1e-14); above 1e-3 the factor 10 would admit defects beyond plan_consistent's 1e-3.
inline constexpr double kTolMin = 1e-12, kTolMax = 1e-3;
/// Absolute limits of the verified rule that no tolerance loosens (as Ipopt's constr_viol_tol, dual_inf_tol
/// and compl_inf_tol hold whatever its tol): the primal infeasibility and the scaled stationarity are at most
/// these, and the epsilon-active set of verification_options never reaches beyond kVerifyActiveMax.
inline constexpr double kVerifyPrimalMax = 1e-3, kVerifyDualMax = 1e-3, kVerifyActiveMax = 1e-3;
/// nlp_solved of one NLP: objective finite, primal_inf <= min(kVerifyFactor tol, kVerifyPrimalMax),
/// dual_inf <= min(kVerifyFactor tol, kVerifyDualMax).
bool verified_success(double primal_inf, double dual_inf, double objective, double tol);
/// Throws std::invalid_argument("<where>: ...") unless tol is a number in [kTolMin, kTolMax].
void check_tolerance(double tol, const std::string& where);

/// The integrators of the plan validation: the re-simulation and the second tolerance that checks it.
IntegratorOptions resim_options();
IntegratorOptions resim_check_options();

/// Options of the KKT measurement behind the verified success:
/// - active_tol = max(1e-4, 10 tol): a bound or constraint side within active_tol * max(1, |b|) may carry a
///   multiplier (an epsilon-active set). Interior-point points keep slacks ~ mu / z from their active sides:
///   on paper-a2-torque70, Ipopt's solution at tol 1e-6 has two active balance rows at 1.9e-6, which an
///   active_tol of 1e-6 misses (stationarity 0.18 instead of 7.7e-8). Ipopt itself accepts complementarity
///   up to 1e-4 (compl_inf_tol). Never more than kVerifyActiveMax, whatever the tolerance.
/// - ls_regularization = 1e-13: with measure_kkt's default 1e-10 the two refinement steps leave the
///   least-squares residual far above the point's true stationarity (paper-a2, Ipopt's solution: 8.3e-4
///   unscaled where a dense QR gives 2.7e-6 and 1e-13 gives 2.4e-6).
KktOptions verification_options(double tol);

/// The verified measures at every recorded iterate (IterationRecord::kkt_primal_inf, kkt_dual_inf):
/// measure_kkt on `nlp` (not the solver's counted wrapper, after the solve's clocks stopped) with
/// least-squares multipliers and verification_options(tol), the rule nlp_solved applies to the returned point,
/// so that every backend's convergence is drawn in one scaling. Each record's iterate `w` is emptied; a
/// record without one keeps NaN.
void measure_history(Nlp& nlp, double tol, std::vector<IterationRecord>& history);

/// Number of NLPs in an approach's pipeline, approach_nlps(approach).size(): 3 for Approach 0, 2 for
/// Approach 1, 1 for Approach 2; throws std::invalid_argument for another approach.
int pipeline_length(int approach);

/// How one run is solved; defaults are the suite's defaults.
struct RunConfig {
  std::string backend = "ipopt";     ///< "ipopt", "slsqp", "sqp"
  std::string integrator = "rk4";    ///< "rk4", "cvodes"
  IntegratorOptions integrator_options;
  SolverOptions solver;              ///< tol, max_iter, time_limit_s (per NLP), hessian mode
  /// > 0: the wall-clock budget of the whole run, from budget_start: each NLP's solver gets at most what is
  /// left of it, the plan's validation stops where it runs out, and the execution is not started past it (the
  /// overall status is then time_limit; the suite's timeout_s, solve's --time-limit). 0: none.
  double run_time_limit_s = 0;
  /// Where the budget starts: `solve` passes its own start, so that reading and set-up count; unset, the
  /// start of run_pipeline.
  std::optional<std::chrono::steady_clock::time_point> budget_start;
  std::optional<double> goal;        ///< overrides the scenario's goal
  /// Warm start: the solutions (primal, and multipliers when present) of a previous run of the same
  /// scenario, one per NLP of the pipeline, in order. Empty = cold start.
  std::vector<SolveSummary> warm_start;
  /// Also execute the solved plan in MuJoCo, closed loop with execute_plan's defaults (the verdict
  /// `executable`, PipelineResult::execution). Off here; `solve` and `suite` turn it on (--execute).
  bool execute = false;
  /// A heartbeat on stderr during long solves (heartbeat_line): from kHeartbeatPeriod after the run's start on,
  /// at most one line every kHeartbeatPeriod, from the backend's iteration records. Off here; `solve` turns it
  /// on (--quiet off), and the suite's runs write it into their log.txt.
  bool heartbeat = false;
  /// A backend of the caller's own to solve with instead of create_solver(backend), which then only names the
  /// run (an embedder's Solver; the tests' stand-ins). Empty: the factory's backend.
  std::function<std::unique_ptr<Solver>()> make_solver;
};

/// The heartbeat's period [s]: a run shorter than this prints none.
inline constexpr double kHeartbeatPeriod = 2.0;
/// "heartbeat (26): iteration 120, f = 95536.6, primal_inf 1.2e-03, dual_inf 3.4e-02, 12.0 s" (the backend's
/// own figures at its iteration; dual_inf left out where the backend has none; seconds since the run started).
std::string heartbeat_line(const std::string& nlp, const IterationRecord& it, double elapsed_s);

/// A RunConfig from the flags that `solve` and `max-range` share (cold start, the scenario's goal).
/// Throws std::invalid_argument naming an unknown Hessian mode.
RunConfig make_run_config(const std::string& backend, const std::string& integrator, const std::string& hessian,
                          double tol, int max_iter, double time_limit_s, int print_level = 0);

/// Backend options by backend name: a matrix's [options.<backend>] tables, --option backend.key=value.
using OptionsByBackend = std::map<std::string, BackendOptions>;
/// Adds "backend.key=value" (--option) to `into`, replacing an earlier value of the same key; throws
/// std::invalid_argument("<where>: ...") for text that is not backend.key=value or names an unknown backend.
void add_option_assignment(OptionsByBackend& into, const std::string& text, const std::string& where);
/// Every backend's options checked by the backend itself (Solver::check_options), in canonical text; throws
/// std::invalid_argument("<prefix><backend>.<key>: <reason>") for an unknown option or value.
OptionsByBackend check_options_by_backend(const OptionsByBackend& given, const std::string& prefix);

/// One NLP of a pipeline.
struct NlpRun {
  std::string nlp;          ///< "(14)", "(18)", "(20)", "(22)", "(24)", "(26)"
  int num_variables = 0, num_constraints = 0;
  long nnz_jacobian = 0, nnz_hessian = 0;  ///< structural nonzeros of J and of the Hessian's lower triangle
  SolveSummary summary;     ///< the backend's own report
  KktMeasure verified;      ///< measure_kkt at the returned point with verification_options(tol)
  bool success = false;     ///< nlp_solved of this NLP: verified_success of `verified` and the objective
  IntegratorStats integrator_stats;
  Trajectory trajectory;    ///< this NLP's knots
  /// Time around the backend's solve (summary.wall_s / cpu_s), apart from it: set-up = building the NLP
  /// (transcription, sparsity) and its start point (initial guess, warm start); check = the verified KKT
  /// measure of the returned point and the unpacking of its knots. Wall and process CPU seconds.
  double setup_wall_s = 0, setup_cpu_s = 0, check_wall_s = 0, check_cpu_s = 0;
};

struct PipelineResult {
  Scenario scenario;        ///< with the goal actually used
  RunConfig config;         ///< as used: the Hessian mode possibly downgraded (run_pipeline)
  HessianMode hessian_given = HessianMode::kExact;  ///< the Hessian mode of the RunConfig as given
  HessianMode hessian_used = HessianMode::kExact;   ///< the mode the backend iterated with (SolveSummary::hessian_used)
  std::vector<NlpRun> nlps;
  Termination status = Termination::kUnknown;  ///< first non-success status, or success (the solvers' word)
  /// Verdict nlp_solved: every NLP of the pipeline attempted and NlpRun::success (verified_success).
  bool nlp_solved = false;
  /// Verdict plan_consistent: tb::plan_consistent(validation) with the default PlanTolerances; plan_check
  /// says why not (empty when consistent).
  bool plan_consistent = false;
  std::string plan_check;
  /// The run's success, the one that `solve`'s exit status, the suite's `success` column and max-range use:
  /// the NLPs are solved and their plan is consistent.
  bool success() const { return nlp_solved && plan_consistent; }
  Trajectory motion;        ///< the whole motion, knots 0..N_t+N_s (throwing then stopping)
  int release_index = 0;    ///< release knot k = N_t in `motion`
  Ballistic<double> release;  ///< release position/velocity, flight time, landing x
  double range = 0;         ///< x_land - x0
  /// validate_plan with CVODES at rtol 1e-10, atol 1e-12, its accuracy checked by CVODES at rtol 1e-8,
  /// atol 1e-10 (resim_options, resim_check_options; NaN when not possible)
  Validation validation;
  double motion_cost = 0;   ///< (26a)'s cost (with the scenario's rho) on the whole motion: comparable across approaches
  /// Verdict executable: closed-loop execution in MuJoCo (bench/execute), run when config.execute and
  /// nlp_solved; nullopt = not run. Its samples are dropped (`throwbench execute RUN_DIR` writes them).
  std::optional<ExecutionResult> execution;
  double wall_s = 0, cpu_s = 0;  ///< sums over the NLPs
  /// The plan's validation (validate_plan: the CVODES re-simulation and its check at a second tolerance) and the
  /// MuJoCo execution, each timed apart (wall and process CPU seconds; 0 when not run).
  double validate_wall_s = 0, validate_cpu_s = 0, exec_wall_s = 0, exec_cpu_s = 0;
  /// run_pipeline_refined: the rk4_substeps of every level tried, in order (the last one is this result's);
  /// empty when the run was not refined.
  std::vector<int> refine_levels;
  std::string message;      ///< empty, or what went wrong outside the backends (e.g. the validation's integration)
};

/// Runs the scenario's pipeline. Never throws for a failed solve (that is a status; a backend or
/// integrator that throws during a solve gives numerical_trouble); throws std::invalid_argument for bad
/// configuration (unknown backend/integrator, invalid options, a goal behind the robot, warm-start
/// sizes that do not match).
///
/// - Each NLP starts from its transcription's default point (knots at rest at x_init's configuration,
///   zero inputs), (14) from the scenario's x_init at rest clipped into its bounds, or from
///   config.warm_start[i] (primal; multipliers too when all their sizes fit).
/// - The Hessian mode asked for is config.solver.hessian (result.hessian_given); the backend uses
///   quasi-Newton where the NLP has no exact Hessian (CVODES) or it has none of its own (SLSQP):
///   result.hessian_used, from the backends' summaries.
/// - Verified KKT: measure_kkt with least-squares multipliers and verification_options(tol), at the
///   returned point of every NLP; result.nlp_solved applies verified_success to every NLP.
/// - The motion is validated (validate_plan, resim and check integrators as for `validation`); its verdict
///   is result.plan_consistent.
/// - If an NLP fails, later NLPs are not attempted (status of the first failure), but the result still
///   carries what was solved; the motion is then the failed NLP's returned point (throwing phase only
///   when the stopping NLP was not attempted), and validated all the same.
PipelineResult run_pipeline(const Scenario& scenario, const RunConfig& config);

/// Refinement of the discretization until the plan is consistent (`solve --refine LEVELS`): run_pipeline
/// with the scenario's rk4_substeps M, and while its NLPs are solved but the plan is not plan_consistent,
/// again with 2M substeps, warm started from the previous level's solutions (primal and multipliers: the
/// NLPs' sizes do not depend on M), up to max_levels levels in all. Returns the last level's result, with
/// refine_levels listing the substeps of every level tried and wall_s / cpu_s summed over the levels.
/// Throws std::invalid_argument unless max_levels >= 1 and, for max_levels > 1, the integrator is rk4.
PipelineResult run_pipeline_refined(const Scenario& scenario, const RunConfig& config, int max_levels);

/// The start of one NLP's solve as run_pipeline makes it: `base` without its warm-start vectors; with
/// `start_state`, the NLP's initial guess holds that state at rest at every knot, zero inputs, clipped into the
/// bounds; with `warm`, its primal point is the initial guess and w0, and its multipliers lambda0, z_l0, z_u0
/// when all their sizes fit (primal only otherwise). Throws std::invalid_argument("<where>: w has ...") when
/// warm's w does not fit the NLP.
SolverOptions start_of_solve(MultipleShootingNlp& nlp, const SolverOptions& base,
                             const std::optional<Vec6>& start_state, const SolveSummary* warm,
                             const std::string& where);

/// The first NLP of a scenario's pipeline (Approach 2's only one) ready to be solved as run_pipeline solves it:
/// the same checks of the configuration (goal, tolerance, options; std::invalid_argument as run_pipeline's),
/// the same transcription, start point and config.warm_start[0] (start_of_solve), without the run's budget and
/// heartbeat. `solver->solve(*nlp, options)` is then the call whose time run_pipeline records as the NLP's
/// wall_s / cpu_s, without the set-up before it and the checks after it (throwbench-micro's solve
/// benchmarks time it alone). Later NLPs of a pipeline are built from their predecessor's result.
struct FirstSolve {
  Scenario scenario;                          ///< with the goal used
  std::unique_ptr<Integrator> integrator;     ///< config.integrator with config.integrator_options
  std::unique_ptr<MultipleShootingNlp> nlp;   ///< integrates with *integrator
  std::unique_ptr<Solver> solver;             ///< config.backend
  SolverOptions options;                      ///< config.solver, backend options checked, start point set
};
FirstSolve prepare_first_solve(const Scenario& scenario, const RunConfig& config);

}  // namespace tb
