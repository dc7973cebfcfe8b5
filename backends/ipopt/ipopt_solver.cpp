// Ipopt backend: a TNLP adapter over the NLP contract (backends/nlp/nlp.hpp), for Ipopt 3.11 as Debian
// ships it (coinor-libipopt-dev, MUMPS as the linear solver). Nothing here knows about robots.
//
// Decisions, each for an honest comparison with the other backends:
// - Success means Solve_Succeeded only. The "acceptable level" heuristic is switched off
//   (acceptable_iter = 0); where Ipopt still falls back to Solved_To_Acceptable_Level (e.g. after a
//   failed restoration) that is reported as numerical trouble, with the native name kept.
// - tol is Ipopt's scaled KKT tolerance (the same meaning as the suite's KKT measure, s_max = 100).
//   The absolute tests are constr_viol_tol = primal_tol() (constraint violation is always judged
//   absolutely) and dual_inf_tol = compl_inf_tol = s_max * tol: the scaling by the multipliers may
//   forgive large multipliers, but by no more than the factor s_max.
// - mu_strategy adaptive: the barrier parameter follows the current complementarity instead of
//   restarting from mu_init = 0.1 (monotone strategy), which is what lets a primal-dual warm
//   start pay off; a warm start also sets warm_start_init_point (pushes and mu_init 1e-3, see
//   set_options; measurements in docs/decisions.md).
// - Ipopt 3.11 has no wall-clock limit (max_wall_time came with 3.14), only max_cpu_time. The wall
//   limit is enforced here in intermediate_callback (checked once per iteration, also during
//   restoration): returning false stops Ipopt with User_Requested_Stop, reported as time_limit.
// - An exception thrown by an evaluation never unwinds through Ipopt: the eval_* call returns
//   false (Ipopt cuts the step back, or stops with an error status) and the first message is kept.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpNLPScaling.hpp>
#include <IpOrigIpoptNLP.hpp>
#include <IpoptConfig.h>
#include <IpRegOptions.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <IpTNLPAdapter.hpp>

#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/nlp/run_solve.hpp"

namespace tb {
namespace {

using Ipopt::Index;
using Ipopt::Number;
using ConstMap = Eigen::Map<const Eigen::VectorXd>;
using Map = Eigen::Map<Eigen::VectorXd>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kIpoptBoundInf = 1e19;  // nlp_{lower,upper}_bound_inf: |bound| >= this is "no bound"
constexpr double kInfiniteBound = 2e19;  // what +-inf of the contract becomes (beyond kIpoptBoundInf)
constexpr double kSMax = 100.0;          // Ipopt's s_max (implementation paper, eq. 5)

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string native_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown_Status_" + std::to_string(static_cast<int>(s));
}

Termination map_status(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return Termination::kSuccess;
    case Ipopt::Maximum_Iterations_Exceeded: return Termination::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded: return Termination::kTimeLimit;
    // Only Ipopt's own convergence to a stationary point of the infeasibility is evidence of
    // infeasibility; a failed restoration phase is not: a status of its own.
    case Ipopt::Infeasible_Problem_Detected: return Termination::kInfeasible;
    case Ipopt::Restoration_Failed: return Termination::kRestorationFailed;
    case Ipopt::Diverging_Iterates: return Termination::kDiverging;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Invalid_Option: return Termination::kInvalidInput;
    // Invalid_Number_Detected is a NaN/Inf from an evaluation: an evaluation failure, not a
    // rejected problem. The acceptable level, a too-small search direction and the rest are not
    // certified optima.
    default: return Termination::kNumericalTrouble;
  }
}

constexpr Ipopt::ApplicationReturnStatus kAllStatuses[] = {
    Ipopt::Solve_Succeeded,         Ipopt::Solved_To_Acceptable_Level,   Ipopt::Infeasible_Problem_Detected,
    Ipopt::Search_Direction_Becomes_Too_Small, Ipopt::Diverging_Iterates, Ipopt::User_Requested_Stop,
    Ipopt::Feasible_Point_Found,    Ipopt::Maximum_Iterations_Exceeded,  Ipopt::Restoration_Failed,
    Ipopt::Error_In_Step_Computation, Ipopt::Maximum_CpuTime_Exceeded,   Ipopt::Not_Enough_Degrees_Of_Freedom,
    Ipopt::Invalid_Problem_Definition, Ipopt::Invalid_Option,            Ipopt::Invalid_Number_Detected,
    Ipopt::Unrecoverable_Exception, Ipopt::NonIpopt_Exception_Thrown,    Ipopt::Insufficient_Memory,
    Ipopt::Internal_Error};

