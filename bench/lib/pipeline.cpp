#include "backends/factory/factory.hpp"
#include "bench/lib/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "integrators/cvodes.hpp"
#include "problem/common/clock.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/approach.hpp"

namespace tb {

namespace {

constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();  // a figure of a phase that did not run

// A run's message gathers every note of the run, "; " between them.
void append(std::string& message, const std::string& note) { message += (message.empty() ? "" : "; ") + note; }

// The throwing phase's knots followed by the stopping phase's, sharing the release knot.
Trajectory concatenate(const Trajectory& throwing, const Trajectory& stopping) {
  Trajectory m = throwing;
  const double t0 = throwing.t.empty() ? 0.0 : throwing.t.back();
  for (std::size_t i = 1; i < stopping.x.size(); ++i) {
    m.t.push_back(t0 + stopping.t[i]);
    m.x.push_back(stopping.x[i]);
  }
  m.u.insert(m.u.end(), stopping.u.begin(), stopping.u.end());
  return m;
}

using SteadyClock = std::chrono::steady_clock;

// The end of the run's budget (RunConfig::run_time_limit_s from budget_start); none: time_point::max().
SteadyClock::time_point run_deadline(const RunConfig& c, SteadyClock::time_point pipeline_start) {
  if (!(c.run_time_limit_s > 0)) return SteadyClock::time_point::max();
  return c.budget_start.value_or(pipeline_start) +
         std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(c.run_time_limit_s));
}

class Runner {
 public:
  Runner(PipelineResult& r, Solver& solver, Integrator& integrator, SteadyClock::time_point deadline)
      : r_(r), solver_(solver), integrator_(integrator), deadline_(deadline) {}

  const Stopwatch started;  // the heartbeat's elapsed time counts from here

  // Solves one NLP and records it; returns whether its point is verified solved (the nlp_solved rule), which
  // decides whether the next NLP of the approach is built from it: the chain follows the one rule, not the
  // backend's own word.
  // `start_state`: when given, the NLP's start point holds this state at every knot, at rest
  // (used for (14), whose transcription default would be the middle of its bounds).
  bool run(OcpSpec spec, const std::optional<Vec6>& start_state = std::nullopt) {
    const std::size_t index = r_.nlps.size();
    const Stopwatch setup;
    NlpRun run;
    run.nlp = spec.name;
    MultipleShootingNlp nlp(std::move(spec), integrator_);
    const int n = nlp.num_variables(), m = nlp.num_constraints();
    run.num_variables = n;
    run.num_constraints = m;
    run.nnz_jacobian = nlp.jacobian_sparsity().nnz();
    run.nnz_hessian = nlp.hessian_sparsity().nnz();

    const SolveSummary* warm = r_.config.warm_start.empty() ? nullptr : &r_.config.warm_start[index];
    SolverOptions options = start_of_solve(nlp, r_.config.solver, start_state, warm,
                                           "warm_start[" + std::to_string(index) + "] (" + run.nlp + ")");
    if (deadline_ != SteadyClock::time_point::max())  // what is left of the run's budget (1 ms: it stops at once)
      options.time_limit_s = std::min(
          options.time_limit_s,
          std::max(1e-3, std::chrono::duration<double>(deadline_ - SteadyClock::now()).count()));
    if (r_.config.heartbeat)
      options.on_iteration = [this, nlp_name = run.nlp, last = 0.0](const IterationRecord& it) mutable {
        const double t = started.wall_s();
        if (t < last + kHeartbeatPeriod) return;
        last = t;
        std::fprintf(stderr, "%s\n", heartbeat_line(nlp_name, it, t).c_str());
      };

    run.setup_wall_s = setup.wall_s();
    run.setup_cpu_s = setup.cpu_s();
    integrator_.reset_stats();
    try {
      run.summary = solver_.solve(nlp, options);
    } catch (const std::exception& e) {
      // A backend or the integrator gave up by throwing: a status, never the end of the run.
      run.summary = SolveSummary{};
      run.summary.backend = solver_.name();
      run.summary.status = Termination::kNumericalTrouble;
      run.summary.native_status = "exception";
      run.summary.message = e.what();
    }
    run.integrator_stats = integrator_.stats();
    const Stopwatch check;
    // A backend that returned no point has solved nothing: the start stands in for its figures and its
    // trajectory, but is never judged solved (it could be a solution, e.g. a warm start's).
    const bool no_point = run.summary.w.size() != n;
    if (no_point) {
      Eigen::VectorXd w0(n);
      nlp.initial_point(w0);
      run.summary.w = w0;
      if (run.summary.status == Termination::kSuccess) run.summary.status = Termination::kNumericalTrouble;
      append(r_.message, "the backend returned no point for " + run.nlp);
    }
    const double tol = r_.config.solver.tol;
    // The verification is a check of the run too (a sparse least-squares solve: seconds at 18 000 intervals):
    // past the budget it is not made, and an unverified NLP is not solved.
    const bool out_of_time = SteadyClock::now() > deadline_;
    if (out_of_time) {
      constexpr double kNotMeasured = std::numeric_limits<double>::infinity();  // as an unmeasurable point's
      run.verified.primal_inf = run.verified.dual_inf = run.verified.dual_inf_unscaled = kNotMeasured;
      run.verified.bound_violation = run.verified.complementarity = kNotMeasured;
      if (run.summary.status == Termination::kSuccess) run.summary.status = Termination::kTimeLimit;
      char msg[128];
      std::snprintf(msg, sizeof msg, "time limit of %g s reached before the verification of %s",
                    r_.config.run_time_limit_s, run.nlp.c_str());
      append(r_.message, msg);
      for (IterationRecord& h : run.summary.history) h.w.resize(0);  // the iterates are not measured either
    } else {
      run.verified = measure_kkt(nlp, run.summary.w, nullptr, verification_options(tol));
      measure_history(nlp, tol, run.summary.history);
    }
    run.success = !no_point && !out_of_time &&
                  verified_success(run.verified.primal_inf, run.verified.dual_inf, run.summary.objective, tol);
    run.trajectory = nlp.unpack(run.summary.w);
    run.check_wall_s = check.wall_s();
    run.check_cpu_s = check.cpu_s();
    r_.wall_s += run.summary.wall_s;
    r_.cpu_s += run.summary.cpu_s;
    const bool ok = run.success;
    if (run.summary.status != Termination::kSuccess && r_.status == Termination::kSuccess)
      r_.status = run.summary.status;
    r_.nlps.push_back(std::move(run));
    return ok;
  }

