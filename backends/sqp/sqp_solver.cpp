// The sqp backend's Solver: one SqpRun per solve (backends/sqp/sqp_run.hpp), its statuses and timings.
#include "backends/sqp/sqp_solver.hpp"

#include <exception>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "backends/nlp/run_solve.hpp"
#include "backends/sqp/sqp_run.hpp"

namespace tb {
namespace {

using sqp::InputError;
using sqp::SqpRun;

// Every SqpOptions field a matrix or --option may set, by name, with its accepted range and meaning: the one
// list the option specs, the checks and the application come from. f(name, field, min, max, meaning).
template <class F>
void visit_sqp_options(SqpOptions& o, F&& f) {
  f("backtrack", o.backtrack, 0.01, 0.99, "step-length reduction factor per rejected trial");
  f("second_order_correction", o.second_order_correction, 0, 0, "try a second-order correction when the full step is rejected");
  f("nu_qp_factor", o.nu_qp_factor, 1.0, 1e12, "elastic weight floor relative to max(1, ||grad f||_inf)");
  f("steering", o.steering, 0, 0, "raise the elastic weight where the linearization is not met");
  f("steering_fraction", o.steering_fraction, 0.0, sqp::kSteeringFractionMax, "steer only where the step leaves more than this fraction of theta elastic (0: wherever a row is elastic)");
  f("gamma_theta", o.gamma_theta, 1e-12, 0.5, "filter: sufficient decrease of theta");
  f("gamma_phi", o.gamma_phi, 1e-12, 0.5, "filter: sufficient decrease of f against theta");
  f("eta_phi", o.eta_phi, 1e-12, 0.5, "Armijo fraction for f-steps");
  f("gamma_alpha", o.gamma_alpha, 1e-6, 1.0, "safety factor of the smallest step length");
  f("kappa_soc", o.kappa_soc, 0.01, 1.0, "a second-order correction must reduce the trial point's theta by this factor");
  f("restoration_zeta", o.restoration_zeta, 1e-12, 1e3, "weight of the proximal term of the feasibility QP");
  f("max_restoration_steps", o.max_restoration_steps, 0, 100000, "restoration steps before giving up");
  f("s_max", o.s_max, 1.0, 1e6, "Ipopt's s_max of the KKT error scaling");
  f("nlp_scaling_max_gradient", o.nlp_scaling_max_gradient, 1e-3, 1e12, "gradient-based scaling of the measured KKT error");
  f("qp_max_iter", o.qp.max_iter, 1, 10000, "interior-point iterations per QP");
  f("qp_tol", o.qp.tol, 1e-16, 1e-4, "the QP's relative tolerance on residuals and complementarity");
  f("qp_jump_start", o.qp.jump_start, 0, 0, "Mehrotra-style starting point of the QP");
  f("qp_stall_iter", o.qp.stall_iter, 1, 1000, "consecutive steps shorter than 1e-6 that end a QP as stalled");
  f("qp_bound_push", o.qp.bound_push, 1e-12, 0.5, "initial distance of the QP's step from its bounds");
  f("qp_tau_min", o.qp.tau_min, 0.5, 0.999999, "fraction to the boundary: max(tau_min, 1 - mu)");
  f("qp_refinement_steps", o.qp.refinement_steps, 0, 100, "iterative refinement steps per KKT solve");
  f("qp_refinement_factor", o.qp.refinement_factor, 1e-8, 1.0, "refinement stops at this factor times the QP's tolerance");
  f("qp_static_reg", o.qp.static_reg, 0.0, 1.0, "lower bound on the QP's diagonal of decoupled directions");
  f("qp_delta_first", o.qp.delta_first, 1e-20, 1e10, "first nonzero inertia-correction delta");
  f("qp_predict_active_set", o.qp.predict_active_set, 0, 0, "first try the QP on the active set its start multipliers predict");
  f("qp_warm_face_repairs", o.qp.warm_face_repairs, 0, 100, "in a solve given start multipliers: corrections of a rejected predicted active set per QP before its interior point");
  f("qp_warm_point", o.qp.warm_point, 0, 0, "in a solve given start multipliers: the QPs' interior point starts from them, shifted to products >= mu_w");
  f("qp_warm_mu", o.qp.warm_mu, 1e-12, 1.0, "mu_w of qp_warm_point, relative to 1 + sigma |g|_inf");
}

const char* ordering_name(sqp::KktOrdering k) { return k == sqp::KktOrdering::kAmd ? "amd" : "dual_first"; }

std::vector<OptionSpec> sqp_option_specs() {
  SqpOptions defaults;
  std::vector<OptionSpec> specs;
  visit_sqp_options(defaults, [&](const char* name, auto& field, double lo, double hi, const char* meaning) {
    using T = std::decay_t<decltype(field)>;
    OptionSpec s;
    s.name = name;
    s.meaning = meaning;
    s.min = lo;
    s.max = hi;
    if constexpr (std::is_same_v<T, bool>) {
      s.type = OptionSpec::Type::kBool;
      s.default_value = field ? "true" : "false";
    } else if constexpr (std::is_same_v<T, int>) {
      s.type = OptionSpec::Type::kInteger;
      s.default_value = std::to_string(field);
    } else {
      s.type = OptionSpec::Type::kNumber;
      s.default_value = format_number(field);
    }
    specs.push_back(s);
  });
  OptionSpec ord;
  ord.name = "ordering";
  ord.type = OptionSpec::Type::kChoice;
  ord.choices = {"dual_first", "amd"};
  ord.default_value = ordering_name(defaults.ordering);
  ord.meaning = "fill-reducing ordering of the KKT matrix (ldl): CAMD with the constraint rows first, or plain AMD";
  specs.push_back(ord);
  OptionSpec ls;
  ls.name = "qp_linear_solver";
  ls.type = OptionSpec::Type::kChoice;
  ls.choices = {"riccati", "ldl"};
  ls.default_value = defaults.qp_linear_solver == sqp::QpLinearSolver::kLdl ? "ldl" : "riccati";
  ls.meaning = "the QP's Newton systems: sparse LDL, or a Riccati recursion over the NLP's stages where it offers a stage view (else LDL)";
  specs.push_back(ls);
  return specs;
}

// The options a solve runs with: `base` with the given (checked, canonical) values applied.
SqpOptions with_backend_options(SqpOptions o, const BackendOptions& given) {
  visit_sqp_options(o, [&](const char* name, auto& field, double, double, const char*) {
    using T = std::decay_t<decltype(field)>;
    const auto it = given.find(name);
    if (it == given.end()) return;
    if constexpr (std::is_same_v<T, bool>) field = it->second == "true";
    else if constexpr (std::is_same_v<T, int>) field = std::stoi(it->second);
    else field = std::stod(it->second);
  });
  const auto ord = given.find("ordering");
  if (ord != given.end()) o.ordering = ord->second == "amd" ? sqp::KktOrdering::kAmd : sqp::KktOrdering::kDualFirst;
  const auto ls = given.find("qp_linear_solver");
  if (ls != given.end())
    o.qp_linear_solver = ls->second == "ldl" ? sqp::QpLinearSolver::kLdl : sqp::QpLinearSolver::kRiccati;
  return o;
}

class SqpSolver final : public Solver {
 public:
  explicit SqpSolver(const SqpOptions& o) : o_(o) {}
  std::string name() const override { return "sqp"; }
  std::vector<OptionSpec> option_specs() const override { return sqp_option_specs(); }
  std::string linear_solver(const BackendOptions& options) const override {
    const auto it = options.find("ordering");
    const bool amd = it != options.end() ? it->second == "amd" : o_.ordering == sqp::KktOrdering::kAmd;
    const auto ls = options.find("qp_linear_solver");
    const bool ldl = ls != options.end() ? ls->second == "ldl" : o_.qp_linear_solver == sqp::QpLinearSolver::kLdl;
    const std::string sparse = std::string("SuiteSparse LDL (sparse LDL^T of the QP's KKT matrix, ") +
                               (amd ? "AMD ordering" : "CAMD ordering, constraint rows first") + "; no BLAS)";
    return ldl ? sparse : "Riccati recursion over the stages (Eigen, no BLAS) where the NLP offers a stage view, else " + sparse;
  }

