#include "backends/nlp/solver.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace tb {

void stamp_iteration(IterationRecord& r, const Stopwatch& clock, const double* w, long n) {
  r.wall_s = clock.wall_s();
  r.cpu_s = clock.cpu_s();
  if (w != nullptr) r.w = Eigen::Map<const Eigen::VectorXd>(w, n);
}

const std::vector<TerminationInfo>& termination_list() {
  static const std::vector<TerminationInfo> list = {
      {Termination::kSuccess, "success", "the solver's own convergence test passed"},
      {Termination::kIterationLimit, "iteration_limit", "the iteration limit (max_iter) was reached"},
      {Termination::kTimeLimit, "time_limit", "the wall-clock limit was reached"},
      {Termination::kInfeasible, "infeasible",
       "converged to a stationary point of the constraint violation, or stopped reducing it where the "
       "linearized constraints cannot be met, with the violation above tolerance: (locally) infeasible"},
      {Termination::kRestorationFailed, "restoration_failed",
       "the feasibility restoration found no acceptable point, without evidence of infeasibility (e.g. at a "
       "feasible point the filter rejects)"},
      {Termination::kNumericalTrouble, "numerical_trouble",
       "a factorization, QP, line search or evaluation failed, or the solver stopped short of its test"},
      {Termination::kDiverging, "diverging", "the iterates diverged"},
      {Termination::kInvalidInput, "invalid_input", "the problem or the options were rejected"},
      {Termination::kUnknown, "unknown", "no status was set"},
  };
  return list;
}

std::string to_string(Termination t) {
  for (const TerminationInfo& i : termination_list())
    if (i.status == t) return i.name;
  return "unknown";
}

Termination parse_termination(const std::string& name) {
  for (const TerminationInfo& i : termination_list())
    if (name == i.name) return i.status;
  throw std::invalid_argument("status: unknown value '" + name + "'");
}

std::string to_string(HessianMode h) { return h == HessianMode::kExact ? "exact" : "quasi-newton"; }

HessianMode parse_hessian_mode(const std::string& s) {
  if (s == "exact") return HessianMode::kExact;
  if (s == "quasi-newton") return HessianMode::kQuasiNewton;
  throw std::invalid_argument("--hessian: unknown value '" + s + "' (expected exact or quasi-newton)");
}

bool SolverOptions::IsValid(std::string* error) const {
  auto bad = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(tol > 0) || !std::isfinite(tol)) return bad("tol must be a positive number");
  if (max_iter < 0) return bad("max_iter must be >= 0");
  if (!(time_limit_s > 0)) return bad("time_limit_s must be > 0");
  return true;
}

std::vector<OptionSetting> Solver::non_default_settings(const SolverOptions& options) const {
  std::vector<OptionSetting> out;
  for (const OptionSpec& spec : option_specs()) {
    const auto it = options.backend.find(spec.name);
    if (it != options.backend.end() && it->second != spec.default_value)
      out.push_back({spec.name, it->second, spec.default_value, "user"});
  }
  return out;
}

std::string SolveSummary::BriefReport() const {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s: %s (%s), %d iterations, f = %.10g, primal_inf = %.2e, dual_inf = %.2e, %.3f s",
                backend.c_str(), to_string(status).c_str(), native_status.c_str(), iterations, objective, primal_inf,
                dual_inf, wall_s);
  return buf;
}

std::string SolveSummary::FullReport() const {
  std::ostringstream os;
  os << "backend            " << backend << "\n"
     << "status             " << to_string(status) << " (native: " << native_status << ")\n";
  if (!message.empty()) os << "message            " << message << "\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.12g", objective);
  os << "objective          " << buf << "\n";
  std::snprintf(buf, sizeof buf, "%.3e / %.3e", primal_inf, dual_inf);
  os << "primal/dual inf    " << buf << "\n"
     << "iterations         " << iterations << "\n"
     << "hessian            " << to_string(hessian_given) << " given, " << to_string(hessian_used) << " used\n";
  std::snprintf(buf, sizeof buf, "%.4f s wall, %.4f s cpu (eval %.4f s, linear algebra %.4f s)", wall_s, cpu_s,
                t_eval_s, t_linalg_s);
  os << "time               " << buf << "\n"
     << "evaluations        f " << evals.f << ", grad " << evals.grad << ", c " << evals.con << ", J " << evals.jac
     << ", H " << evals.hess << "\n";
  return os.str();
}

}  // namespace tb