/// The TNLP seen by Ipopt. Evaluations go to the CountingNlp; results are kept for the summary.
class TnlpAdapter final : public Ipopt::TNLP {
 public:
  TnlpAdapter(Nlp& nlp, const SolverOptions& options, bool exact_hessian, const Stopwatch& clock)
      : nlp_(nlp), options_(options), exact_hessian_(exact_hessian), clock_(clock) {}

  // ---- results ----
  bool finalized = false;
  Eigen::VectorXd w, lambda, z_l, z_u;
  double objective = kNaN;
  std::vector<IterationRecord> history;
  bool time_limit_hit = false;
  long eval_failures = 0;
  std::string first_eval_error;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    index_style = C_STYLE;
    return guarded("dimensions", [&] {
      n = nlp_.num_variables();
      m = nlp_.num_constraints();
      nnz_jac_g = nlp_.jacobian_sparsity().nnz();
      // With a limited-memory Hessian Ipopt never asks for eval_h.
      nnz_h_lag = exact_hessian_ ? nlp_.hessian_sparsity().nnz() : 0;
    });
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    return guarded("bounds", [&] {
      Map wl(x_l, n), wu(x_u, n), gl(g_l, m), gu(g_u, m);
      nlp_.bounds(wl, wu, gl, gu);
      auto to_ipopt = [](Map& v) {
        for (Index i = 0; i < v.size(); ++i) {
          if (v(i) == kInf) v(i) = kInfiniteBound;
          if (v(i) == -kInf) v(i) = -kInfiniteBound;
        }
      };
      to_ipopt(wl);
      to_ipopt(wu);
      to_ipopt(gl);
      to_ipopt(gu);
    });
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda_out) override {
    return guarded("starting point", [&] {
      if (init_x) {
        Map x0(x, n);
        if (options_.w0.size() == n) {
          x0 = options_.w0;
        } else {
          nlp_.initial_point(x0);
        }
      }
      // Ipopt asks for multipliers only with warm_start_init_point = yes, which is set exactly when
      // some were given; missing ones start at zero (bound multipliers are then pushed inside).
      if (init_z) {
        Map zl(z_L, n), zu(z_U, n);
        if (options_.z_l0.size() == n) zl = options_.z_l0; else zl.setZero();
        if (options_.z_u0.size() == n) zu = options_.z_u0; else zu.setZero();
      }
      if (init_lambda) {
        Map l(lambda_out, m);
        if (options_.lambda0.size() == m) l = options_.lambda0; else l.setZero();
      }
    });
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    return guarded("objective", [&] { obj_value = nlp_.objective(ConstMap(x, n)); });
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    return guarded("gradient", [&] {
      Map g(grad_f, n);
      nlp_.gradient(ConstMap(x, n), g);
    });
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    return guarded("constraints", [&] {
      Map c(g, m);
      nlp_.constraints(ConstMap(x, n), c);
    });
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {  // structure, asked once
      const Sparsity& s = nlp_.jacobian_sparsity();
      for (Index k = 0; k < nele_jac; ++k) iRow[k] = s.rows[k], jCol[k] = s.cols[k];
      return true;
    }
    return guarded("jacobian", [&] {
      Map v(values, nele_jac);
      nlp_.jacobian_values(ConstMap(x, n), v);
    });
  }

  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index m, const Number* lambda_in, bool,
              Index nele_hess, Index* iRow, Index* jCol, Number* values) override {
    if (!exact_hessian_) return false;
    if (values == nullptr) {  // structure (lower triangle), asked once
      const Sparsity& s = nlp_.hessian_sparsity();
      for (Index k = 0; k < nele_hess; ++k) iRow[k] = s.rows[k], jCol[k] = s.cols[k];
      return true;
    }
    return guarded("hessian", [&] {
      Map v(values, nele_hess);
      nlp_.hessian_values(ConstMap(x, n), obj_factor, ConstMap(lambda_in, m), v);
    });
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L, const Number* z_U, Index m,
                         const Number*, const Number* lambda_in, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    // Ipopt 3.11 treats fixed variables (w_l == w_u) as parameters and returns zero bound
    // multipliers for them; a KKT check must drop their rows (as backends/nlp/kkt.hpp does).
    finalized = true;
    if (x) w = ConstMap(x, n);
    if (z_L) z_l = ConstMap(z_L, n);
    if (z_U) z_u = ConstMap(z_U, n);
    if (lambda_in || m == 0) lambda = ConstMap(lambda_in, m);
    objective = obj_value;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr, Number inf_du,
                             Number mu, Number, Number, Number, Number alpha_pr, Index, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    IterationRecord r;
    r.iter = iter;
    r.objective = obj_value;
    r.primal_inf = inf_pr;
    r.dual_inf = inf_du;
    r.step_length = alpha_pr;  // d_norm (the callback's 7th argument) is the search direction in Ipopt's own
                               // scaled space before alpha: not the step taken; step_norm comes from the iterates
    r.barrier_mu = mu;
    r.qp_iterations = 0;
    const double* w = iterate(mode, ip_data, ip_cq);
    stamp_iteration(r, clock_, w, nlp_.num_variables());
    if (w != nullptr) {
      r.step_norm = last_w_.size() == r.w.size() ? (r.w - last_w_).lpNorm<Eigen::Infinity>() : 0.0;
      last_w_ = r.w;
    }
    if (options_.on_iteration) options_.on_iteration(r);
    history.push_back(std::move(r));
    if (clock_.wall_s() >= options_.time_limit_s) {
      time_limit_hit = true;
      return false;
    }
    return true;
  }

 private:
  // The current iterate in the NLP's own variables, or nullptr. Ipopt 3.11's callback passes none
  // (get_curr_iterate came with 3.14): in the regular mode the internal x (scaled, fixed variables removed)
  // is mapped back through the NLP scaling and the TNLP adapter; the restoration phase's iterate lives in
  // another NLP and is not given.
  const double* iterate(Ipopt::AlgorithmMode mode, const Ipopt::IpoptData* data, Ipopt::IpoptCalculatedQuantities* cq) {
    if (mode != Ipopt::RegularMode || data == nullptr || cq == nullptr || Ipopt::IsNull(data->curr())) return nullptr;
    auto* orig = dynamic_cast<Ipopt::OrigIpoptNLP*>(Ipopt::GetRawPtr(cq->GetIpoptNLP()));
    if (orig == nullptr) return nullptr;
    auto* adapter = dynamic_cast<Ipopt::TNLPAdapter*>(Ipopt::GetRawPtr(orig->nlp()));
    if (adapter == nullptr) return nullptr;
    const Ipopt::SmartPtr<const Ipopt::Vector> x = orig->NLP_scaling()->unapply_vector_scaling_x(data->curr()->x());
    iterate_.resize(nlp_.num_variables());
    adapter->ResortX(*x, iterate_.data());
    return iterate_.data();
  }

  // An exception must not unwind through Ipopt (nor MUMPS below it): it becomes a failed evaluation,
  // which Ipopt handles (a cut step in the line search, or an error status), and is recorded.
  template <class F>
  bool guarded(const char* what, F&& f) {
    try {
      f();
      return true;
    } catch (const std::exception& e) {
      record_failure(what, e.what());
    } catch (...) {
      record_failure(what, "unknown exception");
    }
    return false;
  }
  void record_failure(const char* what, const char* msg) {
    if (eval_failures++ == 0) first_eval_error = std::string(what) + ": " + msg;
  }

  Nlp& nlp_;
  const SolverOptions& options_;
  bool exact_hessian_;
  const Stopwatch& clock_;
  Eigen::VectorXd iterate_;  ///< the last iterate mapped back (iterate())
  Eigen::VectorXd last_w_;   ///< the last recorded iterate (step_norm; none across the restoration phase)
};