  SolveSummary solve(Nlp& inner, const SolverOptions& options) override {
    return run_solve(*this, inner, options, [&](CountingNlp& nlp, const Stopwatch& clock, SolveSummary& s) {
      const SqpOptions o = with_backend_options(o_, check_options(options.backend));
      SqpRun run(nlp, options, o, clock);
      try {
        run.run(s);
      } catch (const InputError& e) {
        sqp::set_status(s, "invalid_input", std::string("sqp: ") + e.what());
      } catch (const std::exception& e) {
        // Evaluations that throw or return NaN / Inf end the solve with the last accepted point.
        sqp::set_status(s, "evaluation_error", std::string("sqp: ") + e.what());
        try {
          run.fill(s);
        } catch (...) {
        }
      } catch (...) {
        sqp::set_status(s, "evaluation_error", "sqp: unknown exception");
      }
    });
  }

 private:
  SqpOptions o_;
};

}  // namespace

const std::vector<std::pair<std::string, Termination>>& sqp_statuses() {
  static const std::vector<std::pair<std::string, Termination>> list = {
      {"converged", Termination::kSuccess},
      {"max_iter", Termination::kIterationLimit},
      {"time_limit", Termination::kTimeLimit},
      {"infeasible_stationary", Termination::kInfeasible},
      {"restoration_failure", Termination::kRestorationFailed},
      {"line_search_failure", Termination::kNumericalTrouble},
      {"qp_failure", Termination::kNumericalTrouble},
      {"evaluation_error", Termination::kNumericalTrouble},
      {"invalid_problem", Termination::kInvalidInput},
      {"invalid_input", Termination::kInvalidInput},
  };
  return list;
}

Termination sqp_termination(const std::string& native_status) {
  for (const auto& [name, status] : sqp_statuses())
    if (name == native_status) return status;
  throw std::logic_error("sqp: native status '" + native_status + "' is not in sqp_statuses()");
}

std::unique_ptr<Solver> make_sqp_solver(const SqpOptions& options) { return std::make_unique<SqpSolver>(options); }
std::unique_ptr<Solver> make_sqp_solver() { return make_sqp_solver(SqpOptions{}); }

}  // namespace tb
