// NLopt's SLSQP (Kraft's dense sequential least-squares QP with a BFGS Hessian) behind the Solver
// interface. The closest public analogue of the paper's MATLAB SQP; dense, so its cost per iteration
// grows with n^3 (seconds per iteration on the 816-variable paper NLP, nearly all in its LSQ solver).
//
// The NLP it iterates on is gradient-scaled by Ipopt's rule (backends/nlp/nlp_scaling.hpp), as in Ipopt and
// the sparse SQP, so the three backends see the same scaled problem.
//
// How the shared options map onto NLopt (SLSQP has no KKT test of its own; NLopt replaced Kraft's
// accuracy test by its generic criteria, checked after each completed line search and only once a point
// within the constraint tolerances has been seen). SlsqpOptions (backends/slsqp/slsqp_solver.hpp) holds the
// factors; defaults in brackets:
//  - tol -> xtol_rel = xtol_abs = xtol_factor * tol [tol / 10]: stop when every component of the last
//    step is below that times max(~1, |w_i|). Near a KKT point an SQP step is of the order of the
//    distance to the solution; with SLSQP's BFGS Hessian convergence is superlinear but not quadratic,
//    so the last step underestimates that distance (measured: docs/decisions.md), hence the factor.
//    The absolute part keeps variables that converge to 0 from blocking.
//  - ftol_rel = ftol_abs = ftol [1e-15], a roundoff guard only: a looser objective test stops
//    ill-conditioned problems early (tests: ill_conditioned_quadratic; docs/decisions.md).
//  - primal_tol() -> the tolerance of every equality and inequality row, in the row's scaled units
//    (NLopt declares convergence only at points within it; bounds SLSQP keeps by construction).
//  - max_iter -> major iterations (QP subproblem + line search): the accepted iterates after the start
//    (see Problem for how they are told from SLSQP's gradient requests), over all restarts. NLopt's
//    maxeval is not used: it counts line-search trials and repeated evaluations at accepted points, so
//    it would give max_iter another meaning than in the other backends. When iterate max_iter is
//    accepted NLopt still runs its convergence test on it; if that fails, the solve is stopped at the
//    next evaluation request (that one QP is wasted).
//  - time_limit_s -> maxtime (checked by NLopt after each evaluation), over all restarts.
//  - tol, on the KKT conditions, by restarts [max_restarts 5]: when NLopt stops by its own tests (or
//    roundoff) at a point where measure_kkt finds the primal or the scaled dual infeasibility above
//    tolerance, SLSQP is restarted there with a fresh BFGS matrix, while each run accepts an iterate.
//    Its BFGS matrix can grow so ill-conditioned that the steps vanish short of stationarity.
//  - the scale of a restart's fresh BFGS matrix [restart_scaling kRayleigh]: NLopt always starts it at I,
//    so a restart hands NLopt the objective scaled by 1 / gamma, which is B0 = gamma I in the previous
//    run's units, gamma from the Lagrangian's curvature along that run's last accepted step (exact
//    Hessian times the step, at the end's least-squares multipliers; multipliers scale with the objective
//    inside NLopt, rows keep their scale and tolerances). Why kRayleigh and not kShannoPhua (Nocedal &
//    Wright eq. 6.20): the measurements on paper-a2 are in docs/decisions.md.
//
// Results: the end point of the run whose measured KKT error (max of primal / primal_tol and dual / tol)
// is smallest; a run's end point is its last accepted iterate (the point NLopt's convergence test
// judged, and what the other backends return) when it satisfies primal_tol(), else NLopt's own answer:
// its best point (lowest objective within the constraint tolerances, which leans to their infeasible
// side, else the least infeasible point). A run stopped by a limit or a failure ends the solve with its
// last iterate. SLSQP returns no multipliers, so the summary's primal_inf and dual_inf come from
// measure_kkt() with least-squares multipliers (active_tol = max(1e-6, primal_tol)); lambda, z_l, z_u
// stay empty. The objective reported is unscaled (each run's minf is divided by that run's scale).
// History: one record per accepted iterate (each completed line search), iter 0 being the start:
// objective, primal_inf (rows and bounds), step = ||w_k - w_{k-1}||_inf; dual_inf and penalty NaN
// (SLSQP exposes neither multipliers nor its merit parameters).
// Timing: wall_s, cpu_s, t_eval_s and the counts from the shared wrapper (backends/nlp/run_solve.hpp);
// t_linalg_s = time inside nlopt_optimize outside the callbacks (SLSQP's dense LSQ subproblems and BFGS
// updates); the final measure_kkt is not in wall_s. hessian_used is always quasi-Newton.
#include <nlopt.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "backends/nlp/kkt.hpp"
#include "backends/nlp/nlp_scaling.hpp"
#include "backends/nlp/run_solve.hpp"
#include "backends/slsqp/slsqp_problem.hpp"
#include "backends/slsqp/slsqp_solver.hpp"