/// Checks what Ipopt would otherwise trust blindly (sparsity indices, warm-start sizes).
bool check_input(const Nlp& nlp, const SolverOptions& o, std::string* error) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  auto bad = [&](const std::string& msg) {
    *error = msg;
    return false;
  };
  if (n < 0 || m < 0) return bad("nlp '" + nlp.name() + "': negative dimensions");
  const Sparsity& J = nlp.jacobian_sparsity();
  if (J.rows.size() != J.cols.size()) return bad("nlp '" + nlp.name() + "': jacobian_sparsity rows/cols sizes differ");
  for (int k = 0; k < J.nnz(); ++k)
    if (J.rows[k] < 0 || J.rows[k] >= m || J.cols[k] < 0 || J.cols[k] >= n)
      return bad("nlp '" + nlp.name() + "': jacobian_sparsity entry " + std::to_string(k) + " outside " +
                 std::to_string(m) + " x " + std::to_string(n));
  if (nlp.has_exact_hessian()) {
    const Sparsity& H = nlp.hessian_sparsity();
    if (H.rows.size() != H.cols.size()) return bad("nlp '" + nlp.name() + "': hessian_sparsity rows/cols sizes differ");
    for (int k = 0; k < H.nnz(); ++k)
      if (H.cols[k] < 0 || H.rows[k] < H.cols[k] || H.rows[k] >= n)
        return bad("nlp '" + nlp.name() + "': hessian_sparsity entry " + std::to_string(k) +
                   " outside the lower triangle of " + std::to_string(n) + " x " + std::to_string(n));
  }
  auto size_ok = [](const Eigen::VectorXd& v, int expected) { return v.size() == 0 || v.size() == expected; };
  if (!size_ok(o.w0, n)) return bad("option w0: size " + std::to_string(o.w0.size()) + ", expected " + std::to_string(n));
  if (!size_ok(o.lambda0, m))
    return bad("option lambda0: size " + std::to_string(o.lambda0.size()) + ", expected " + std::to_string(m));
  if (!size_ok(o.z_l0, n))
    return bad("option z_l0: size " + std::to_string(o.z_l0.size()) + ", expected " + std::to_string(n));
  if (!size_ok(o.z_u0, n))
    return bad("option z_u0: size " + std::to_string(o.z_u0.size()) + ", expected " + std::to_string(n));
  return true;
}