  const Trajectory& last() const { return r_.nlps.back().trajectory; }

 private:
  PipelineResult& r_;
  Solver& solver_;
  Integrator& integrator_;
  SteadyClock::time_point deadline_;
};

}  // namespace

SolverOptions start_of_solve(MultipleShootingNlp& nlp, const SolverOptions& base,
                             const std::optional<Vec6>& start_state, const SolveSummary* warm,
                             const std::string& where) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  SolverOptions options = base;
  options.w0.resize(0);
  options.lambda0.resize(0);
  options.z_l0.resize(0);
  options.z_u0.resize(0);
  if (start_state) {
    Eigen::VectorXd w_l(n), w_u(n), g_l(m), g_u(m), w0(n);
    nlp.bounds(w_l, w_u, g_l, g_u);
    Vec6 x = *start_state;
    x.tail<3>().setZero();
    for (int i = 0; i <= nlp.num_intervals(); ++i) w0.segment<6>(nlp.x_index(i)) = x;
    for (int i = 0; i < nlp.num_intervals(); ++i) w0.segment<3>(nlp.u_index(i)).setZero();
    nlp.set_initial_guess(w0.cwiseMax(w_l).cwiseMin(w_u));
  }
  if (warm) {
    if (warm->w.size() != n)
      throw std::invalid_argument(where + ": w has " + std::to_string(warm->w.size()) + " entries, the NLP " +
                                  std::to_string(n));
    nlp.set_initial_guess(warm->w);
    options.w0 = warm->w;
    // Multipliers only when all of them fit (a primal-only warm start otherwise).
    if (warm->lambda.size() == m && warm->z_l.size() == n && warm->z_u.size() == n) {
      options.lambda0 = warm->lambda;
      options.z_l0 = warm->z_l;
      options.z_u0 = warm->z_u;
    }
  }
  return options;
}