namespace tb {
namespace {

using Vec = Eigen::VectorXd;
using slsqp_detail::ForcedReason;
using slsqp_detail::Problem;
using slsqp_detail::equality_cb;
using slsqp_detail::inequality_cb;
using slsqp_detail::objective_cb;

// NLopt's step test (xtol_rel = xtol_abs) for the common tolerance: the one mapping, set and reported.
double step_tolerance(const SlsqpOptions& o, const SolverOptions& so) { return o.xtol_factor * so.tol; }

// The curvature scale gamma of the unscaled Lagrangian along s = w1 - w0, the multipliers lambda held
// fixed (bounds are linear and drop out of y), by y = Hess L(w1) s (the gradient difference when the NLP
// has no Hessian): s^T y / s^T s or y^T y / s^T y (see SlsqpOptions::RestartScaling). NaN when s^T y <= 0
// or a value is not finite.
double curvature_scale(Nlp& nlp, SlsqpOptions::RestartScaling how, const Vec& w0, const Vec& w1,
                       const Vec& lambda) {
  const int n = static_cast<int>(w1.size()), m = static_cast<int>(lambda.size());
  const Vec st = w1 - w0;
  Vec y = Vec::Zero(n);
  if (nlp.has_exact_hessian()) {  // exact even for a roundoff-sized last step
    const Sparsity& sp = nlp.hessian_sparsity();
    Vec hv(sp.nnz());
    nlp.hessian_values(w1, 1.0, lambda, hv);
    add_symmetric_times(sp, hv.data(), st, y);
  } else {
    const Sparsity& sp = nlp.jacobian_sparsity();
    Vec g(n), jv(sp.nnz());
    for (const auto& [w, sign] : {std::pair<const Vec*, double>{&w1, 1.0}, {&w0, -1.0}}) {
      nlp.gradient(*w, g);
      y += sign * g;
      if (m > 0) {
        nlp.jacobian_values(*w, jv);
        add_transpose_times(sp, jv.data(), sign * lambda, y);
      }
    }
  }
  const double sy = st.dot(y);
  const double gamma = how == SlsqpOptions::RestartScaling::kShannoPhua ? y.squaredNorm() / sy : sy / st.squaredNorm();
  return sy > 0 && std::isfinite(gamma) ? gamma : std::numeric_limits<double>::quiet_NaN();
}

std::string short_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string native_name(nlopt_result r) {
  const char* s = nlopt_result_to_string(r);
  return s ? std::string("NLOPT_") + s : "NLOPT_" + std::to_string(static_cast<int>(r));
}

// NLopt's result onto the one list (docs/statuses.md); FORCED_STOP is refined by report_status.
Termination map_nlopt(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED: return Termination::kSuccess;
    case NLOPT_MAXEVAL_REACHED: return Termination::kIterationLimit;
    case NLOPT_MAXTIME_REACHED: return Termination::kTimeLimit;
    case NLOPT_INVALID_ARGS: return Termination::kInvalidInput;
    default: return Termination::kNumericalTrouble;  // FAILURE, ROUNDOFF_LIMITED, OUT_OF_MEMORY, FORCED_STOP
  }
}

constexpr nlopt_result kAllResults[] = {NLOPT_FAILURE,         NLOPT_INVALID_ARGS,    NLOPT_OUT_OF_MEMORY,
                                        NLOPT_ROUNDOFF_LIMITED, NLOPT_FORCED_STOP,     NLOPT_SUCCESS,
                                        NLOPT_STOPVAL_REACHED, NLOPT_FTOL_REACHED,    NLOPT_XTOL_REACHED,
                                        NLOPT_MAXEVAL_REACHED, NLOPT_MAXTIME_REACHED};

// One SLSQP solve: the setup of the Problem and of NLopt, the runs and restarts, the result. Owns the NLopt
// handle; the counting NLP is iterated on, `raw` only measured (measure_kkt, outside the counts).
class SlsqpRun {
 public:
  SlsqpRun(Nlp& raw, CountingNlp& nlp, const SolverOptions& so, const SlsqpOptions& o, const Stopwatch& clock,
           const KktOptions& ko)
      : raw_(raw), nlp_(nlp), so_(so), o_(o), clock_(clock), ko_(ko) {
    p_.nlp = &nlp;
    p_.clock = &clock;
  }
  ~SlsqpRun() {
    if (opt_) nlopt_destroy(opt_);
  }
  SlsqpRun(const SlsqpRun&) = delete;
  SlsqpRun& operator=(const SlsqpRun&) = delete;