/// One Ipopt option as a solve sets it: name, value as text, and who sets it ("throwbench": the mapping of
/// the common options and this file's choices; "user": SolverOptions::backend).
struct IpoptSetting {
  std::string key, value;
  const char* by;
};

/// The options the common ones and a user may not set here: what the common options (--tol, --max-iter,
/// --hessian, --print-level) decide, and the bound mapping of the NLP contract.
const char* reserved_reason(const std::string& key) {
  if (key == "tol") return "set by the common tolerance (--tol, a matrix's tol)";
  if (key == "max_iter") return "set by the common iteration limit (--max-iter, a matrix's max_iter)";
  if (key == "hessian_approximation") return "set by the common Hessian mode (--hessian, a matrix's hessian)";
  if (key == "print_level" || key == "sb" || key == "print_user_options") return "set by --print-level";
  if (key == "nlp_lower_bound_inf" || key == "nlp_upper_bound_inf")
    return "fixed: the NLP contract's infinite bounds are handed to Ipopt beyond it";
  return nullptr;
}

/// Every option a solve sets, in order (see the top of this file); the user's values replace ours.
std::vector<IpoptSetting> ipopt_settings(const SolverOptions& options, int print_level, bool exact_hessian) {
  std::vector<IpoptSetting> v;
  auto set = [&](const char* key, const std::string& value) { v.push_back({key, value, "throwbench"}); };
  set("print_level", std::to_string(print_level));
  if (print_level == 0) set("sb", "yes");  // no banner either
  set("print_user_options", "no");
  set("tol", format_number(options.tol));
  set("constr_viol_tol", format_number(options.primal_tol()));
  set("dual_inf_tol", format_number(kSMax * options.tol));
  set("compl_inf_tol", format_number(kSMax * options.tol));
  set("acceptable_iter", "0");
  set("max_iter", std::to_string(options.max_iter));
  set("linear_solver", "mumps");
  set("mu_strategy", "adaptive");
  set("nlp_lower_bound_inf", format_number(-kIpoptBoundInf));
  set("nlp_upper_bound_inf", format_number(kIpoptBoundInf));
  set("hessian_approximation", exact_hessian ? "exact" : "limited-memory");
  const bool warm_duals = options.lambda0.size() > 0 || options.z_l0.size() > 0 || options.z_u0.size() > 0;
  if (warm_duals) {
    // Start at the given primal-dual point with Ipopt's own warm-start pushes and a barrier parameter of
    // the same size, 1e-3: a warm start usually comes from a neighbouring problem (the previous goal),
    // whose point is not optimal here (measurements: docs/decisions.md).
    set("warm_start_init_point", "yes");
    for (const char* k : {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
                          "warm_start_slack_bound_frac", "warm_start_mult_bound_push", "mu_init"})
      set(k, "0.001");
  }
  for (const auto& [key, value] : options.backend) {
    bool replaced = false;
    for (IpoptSetting& s : v)
      if (s.key == key) s = {key, value, "user"}, replaced = true;
    if (!replaced) v.push_back({key, value, "user"});
  }
  return v;
}