std::string heartbeat_line(const std::string& nlp, const IterationRecord& it, double elapsed_s) {
  char buf[256];
  char dual[48] = "";
  if (!std::isnan(it.dual_inf)) std::snprintf(dual, sizeof dual, ", dual_inf %.1e", it.dual_inf);
  std::snprintf(buf, sizeof buf, "heartbeat %s: iteration %d, f = %.6g, primal_inf %.1e%s, %.1f s", nlp.c_str(), it.iter,
                it.objective, it.primal_inf, dual, elapsed_s);
  return buf;
}

bool verified_success(double primal_inf, double dual_inf, double objective, double tol) {
  return std::isfinite(objective) && std::isfinite(primal_inf) && std::isfinite(dual_inf) &&
         primal_inf <= std::min(kVerifyFactor * tol, kVerifyPrimalMax) &&
         dual_inf <= std::min(kVerifyFactor * tol, kVerifyDualMax);
}

void check_tolerance(double tol, const std::string& where) {
  if (!(tol >= kTolMin && tol <= kTolMax)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": a tolerance must be a number in [%g, %g] (got %g)", kTolMin, kTolMax, tol);
    throw std::invalid_argument(where + buf);
  }
}

namespace {
IntegratorOptions cvodes_options(double rtol, double atol) {
  IntegratorOptions o;
  o.rtol = rtol;
  o.atol = atol;
  o.max_steps = 200000;
  return o;
}
}  // namespace

IntegratorOptions resim_options() { return cvodes_options(1e-10, 1e-12); }
IntegratorOptions resim_check_options() { return cvodes_options(1e-8, 1e-10); }

void measure_history(Nlp& nlp, double tol, std::vector<IterationRecord>& history) {
  const KktOptions options = verification_options(tol);
  for (IterationRecord& h : history) {
    if (h.w.size() != nlp.num_variables()) continue;
    const KktMeasure k = measure_kkt(nlp, h.w, nullptr, options);
    h.kkt_primal_inf = k.primal_inf;
    h.kkt_dual_inf = k.dual_inf;
    h.w.resize(0);
  }
}

KktOptions verification_options(double tol) {
  KktOptions o;
  o.active_tol = std::min(std::max(1e-4, kVerifyFactor * tol), kVerifyActiveMax);
  o.ls_regularization = 1e-13;
  return o;
}

RunConfig make_run_config(const std::string& backend, const std::string& integrator, const std::string& hessian,
                          double tol, int max_iter, double time_limit_s, int print_level) {
  RunConfig config;
  config.backend = backend;
  config.integrator = integrator;
  config.solver.tol = tol;
  config.solver.max_iter = max_iter;
  config.solver.time_limit_s = time_limit_s;
  config.solver.hessian = parse_hessian_mode(hessian);
  config.solver.print_level = print_level;
  return config;
}

void add_option_assignment(OptionsByBackend& into, const std::string& text, const std::string& where) {
  const size_t dot = text.find('.'), eq = text.find('=');
  if (dot == std::string::npos || eq == std::string::npos || dot == 0 || eq < dot + 2)
    throw std::invalid_argument(where + ": expected backend.key=value (got '" + text + "')");
  const std::string backend = text.substr(0, dot), key = text.substr(dot + 1, eq - dot - 1);
  const std::vector<std::string> known = solver_names();
  if (std::find(known.begin(), known.end(), backend) == known.end()) {
    std::string list;
    for (const std::string& n : known) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument(where + " " + backend + "." + key + ": unknown backend '" + backend + "' (known: " +
                                list + ")");
  }
  into[backend][key] = text.substr(eq + 1);
}

OptionsByBackend check_options_by_backend(const OptionsByBackend& given, const std::string& where) {
  // `where` is a prefix: "<file>: options." or "--option ".
  OptionsByBackend out;
  for (const auto& [backend, options] : given) {
    try {
      out[backend] = create_solver(backend)->check_options(options);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
  }
  return out;
}

int pipeline_length(int approach) { return static_cast<int>(approach_nlps(approach).size()); }

namespace {
// run_pipeline's checks of its input, which prepare_first_solve makes too: `s` = the scenario with config.goal,
// the solver options, the number of warm-start solutions; returns the backend, its options checked into
// `checked` (canonical text).
std::unique_ptr<Solver> checked_run(const Scenario& scenario, const RunConfig& config, Scenario& s,
                                    BackendOptions& checked) {
  s = scenario;
  if (config.goal) {
    check_goal(scenario, *config.goal, "goal");
    s.goal = *config.goal;
  }
  std::string error;
  if (!config.solver.IsValid(&error)) throw std::invalid_argument("solver options: " + error);
  check_tolerance(config.solver.tol, "solver options: tol");
  const int num_nlps = pipeline_length(s.approach);
  if (!config.warm_start.empty() && static_cast<int>(config.warm_start.size()) != num_nlps)
    throw std::invalid_argument("warm_start: " + std::to_string(config.warm_start.size()) +
                                " solutions given, approach " + std::to_string(s.approach) + " has " +
                                std::to_string(num_nlps) + " NLPs");
  std::unique_ptr<Solver> solver = config.make_solver ? config.make_solver() : create_solver(config.backend);
  try {
    checked = solver->check_options(config.solver.backend);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("options: ") + e.what());
  }
  return solver;
}
}  // namespace