  /// Fills s; true when SLSQP ran (its point is then to be judged: *judged holds the measure when a run
  /// end was returned, which was measured already).
  bool solve(SolveSummary& s, std::optional<KktMeasure>* judged);

 private:
  // How a run ended: its end point (see the top of this file) and that point's measured KKT error.
  struct RunEnd {
    nlopt_result r = NLOPT_FAILURE;
    Vec w;
    double f = 0, viol = 0, error = kInf;
    KktMeasure k;
  };

  std::string set_up_problem();
  std::string set_up_nlopt();
  void run_loop();
  RunEnd measure_end(nlopt_result r) const;
  void prepare_restart(const RunEnd& end, int restart);
  void choose_result(std::optional<KktMeasure>* judged);
  void report_status(SolveSummary& s) const;

  Nlp& raw_;
  CountingNlp& nlp_;
  const SolverOptions& so_;
  const SlsqpOptions& o_;
  const Stopwatch& clock_;
  const KktOptions& ko_;
  Problem p_;
  nlopt_opt opt_ = nullptr;
  Vec x_;                                  // NLopt's point: the start, then its answer
  double minf_ = std::numeric_limits<double>::infinity();
  nlopt_result r_ = NLOPT_FAILURE;
  RunEnd best_;
  bool out_of_time_ = false, out_of_iterations_ = false;  // a restart was due but no budget was left
  double sf0_ = 1;
  std::string scale_log_;  // the objective scales of the restarts, when rescaled
};

/// Bounds, start point, constraint blocks and scaling into p_ and x_; the reason when the NLP is rejected.
std::string SlsqpRun::set_up_problem() {
  Problem& p = p_;
  p.n = nlp_.num_variables();
  p.m = nlp_.num_constraints();
  if (p.n <= 0) return "slsqp: the NLP '" + nlp_.name() + "' has no variables";
  p.w_l.resize(p.n), p.w_u.resize(p.n), p.g_l.resize(p.m), p.g_u.resize(p.m);
  nlp_.bounds(p.w_l, p.w_u, p.g_l, p.g_u);
  for (int i = 0; i < p.n; ++i)
    if (std::isnan(p.w_l(i)) || std::isnan(p.w_u(i)) || p.w_l(i) > p.w_u(i))
      return "slsqp: NLP '" + nlp_.name() + "': variable bounds of w[" + std::to_string(i) + "] are inconsistent";
  for (int j = 0; j < p.m; ++j)
    if (std::isnan(p.g_l(j)) || std::isnan(p.g_u(j)) || p.g_l(j) > p.g_u(j))
      return "slsqp: NLP '" + nlp_.name() + "': constraint bounds of row " + std::to_string(j) + " are inconsistent";

  x_.resize(p.n);
  if (so_.w0.size() > 0) {
    if (so_.w0.size() != p.n)
      return "slsqp: warm start w0 has " + std::to_string(so_.w0.size()) + " entries, expected " +
             std::to_string(p.n);
    x_ = so_.w0;
  } else {
    nlp_.initial_point(x_);
  }
  if (!x_.allFinite()) return "slsqp: the start point has non-finite entries";
  x_ = x_.cwiseMax(p.w_l).cwiseMin(p.w_u);  // NLopt rejects a start outside the bounds

  if (std::string why = p.set_up_rows(); !why.empty()) return why;
  p.max_iter = so_.max_iter;
  p.print_level = so_.print_level;
  p.on_iteration = &so_.on_iteration;
  p.scale_at(x_.data());
  return "";
}

/// The NLopt problem (opt_ already created): objective, bounds, stopping tests, constraint blocks; NLopt's
/// reason when it rejects them.
std::string SlsqpRun::set_up_nlopt() {
  p_.opt = opt_;
  const double xtol = step_tolerance(o_, so_);
  const double ftol = o_.ftol;
  // each row's tolerance in its scaled units, so that NLopt's feasibility test means primal_tol() unscaled
  std::vector<double> eq_tol, ineq_tol;
  for (const int j : p_.eq_rows) eq_tol.push_back(so_.primal_tol() * p_.sc(j));
  for (const int j : p_.ineq_rows) ineq_tol.push_back(so_.primal_tol() * p_.sc(j));
  bool ok = nlopt_set_min_objective(opt_, objective_cb, &p_) > 0 && nlopt_set_lower_bounds(opt_, p_.w_l.data()) > 0 &&
            nlopt_set_upper_bounds(opt_, p_.w_u.data()) > 0 && nlopt_set_xtol_rel(opt_, xtol) > 0 &&
            nlopt_set_xtol_abs1(opt_, xtol) > 0 && nlopt_set_ftol_rel(opt_, ftol) > 0 &&
            nlopt_set_ftol_abs(opt_, ftol) > 0 && nlopt_set_maxtime(opt_, so_.time_limit_s) > 0;
  if (ok && !p_.eq_rows.empty())
    ok = nlopt_add_equality_mconstraint(opt_, static_cast<unsigned>(p_.eq_rows.size()), equality_cb, &p_,
                                        eq_tol.data()) > 0;
  if (ok && !p_.ineq_rows.empty())
    ok = nlopt_add_inequality_mconstraint(opt_, static_cast<unsigned>(p_.ineq_rows.size()), inequality_cb, &p_,
                                          ineq_tol.data()) > 0;
  if (ok) return "";
  const char* em = nlopt_get_errmsg(opt_);
  return std::string("slsqp: NLopt rejected the problem setup") + (em ? std::string(": ") + em : "");
}

/// A run that stopped by its own tests: its end point (see the top of this file) measured as every
/// backend's point is judged.
SlsqpRun::RunEnd SlsqpRun::measure_end(nlopt_result r) const {
  const Problem& p = p_;
  const bool last_ok = p.accepted >= 0 && p.viol_accepted <= so_.primal_tol() && std::isfinite(p.f_accepted);
  RunEnd end{r, last_ok ? p.x_accepted : x_, last_ok ? p.f_accepted : minf_ / p.sf, last_ok ? p.viol_accepted : 0,
             kInf, KktMeasure{}};
  end.k = measure_kkt(raw_, end.w, nullptr, ko_);
  end.viol = end.k.primal_inf;
  end.error = std::max(end.k.primal_inf / so_.primal_tol(), end.k.dual_inf / so_.tol);
  return end;
}

/// Starts the next run at `end`: NLopt's BFGS matrix starts at I, so scaling the objective by 1 / gamma (gamma
/// in the units of the run before, along its last accepted step) starts it at gamma I in those units.
void SlsqpRun::prepare_restart(const RunEnd& end, int restart) {
  Problem& p = p_;
  x_ = end.w;
  const bool rescale = o_.restart_scaling != SlsqpOptions::RestartScaling::kOff && p.accepted >= 1 &&
                       p.x_prev_accepted.size() == p.n && end.k.lambda.size() == p.m && end.k.lambda.allFinite();
  if (rescale) {
    const double gamma =
        p.sf * curvature_scale(nlp_, o_.restart_scaling, p.x_prev_accepted, p.x_accepted, end.k.lambda);
    if (std::isfinite(gamma)) p.sf /= std::clamp(gamma, 1 / o_.max_rescale, o_.max_rescale);
    if (p.print_level > 0) std::printf("slsqp restart %d: gamma = %.3e, objective scale %.3e\n", restart + 1, gamma, p.sf);
    scale_log_ += ", " + short_g(p.sf);
  }
  ++p.restarts;
  // the restart's start is the iterate just recorded, not a new one
  p.x_gp = end.w, p.gp_valid = true, p.gp_recorded = true, p.evaluated_since_gp = false;
  minf_ = std::numeric_limits<double>::infinity();
}

/// Runs and restarts (see the top of this file): SLSQP's stopping tests look at the step and the objective
/// change, not at the KKT conditions, so each run's end is measured and the best kept in best_, as a restart
/// can also end at a worse point.
void SlsqpRun::run_loop() {
  sf0_ = p_.sf;
  for (int restart = 0;; ++restart) {
    const int accepted_before = p_.accepted;
    r_ = nlopt_optimize(opt_, x_.data(), &minf_);
    const bool stopped_itself = r_ == NLOPT_SUCCESS || r_ == NLOPT_FTOL_REACHED || r_ == NLOPT_XTOL_REACHED ||
                                r_ == NLOPT_ROUNDOFF_LIMITED;
    if (!stopped_itself) {
      best_.error = kInf;  // a limit or a failure: report it, with the last iterate
      return;
    }
    p_.accept_pending();
    if (restart > 0 && p_.accepted <= accepted_before) return;  // stopped where it began
    const RunEnd end = measure_end(r_);
    if (!(end.error >= best_.error)) best_ = end;  // NaN-safe: a NaN error never replaces a best
    if (end.error <= 1 || restart >= o_.max_restarts) return;
    const double left = so_.time_limit_s - clock_.wall_s();
    out_of_time_ = !(left > 0);
    out_of_iterations_ = p_.accepted >= p_.max_iter;
    if (out_of_time_ || out_of_iterations_) return;
    nlopt_set_maxtime(opt_, left);
    prepare_restart(end, restart);
  }
}

/// The best run end, when there is one, is the answer (and its measure the verdict's).
void SlsqpRun::choose_result(std::optional<KktMeasure>* judged) {
  if (!std::isfinite(best_.error)) return;
  r_ = best_.r;
  x_ = best_.w;
  p_.x_accepted = best_.w, p_.f_accepted = best_.f, p_.viol_accepted = best_.viol;
  minf_ = p_.sf * best_.f;
  *judged = best_.k;
}

/// Status, native status, message and objective from NLopt's result and the run loop's limits.
void SlsqpRun::report_status(SolveSummary& s) const {
  const nlopt_result r = r_;
  s.native_status = native_name(r);
  if (const char* em = nlopt_get_errmsg(opt_)) s.message = em;
  s.status = map_nlopt(r);
  if (r == NLOPT_FORCED_STOP) {  // this backend's own stops: its max_iter, or a failed evaluation
    if (p_.forced == ForcedReason::kIterationLimit) s.status = Termination::kIterationLimit;
    if (p_.forced == ForcedReason::kIterationLimit) s.message = "max_iter = " + std::to_string(p_.max_iter) + " reached";
    if (p_.forced == ForcedReason::kEvaluationError) s.message = p_.error;
  }
  // the best run end is short of the tolerance and the limits forbade another run: report the limit
  if (out_of_time_) s.status = Termination::kTimeLimit, s.message = "time_limit_s reached before a restart";
  if (out_of_iterations_ && !out_of_time_)
    s.status = Termination::kIterationLimit,
    s.message = "max_iter = " + std::to_string(p_.max_iter) + " reached before a restart";
  if (p_.restarts > 0)
    s.message += (s.message.empty() ? "" : "; ") + std::string("restarted ") + std::to_string(p_.restarts) +
                 " time(s) with a fresh BFGS matrix" +
                 (scale_log_.empty() ? std::string() : "; objective scale per run: " + short_g(sf0_) + scale_log_);
  s.objective = minf_ / p_.sf;
}

bool SlsqpRun::solve(SolveSummary& s, std::optional<KktMeasure>* judged) {
  auto reject = [&](const std::string& msg) {
    s.status = Termination::kInvalidInput;
    s.native_status = "not_started";
    s.message = msg;
    return false;
  };
  double t_optimize = 0;
  try {
    if (std::string e = set_up_problem(); !e.empty()) return reject(e);
    opt_ = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(p_.n));
    if (!opt_) {
      s.status = Termination::kNumericalTrouble;
      s.native_status = "NLOPT_OUT_OF_MEMORY";
      s.message = "slsqp: nlopt_create failed";
      return false;
    }
    if (std::string e = set_up_nlopt(); !e.empty()) return reject(e);
    {
      ScopedTimer timer(t_optimize);
      run_loop();
      choose_result(judged);
    }
    report_status(s);
    // a full step accepted last, after which SLSQP stopped in its QP or its convergence test
    if (r_ == NLOPT_SUCCESS || r_ == NLOPT_STOPVAL_REACHED || r_ == NLOPT_FTOL_REACHED || r_ == NLOPT_XTOL_REACHED ||
        r_ == NLOPT_ROUNDOFF_LIMITED || r_ == NLOPT_FAILURE)
      p_.accept_pending();
  } catch (const std::exception& e) {
    // the NLP threw outside NLopt's callbacks (bounds, start point, sparsity)
    s.status = Termination::kNumericalTrouble;
    s.native_status = "not_started";
    s.message = std::string("slsqp: ") + e.what();
    return false;
  }
  s.t_linalg_s = std::max(0.0, t_optimize - p_.t_callbacks);
  s.iterations = std::max(0, p_.accepted);
  // The last accepted iterate is the point NLopt's convergence test judged (and what the other backends
  // return); NLopt's own answer, the lowest objective within the constraint tolerances, tends to the
  // infeasible side of those tolerances. Its point is kept only when the last iterate violates them.
  if (p_.accepted >= 0 && p_.viol_accepted <= so_.primal_tol() && std::isfinite(p_.f_accepted)) {
    s.w = p_.x_accepted;
    s.objective = p_.f_accepted;
  } else {
    s.w = x_;
  }
  s.history = std::move(p_.history);
  return true;
}