/// A value's text as Ipopt's registered option `o` takes it; false when it is not of its type.
bool parse_full(const std::string& text, double* out) {
  if (text.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(*out);
}

/// Checks one option by Ipopt's own registry: returns its canonical text, or throws naming it.
std::string check_ipopt_option(Ipopt::RegisteredOptions& reg, const std::string& key, const std::string& value) {
  const std::string where = "ipopt." + key;
  if (const char* why = reserved_reason(key)) throw std::invalid_argument(where + ": " + why);
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> o = reg.GetOption(key);
  if (!Ipopt::IsValid(o)) throw std::invalid_argument(where + ": unknown Ipopt option (Ipopt " IPOPT_VERSION ")");
  double v = 0;
  switch (o->Type()) {
    case Ipopt::OT_Number:
      if (!parse_full(value, &v) || !o->IsValidNumberSetting(v)) {
        std::string range;
        if (o->HasLower()) range += (o->LowerStrict() ? "> " : ">= ") + fmt(o->LowerNumber());
        if (o->HasUpper()) range += (range.empty() ? "" : " and ") + std::string(o->UpperStrict() ? "< " : "<= ") + fmt(o->UpperNumber());
        throw std::invalid_argument(where + ": must be a number" + (range.empty() ? "" : " " + range) + " (got '" +
                                    value + "')");
      }
      return format_number(v);
    case Ipopt::OT_Integer:
      if (!parse_full(value, &v) || v != std::round(v) || std::abs(v) > 2e9 ||
          !o->IsValidIntegerSetting(static_cast<Index>(v))) {
        std::string range;
        if (o->HasLower()) range += ">= " + std::to_string(o->LowerInteger());
        if (o->HasUpper()) range += (range.empty() ? "" : " and ") + std::string("<= ") + std::to_string(o->UpperInteger());
        throw std::invalid_argument(where + ": must be an integer" + (range.empty() ? "" : " " + range) + " (got '" +
                                    value + "')");
      }
      return std::to_string(static_cast<Index>(v));
    case Ipopt::OT_String: {
      if (!o->IsValidStringSetting(value)) {
        std::string valid;
        for (const auto& e : o->GetValidStrings()) valid += (valid.empty() ? "" : ", ") + e.value_;
        throw std::invalid_argument(where + ": must be one of " + valid + " (got '" + value + "')");
      }
      return o->MapStringSetting(value);
    }
    case Ipopt::OT_Unknown: break;
  }
  throw std::invalid_argument(where + ": an option of unknown type");
}

/// Ipopt's registry of its options, as one application registers them (no console, nothing printed).
Ipopt::SmartPtr<Ipopt::RegisteredOptions> ipopt_registry() {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(/*create_console_out=*/false);
  return app->RegOptions();
}

/// Sets the solve's options (ipopt_settings) in `opt`, each by its registered type; returns the first
/// "key = value" Ipopt refused, or "" when it took them all.
std::string set_options(Ipopt::OptionsList& opt, Ipopt::RegisteredOptions& reg, const SolverOptions& options,
                        int print_level, bool exact_hessian) {
  for (const IpoptSetting& s : ipopt_settings(options, print_level, exact_hessian)) {
    Ipopt::SmartPtr<const Ipopt::RegisteredOption> o = reg.GetOption(s.key);
    bool ok = Ipopt::IsValid(o);
    double v = 0;
    if (ok && o->Type() == Ipopt::OT_Number) ok = parse_full(s.value, &v) && opt.SetNumericValue(s.key, v);
    else if (ok && o->Type() == Ipopt::OT_Integer)
      ok = parse_full(s.value, &v) && opt.SetIntegerValue(s.key, static_cast<Index>(v));
    else if (ok) ok = opt.SetStringValue(s.key, s.value);
    if (!ok) return s.key + " = " + s.value;
  }
  return "";
}

/// Status, point, history and statistics of a finished OptimizeTNLP into s.
void collect(Ipopt::IpoptApplication& app, Ipopt::ApplicationReturnStatus st, TnlpAdapter& tnlp, Nlp& nlp,
             const SolverOptions& options, SolveSummary& s) {
  s.native_status = native_name(st);
  s.status = map_status(st);
  if (st == Ipopt::Invalid_Option)  // refused when the algorithm was built, e.g. a linear solver not in this build
    s.message = "ipopt: an option was refused when the solve started (a linear_solver this Ipopt cannot load?)" +
                (options.backend.empty() ? std::string() : "; options given: " + options_text(options.backend));
  if (tnlp.time_limit_hit && st == Ipopt::User_Requested_Stop) {
    s.status = Termination::kTimeLimit;
    s.message = "wall-clock limit of " + fmt(options.time_limit_s) + " s reached";
  }
  if (tnlp.eval_failures > 0) {
    // A throwing evaluation is an evaluation failure whatever Ipopt made of it afterwards.
    if (s.status != Termination::kSuccess && s.status != Termination::kTimeLimit)
      s.status = Termination::kNumericalTrouble;
    if (!s.message.empty()) s.message += "; ";
    s.message += std::to_string(tnlp.eval_failures) + " failed evaluation(s), first: " + tnlp.first_eval_error;
  }

  if (tnlp.finalized) {
    s.w = tnlp.w;
    s.lambda = tnlp.lambda;
    s.z_l = tnlp.z_l;
    s.z_u = tnlp.z_u;
    // Without a single iteration (not even iterate 0) the start point was never evaluated:
    // the objective Ipopt hands over then means nothing.
    s.objective = tnlp.history.empty() ? kNaN : tnlp.objective;
  } else {
    // Ipopt stopped before the algorithm ran: report the start point.
    s.w = options.w0.size() > 0 ? options.w0 : Eigen::VectorXd(nlp.num_variables());
    if (options.w0.size() == 0) nlp.initial_point(s.w);
  }
  s.history = std::move(tnlp.history);

  Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app.Statistics();
  if (Ipopt::IsValid(stats)) {
    s.iterations = stats->IterationCount();
    double dual_inf = kNaN, constr_viol = kNaN, compl_inf = kNaN, kkt = kNaN;
    stats->Infeasibilities(dual_inf, constr_viol, compl_inf, kkt);
    s.primal_inf = constr_viol;
    s.dual_inf = dual_inf;
  } else if (!s.history.empty()) {
    s.iterations = s.history.back().iter;
  }

  // Ipopt 3.11 always times its linear algebra (the timing_statistics switch came later). Its MUMPS
  // interface leaves the numeric factorization outside LinearSystemFactorization (0 s on every solve), so
  // the sum of the LinearSystem* timers misses about half of it; StdAugSystemSolverMultiSolve encloses
  // every solve of the augmented KKT system: the matrix handed to MUMPS, analysis, numeric factorizations
  // with their inertia, back solves (and, with a limited-memory Hessian, the low-rank update's solves).
  Ipopt::SmartPtr<Ipopt::IpoptData> data = app.IpoptDataObject();
  if (Ipopt::IsValid(data)) s.t_linalg_s = data->TimingStats().StdAugSystemSolverMultiSolve().TotalWallclockTime();
}

/// One Ipopt solve on the counting NLP (the options already passed SolverOptions::IsValid).
void solve_counted(CountingNlp& nlp, const Stopwatch& clock, const SolverOptions& options, SolveSummary& s) {
  std::string error;
  bool valid;
  try {
    valid = check_input(nlp, options, &error);
  } catch (const std::exception& e) {  // the NLP failed to describe itself
    valid = false;
    error = "nlp '" + nlp.name() + "' structure: " + e.what();
  }
  if (!valid) {
    s.status = Termination::kInvalidInput;
    s.native_status = "not_started";
    s.message = "ipopt: " + error;
    return;
  }
  const bool exact_hessian = s.hessian_used == HessianMode::kExact;

  // Silent means no console journal at all: Ipopt would otherwise print option errors, which
  // it reports before print_level takes effect. Otherwise the console prints at print_level.
  const int print_level = std::max(0, std::min(12, options.print_level));
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(/*create_console_out=*/print_level > 0);
  const std::string rejected = set_options(*app->Options(), *app->RegOptions(), options, print_level, exact_hessian);
  if (!rejected.empty()) {
    s.status = Termination::kInvalidInput;
    s.native_status = "Invalid_Option";
    s.message = "ipopt: option " + rejected + " rejected";
    return;
  }
  // Initialize("") reads no ipopt.opt from the working directory: options come from here only.
  Ipopt::ApplicationReturnStatus st = app->Initialize("");
  if (st != Ipopt::Solve_Succeeded) {
    s.status = Termination::kInvalidInput;
    s.native_status = native_name(st);
    s.message = "ipopt: Initialize failed";
    return;
  }

  Ipopt::SmartPtr<TnlpAdapter> tnlp = new TnlpAdapter(nlp, options, exact_hessian, clock);
  st = app->OptimizeTNLP(Ipopt::GetRawPtr(tnlp));
  collect(*app, st, *tnlp, nlp, options, s);
}

class IpoptSolver final : public Solver {
 public:
  std::string name() const override { return "ipopt"; }

  // Options pass through to Ipopt's own registry: every name Ipopt registers, checked by its own type and
  // range, except those the common options set (reserved_reason).
  BackendOptions check_options(const BackendOptions& options) const override {
    BackendOptions out;
    if (options.empty()) return out;
    Ipopt::SmartPtr<Ipopt::RegisteredOptions> reg = ipopt_registry();
    for (const auto& [key, value] : options) out[key] = check_ipopt_option(*reg, key, value);
    return out;
  }

  // Every option a solve sets whose value differs from Ipopt's registered default.
  std::vector<OptionSetting> non_default_settings(const SolverOptions& options) const override {
    Ipopt::SmartPtr<Ipopt::RegisteredOptions> reg = ipopt_registry();
    std::vector<OptionSetting> out;
    const bool exact = options.hessian == HessianMode::kExact;
    for (const IpoptSetting& s : ipopt_settings(options, 0, exact)) {
      if (s.key == "print_level" || s.key == "sb" || s.key == "print_user_options") continue;  // output only
      Ipopt::SmartPtr<const Ipopt::RegisteredOption> o = reg->GetOption(s.key);
      if (!Ipopt::IsValid(o)) continue;
      std::string def;
      bool same = false;
      double v = 0;
      if (o->Type() == Ipopt::OT_Number) {
        def = fmt(o->DefaultNumber());
        same = parse_full(s.value, &v) && v == o->DefaultNumber();
      } else if (o->Type() == Ipopt::OT_Integer) {
        def = std::to_string(o->DefaultInteger());
        same = parse_full(s.value, &v) && v == o->DefaultInteger();
      } else {
        def = o->DefaultString();
        same = o->MapStringSetting(s.value) == def;
      }
      if (!same) out.push_back({s.key, s.value, def, s.by});
    }
    return out;
  }

  std::string linear_solver(const BackendOptions& options) const override {
    const auto it = options.find("linear_solver");
    const std::string ls = it == options.end() ? "mumps" : it->second;
    return (ls == "mumps" ? std::string("MUMPS") : ls) + " (Ipopt's linear_solver = " + ls + ")";
  }

  SolveSummary solve(Nlp& nlp, const SolverOptions& options) override {
    return run_solve(*this, nlp, options, [&](CountingNlp& counted, const Stopwatch& clock, SolveSummary& s) {
      solve_counted(counted, clock, options, s);
    });
  }
};

}  // namespace

std::unique_ptr<Solver> make_ipopt_solver() { return std::make_unique<IpoptSolver>(); }

const std::vector<std::pair<std::string, Termination>>& ipopt_statuses() {
  static const std::vector<std::pair<std::string, Termination>> list = [] {
    std::vector<std::pair<std::string, Termination>> l;
    for (const Ipopt::ApplicationReturnStatus st : kAllStatuses) l.emplace_back(native_name(st), map_status(st));
    return l;
  }();
  return list;
}

}  // namespace tb
