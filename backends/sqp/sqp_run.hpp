// One solve of the sqp backend (the method and its rules: backends/sqp/sqp_solver.hpp). SqpRun holds
// the parts of the iteration, each in its own file: the iterate (sqp_iterate), the step computation
// (sqp_step), the filter line search (sqp_line_search), step acceptance (sqp_step_acceptor), steering
// and restoration (sqp_restoration.cpp), the record and limits (sqp_record); this file's .cpp runs them.
#pragma once

#include <string>

#include "backends/nlp/nlp.hpp"
#include "backends/nlp/solver.hpp"
#include "backends/sqp/sqp_iterate.hpp"
#include "backends/sqp/sqp_line_search.hpp"
#include "backends/sqp/sqp_record.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "backends/sqp/sqp_step.hpp"
#include "backends/sqp/sqp_step_acceptor.hpp"

namespace tb::sqp {

/// The elastic weight nu_qp stays within [nu_ref, kPenaltyRange nu_ref]: past it, the objective's scale
/// in the QP (nu_ref / nu_qp) is below rounding; a step that still leaves rows violated there goes to the
/// restoration. The suite's solved scenarios reach 1.9e7 nu_ref (paper-a2-torque70).
inline constexpr double kPenaltyRange = 1e10;
/// A steered iteration whose best linearized violation m_inf exceeds this fraction of theta is inconsistent.
inline constexpr double kInconsistentFraction = 0.5;
/// The largest SqpOptions::steering_fraction: a step left unsteered must be no sign of inconsistency
/// (its m_inf <= elastic_l1 <= fraction theta stays below kInconsistentFraction theta).
inline constexpr double kSteeringFractionMax = 0.4;
static_assert(kSteeringFractionMax < kInconsistentFraction);
/// This many consecutive inconsistent iterations start the restoration.
inline constexpr int kInconsistentIterations = 3;

/// A restoration step stalls when it reduces theta by less than this fraction with the linearization still
/// inconsistent; this many stalled steps in a row are the verdict infeasible.
inline constexpr double kStallDecrease = 1e-3;
inline constexpr int kStallSteps = 5;
/// Rows violated by at most this fraction of the largest violation are at their kink (SqpRun::row_tol).
inline constexpr double kKinkFraction = 1e-4;

class SqpRun {
 public:
  /// clock: started at the start of the solve, from which SolverOptions::time_limit_s counts (and the
  /// records' times).
  SqpRun(Nlp& nlp, const SolverOptions& so, const SqpOptions& o, const Stopwatch& clock);
  /// The iteration from the start point to a status in s (throws EvalError, InputError).
  void run(SolveSummary& s);
  /// Last iterate into the summary (also after an exception).
  void fill(SolveSummary& s);

 private:
  /// Problem, start point, QP analysis and the first evaluations; false when the problem is invalid.
  bool setup(SolveSummary& s);
  /// One iteration after the iterate's record: step, line search, acceptance or restoration.
  /// false ends the solve (the status is in s).
  bool iterate(SolveSummary& s);
  /// The QP step at the iterate (violation theta) with its elastic weight nu_qp, steered where it leaves
  /// more than SqpOptions::steering_fraction of theta elastic; false ends the solve.
  bool compute_step(SolveSummary& s, double theta, QpResult& res, double& nu_qp);
  /// Steering (sqp_restoration.cpp): raises nu_qp, or takes the feasibility step, until res reduces
  /// the linearized violation enough; false ends the solve.
  bool steer(SolveSummary& s, double theta, double nu_ref, double elastic_tol, QpResult& res, double& nu_qp);
  /// Feasibility restoration (sqp_restoration.cpp) after the line search failed at violation theta;
  /// true when a point acceptable to the filter was reached (it is the next iterate).
  bool restore(SolveSummary& s, double theta, const std::string& eval_problem);
  enum class Restoration { kContinue, kRestored, kStop };  // kStop: the status is in s
  /// Whether a constraint violation counts as infeasible: above primal_tol and above rounding (1e-12).
  bool violated(double violation) const;
  /// Rows violated by at most this count as met in the infeasibility measure (at their kink): primal_tol,
  /// or kKinkFraction of the largest row violation (scaled).
  double row_tol() const;
  /// One restoration step along the feasibility QP's step from a restoration that began at theta.
  Restoration restoration_step(SolveSummary& s, double theta);
  bool time_up() const { return Clock::now() > deadline_; }

  const SolverOptions& so_;
  const SqpOptions& o_;
  Clock::time_point deadline_;
  SqpIterate it_;
  StepComputation step_;
  FilterLineSearch ls_;
  StepAcceptor acceptor_;
  IterationLog log_;
  // what the next record says of the step that led to the iterate
  double last_alpha_ = 0, last_nu_qp_;
  long steering_ = 0, restoration_steps_ = 0, restoration_trials_ = 0;
  // consecutive steered iterations whose linearization cannot remove half the violation; set when the
  // next step is the restoration's (steering gave up); in the restoration, consecutive steps that
  // stalled and the violation before the last one
  int inconsistent_ = 0;
  bool to_restoration_ = false;
  int stalled_ = 0;
  double theta_before_ = 0;
};

}  // namespace tb::sqp