/// Judges the returned point as every backend's is judged, outside the counts and the timing; a run end
/// returned was measured so already (`judged`).
void judge(Nlp& raw, const KktOptions& ko, const std::optional<KktMeasure>& judged, SolveSummary& s) {
  const KktMeasure k = judged ? *judged : measure_kkt(raw, s.w, nullptr, ko);
  s.primal_inf = k.primal_inf;
  s.dual_inf = k.dual_inf;
  if (!std::isfinite(s.objective)) {
    try {
      s.objective = raw.objective(s.w);
    } catch (const std::exception&) {
      s.objective = std::numeric_limits<double>::quiet_NaN();
    }
  }
}

const char* restart_scaling_name(SlsqpOptions::RestartScaling r) {
  switch (r) {
    case SlsqpOptions::RestartScaling::kOff: return "off";
    case SlsqpOptions::RestartScaling::kShannoPhua: return "shanno_phua";
    case SlsqpOptions::RestartScaling::kRayleigh: break;
  }
  return "rayleigh";
}

// The SlsqpOptions a matrix or --option may set (backends/slsqp/slsqp_solver.hpp says what each does).
std::vector<OptionSpec> slsqp_option_specs() {
  const SlsqpOptions d;
  using T = OptionSpec::Type;
  return {
      {"xtol_factor", T::kNumber, 1e-6, 1.0, {}, format_number(d.xtol_factor),
       "NLopt's step test xtol_rel = xtol_abs = xtol_factor * tol"},
      {"ftol", T::kNumber, 0.0, 1e-2, {}, format_number(d.ftol),
       "NLopt's objective-change test ftol_rel = ftol_abs (a roundoff guard)"},
      {"max_restarts", T::kInteger, 0, 1000, {}, std::to_string(d.max_restarts),
       "fresh-BFGS restarts from a run's end point short of the tolerance"},
      {"restart_scaling", T::kChoice, 0, 0, {"off", "rayleigh", "shanno_phua"}, restart_scaling_name(d.restart_scaling),
       "the objective scale 1 / gamma of a restart: off, s^T y / s^T s (rayleigh), y^T y / s^T y (shanno_phua)"},
      {"max_rescale", T::kNumber, 1.0, 1e12, {}, format_number(d.max_rescale),
       "bound on gamma and 1 / gamma at one restart"},
  };
}