FirstSolve prepare_first_solve(const Scenario& scenario, const RunConfig& config) {
  FirstSolve f;
  BackendOptions checked;
  f.solver = checked_run(scenario, config, f.scenario, checked);
  f.integrator = create_integrator(config.integrator, config.integrator_options);
  const ApproachNlp& a = approach_nlps(f.scenario.approach).front();
  f.nlp = std::make_unique<MultipleShootingNlp>(a.make(f.scenario, f.scenario.x_init), *f.integrator);
  SolverOptions base = config.solver;
  base.backend = checked;
  const std::optional<Vec6> start = a.start_at_x_init ? std::optional<Vec6>(f.scenario.x_init) : std::nullopt;
  f.options = start_of_solve(*f.nlp, base, start, config.warm_start.empty() ? nullptr : &config.warm_start.front(),
                             "warm_start[0] (" + a.name + ")");
  return f;
}

PipelineResult run_pipeline(const Scenario& scenario, const RunConfig& config) {
  PipelineResult r;
  r.config = config;
  r.hessian_given = config.solver.hessian;
  std::unique_ptr<Solver> solver = checked_run(scenario, config, r.scenario, r.config.solver.backend);
  const Scenario& s = r.scenario;
  const int num_nlps = pipeline_length(s.approach);
  std::unique_ptr<Integrator> integrator = create_integrator(config.integrator, config.integrator_options);

  r.status = Termination::kSuccess;
  const SteadyClock::time_point deadline = run_deadline(config, SteadyClock::now());
  Runner runner(r, *solver, *integrator, deadline);
  // Indices into r.nlps: the NLP whose knots start the motion (throwing phase, or both phases) and the
  // one whose knots follow from the release knot on.
  int throwing = -1, stopping = -1;
  const std::vector<ApproachNlp>& pipeline = approach_nlps(s.approach);
  for (std::size_t i = 0; i < pipeline.size(); ++i) {
    const ApproachNlp& a = pipeline[i];
    // Built from its predecessor's result, so attempted only after that one was verified solved (the loop
    // breaks).
    const Vec6 previous_end = i == 0 ? s.x_init : runner.last().x.back();
    const std::optional<Vec6> start = a.start_at_x_init ? std::optional<Vec6>(s.x_init) : std::nullopt;
    const bool ok = runner.run(a.make(s, previous_end), start);
    if (a.provides == NlpProvides::kThrowing || a.provides == NlpProvides::kBoth) throwing = static_cast<int>(i);
    if (a.provides == NlpProvides::kStopping) stopping = static_cast<int>(i);
    if (!ok) break;
  }
  // What the backend iterated with: it falls back to quasi-Newton where the NLP has no exact Hessian (CVODES)
  // or it has none of its own (SLSQP).
  r.hessian_used = r.nlps.empty() ? r.hessian_given : r.nlps.front().summary.hessian_used;
  r.nlp_solved = static_cast<int>(r.nlps.size()) == num_nlps &&
              std::all_of(r.nlps.begin(), r.nlps.end(), [](const NlpRun& n) { return n.success; });

  r.release_index = s.N_t();
  r.validation = nan_validation();
  r.plan_check = "no plan to validate";
  r.release.p0.setConstant(kNotComputed);
  r.release.v0.setConstant(kNotComputed);
  r.release.t_f = r.release.x_land = r.range = r.motion_cost = kNotComputed;
  if (throwing < 0) {
    append(r.message, "no throwing phase was attempted");
    return r;
  }
  // A failed NLP's own point is kept (it is what the backend returned); later phases are missing then.
  const Trajectory& thr = r.nlps[static_cast<std::size_t>(throwing)].trajectory;
  r.motion = stopping < 0 ? thr : concatenate(thr, r.nlps[static_cast<std::size_t>(stopping)].trajectory);
  const std::size_t k = static_cast<std::size_t>(r.release_index);
  if (r.motion.x.size() <= k) return r;
  r.release = ballistic<double>(s.robot, r.motion.x[k]);
  r.range = r.release.x_land - r.release.p0(0);
  // (26a): one figure comparable across approaches, of the whole motion only (a failed pipeline's motion can
  // end at the release knot)
  if (static_cast<int>(r.motion.u.size()) == s.N_t() + s.N_s()) r.motion_cost = ocp_cost(make_ocp_26(s), r.motion);

  // The run's budget bounds its checks too: a validation it cuts short decides nothing (time_limit, and
  // plan_check says where), and no execution starts past it.
  char budget[96];
  std::snprintf(budget, sizeof budget, "time limit of %g s", config.run_time_limit_s);
  auto out_of_time = [&](const std::string& what) {
    if (r.status == Termination::kSuccess) r.status = Termination::kTimeLimit;
    append(r.message, what);
  };
  // Physical validation with a tight CVODES, independent of the integrator the NLPs used.
  const Stopwatch validating;
  try {
    if (SteadyClock::now() > deadline) throw ValidationTimeLimit("time limit reached before the plan's validation");
    CvodesIntegrator resim(resim_options()), check(resim_check_options());
    r.validation = validate_plan(s, r.motion, r.release_index, resim, &check, PlanTolerances{}.margin, deadline);
    r.plan_check = plan_inconsistency(r.validation);
  } catch (const ValidationTimeLimit& e) {
    r.validation = nan_validation();
    r.plan_check = std::string(budget) + ": " + e.what();
    out_of_time(r.plan_check);
  } catch (const std::exception& e) {
    r.validation = nan_validation();
    r.plan_check = std::string("validation failed: ") + e.what();
    append(r.message, r.plan_check);
  }
  r.validate_wall_s = validating.wall_s();
  r.validate_cpu_s = validating.cpu_s();
  r.plan_consistent = r.plan_check.empty();
  if (config.execute && r.nlp_solved && SteadyClock::now() > deadline) {
    out_of_time(std::string(budget) + " reached before the execution: not run");
  } else if (config.execute && r.nlp_solved) {
    const Stopwatch executing;
    try {
      r.execution = execute_plan(make_plan(s, r.motion, r.release_index));
      r.execution->samples.clear();
    } catch (const std::exception& e) {
      // attempted and failed: not executable (not 'not run'), the reason in exec_check
      r.execution = failed_execution(e.what());
      append(r.message, r.execution->reasons);
    }
    r.exec_wall_s = executing.wall_s();
    r.exec_cpu_s = executing.cpu_s();
  }
  return r;
}