SlsqpOptions with_slsqp_options(SlsqpOptions o, const BackendOptions& given) {
  const std::vector<OptionSpec> specs = slsqp_option_specs();
  o.xtol_factor = given.count("xtol_factor") ? option_number(specs, given, "xtol_factor") : o.xtol_factor;
  o.ftol = given.count("ftol") ? option_number(specs, given, "ftol") : o.ftol;
  o.max_restarts = given.count("max_restarts") ? static_cast<int>(option_number(specs, given, "max_restarts")) : o.max_restarts;
  o.max_rescale = given.count("max_rescale") ? option_number(specs, given, "max_rescale") : o.max_rescale;
  const auto rs = given.find("restart_scaling");
  if (rs != given.end())
    o.restart_scaling = rs->second == "off"           ? SlsqpOptions::RestartScaling::kOff
                        : rs->second == "shanno_phua" ? SlsqpOptions::RestartScaling::kShannoPhua
                                                      : SlsqpOptions::RestartScaling::kRayleigh;
  return o;
}

class SlsqpSolver final : public Solver {
 public:
  explicit SlsqpSolver(const SlsqpOptions& o) : o_(o) {}
  std::string name() const override { return "slsqp"; }
  bool uses_exact_hessian() const override { return false; }
  std::vector<OptionSpec> option_specs() const override { return slsqp_option_specs(); }
  std::string linear_solver(const BackendOptions&) const override {
    return "NLopt SLSQP's dense least-squares QP (Householder, LSQ; no BLAS)";
  }

  // What this backend sets against NLopt's own defaults (NLopt stops by none of these tests unless asked, and
  // neither scales nor restarts), then the options a user gave.
  std::vector<OptionSetting> non_default_settings(const SolverOptions& options) const override {
    const SlsqpOptions o = with_slsqp_options(o_, check_options(options.backend));
    std::vector<OptionSetting> out = {
        {"xtol_rel = xtol_abs", format_number(step_tolerance(o, options)), "0 (off)", "throwbench"},
        {"ftol_rel = ftol_abs", format_number(o.ftol), "0 (off)", "throwbench"},
        {"constraint tolerance (unscaled; each row's is it times the row's scale)", format_number(options.primal_tol()),
         "0", "throwbench"},
        {"scaling", "objective and rows by Ipopt's gradient rule (100 / max gradient)", "none", "throwbench"},
        {"restarts (fresh BFGS) short of the KKT tolerance", std::to_string(o.max_restarts), "none", "throwbench"}};
    for (OptionSetting& s : Solver::non_default_settings(options)) out.push_back(std::move(s));
    return out;
  }

  SolveSummary solve(Nlp& raw, const SolverOptions& options) override {
    KktOptions ko;  // how every backend's point is judged
    ko.active_tol = std::max(ko.active_tol, options.primal_tol());
    std::optional<KktMeasure> judged;
    bool ran = false;
    SolveSummary s = run_solve(*this, raw, options, [&](CountingNlp& nlp, const Stopwatch& clock, SolveSummary& out) {
      out.hessian_used = HessianMode::kQuasiNewton;  // SLSQP's own BFGS matrix, always
      const SlsqpOptions o = with_slsqp_options(o_, check_options(options.backend));
      SlsqpRun run(raw, nlp, options, o, clock, ko);
      ran = run.solve(out, &judged);
    });
    if (ran) judge(raw, ko, judged, s);
    return s;
  }

 private:
  SlsqpOptions o_;
};

}  // namespace

const std::vector<std::pair<std::string, Termination>>& slsqp_statuses() {
  static const std::vector<std::pair<std::string, Termination>> list = [] {
    std::vector<std::pair<std::string, Termination>> l;
    for (const nlopt_result r : kAllResults) l.emplace_back(native_name(r), map_nlopt(r));
    return l;
  }();
  return list;
}

std::unique_ptr<Solver> make_slsqp_solver(const SlsqpOptions& options) {
  // max_rescale bounds gamma to [1 / max_rescale, max_rescale]: below 1 that interval is empty
  if (!(options.max_rescale >= 1) || !std::isfinite(options.max_rescale))
    throw std::invalid_argument("SlsqpOptions::max_rescale must be a finite number >= 1, got " +
                                std::to_string(options.max_rescale));
  return std::make_unique<SlsqpSolver>(options);
}
std::unique_ptr<Solver> make_slsqp_solver() { return make_slsqp_solver(SlsqpOptions{}); }

}  // namespace tb