PipelineResult run_pipeline_refined(const Scenario& scenario, const RunConfig& config, int max_levels) {
  if (max_levels < 1) throw std::invalid_argument("--refine: needs at least 1 level (got " + std::to_string(max_levels) + ")");
  if (max_levels > 1 && config.integrator != "rk4")
    throw std::invalid_argument("--refine: doubles rk4_substeps, so needs --integrator rk4 (got " + config.integrator + ")");
  Scenario s = scenario;
  RunConfig c = config;
  if (!c.budget_start) c.budget_start = std::chrono::steady_clock::now();  // the levels share one budget
  std::vector<int> levels;
  double wall = 0, cpu = 0;
  for (int level = 1;; ++level) {
    c.integrator_options.rk4_substeps = s.integrator_options.rk4_substeps = config.integrator_options.rk4_substeps
                                                                             << (level - 1);
    levels.push_back(c.integrator_options.rk4_substeps);
    PipelineResult r = run_pipeline(s, c);
    wall += r.wall_s;
    cpu += r.cpu_s;
    if (level == max_levels || !r.nlp_solved || r.plan_consistent) {
      r.refine_levels = levels;
      r.wall_s = wall;
      r.cpu_s = cpu;
      return r;
    }
    c.warm_start.clear();
    for (const NlpRun& n : r.nlps) c.warm_start.push_back(n.summary);
  }
}

}  // namespace tb
