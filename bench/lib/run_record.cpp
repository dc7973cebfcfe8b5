#include "bench/lib/run_record.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "bench/lib/csv.hpp"

namespace tb {
namespace {
using Json = nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// JSON has no NaN or infinity: both become null.
Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// A number as to_json wrote it: null (or absent) is NaN, or `if_null` where the field says what null means.
double get_num(const Json& j, const char* key, double if_null = kNaN) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : if_null;
}
long get_count(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<long>() : 0;
}
std::string get_str(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}
bool get_bool(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_boolean() && it->get<bool>();
}
const Json& get_obj(const Json& j, const char* key) {
  static const Json kEmpty = Json::object();
  const auto it = j.find(key);
  return it != j.end() && it->is_object() ? *it : kEmpty;
}

void put_figures(Json& j, const SolveFigures& f) {
  j["iterations"] = f.iterations;
  j["objective"] = num(f.objective);
  j["primal_inf"] = num(f.primal_inf);
  j["dual_inf"] = num(f.dual_inf);
  j["wall_s"] = num(f.wall_s);
  j["cpu_s"] = num(f.cpu_s);
  j["t_eval_s"] = num(f.t_eval_s);
  j["t_linalg_s"] = num(f.t_linalg_s);
  j["f_evals"] = f.f_evals;
  j["grad_evals"] = f.grad_evals;
  j["con_evals"] = f.con_evals;
  j["jac_evals"] = f.jac_evals;
  j["hess_evals"] = f.hess_evals;
  j["rhs_evals"] = f.rhs_evals;
  j["sens_evals"] = f.sens_evals;
  j["setup_wall_s"] = num(f.setup_wall_s);
  j["setup_cpu_s"] = num(f.setup_cpu_s);
  j["check_wall_s"] = num(f.check_wall_s);
  j["check_cpu_s"] = num(f.check_cpu_s);
}

SolveFigures get_figures(const Json& j) {
  SolveFigures f;
  f.iterations = get_count(j, "iterations");
  f.objective = get_num(j, "objective");
  f.primal_inf = get_num(j, "primal_inf");
  f.dual_inf = get_num(j, "dual_inf");
  f.wall_s = get_num(j, "wall_s");
  f.cpu_s = get_num(j, "cpu_s");
  f.t_eval_s = get_num(j, "t_eval_s");
  f.t_linalg_s = get_num(j, "t_linalg_s");
  f.f_evals = get_count(j, "f_evals");
  f.grad_evals = get_count(j, "grad_evals");
  f.con_evals = get_count(j, "con_evals");
  f.jac_evals = get_count(j, "jac_evals");
  f.hess_evals = get_count(j, "hess_evals");
  f.rhs_evals = get_count(j, "rhs_evals");
  f.sens_evals = get_count(j, "sens_evals");
  f.setup_wall_s = get_num(j, "setup_wall_s", 0);
  f.setup_cpu_s = get_num(j, "setup_cpu_s", 0);
  f.check_wall_s = get_num(j, "check_wall_s", 0);
  f.check_cpu_s = get_num(j, "check_cpu_s", 0);
  return f;
}

Json verified_json(const VerifiedFigures& v) {
  return {{"primal_inf", num(v.primal_inf)},
          {"bound_violation", num(v.bound_violation)},
          {"dual_inf", num(v.dual_inf)},
          {"complementarity", num(v.complementarity)},
          {"message", v.message}};
}

// null is +infinity here: measure_kkt's value for a point it cannot measure.
VerifiedFigures get_verified(const Json& j) {
  VerifiedFigures v;
  v.primal_inf = get_num(j, "primal_inf", kInfinity);
  v.bound_violation = get_num(j, "bound_violation", kInfinity);
  v.dual_inf = get_num(j, "dual_inf", kInfinity);
  v.complementarity = get_num(j, "complementarity", kInfinity);
  v.message = get_str(j, "message");
  return v;
}

Json nlp_json(const NlpRecord& n) {
  Json j;
  j["nlp"] = n.nlp;
  j["num_variables"] = n.num_variables;
  j["num_constraints"] = n.num_constraints;
  j["nnz_jacobian"] = n.nnz_jacobian;
  j["nnz_hessian"] = n.nnz_hessian;
  j["status"] = n.status;
  j["native_status"] = n.native_status;
  j["message"] = n.message;
  j["solver_says_success"] = n.solver_says_success;
  j["success"] = n.success;
  put_figures(j, n.figures);
  j["verified"] = verified_json(n.verified);
  return j;
}

NlpRecord get_nlp(const Json& j) {
  NlpRecord n;
  n.nlp = get_str(j, "nlp");
  n.num_variables = static_cast<int>(get_count(j, "num_variables"));
  n.num_constraints = static_cast<int>(get_count(j, "num_constraints"));
  n.nnz_jacobian = get_count(j, "nnz_jacobian");
  n.nnz_hessian = get_count(j, "nnz_hessian");
  n.status = get_str(j, "status");
  n.native_status = get_str(j, "native_status");
  n.message = get_str(j, "message");
  n.solver_says_success = get_bool(j, "solver_says_success");
  n.success = get_bool(j, "success");
  n.figures = get_figures(j);
  n.verified = get_verified(get_obj(j, "verified"));
  return n;
}

// Validation's figures, by name: written and read from the one list.
struct ValidationField {
  const char* key;
  double Validation::*field;
};
constexpr ValidationField kValidationFields[] = {
    {"max_defect", &Validation::max_defect},
    {"min_margin_interval", &Validation::min_margin_interval},
    {"min_lambda_z_interval", &Validation::min_lambda_z_interval},
    {"zmp_min_interval", &Validation::zmp_min_interval},
    {"zmp_max_interval", &Validation::zmp_max_interval},
    {"max_rel_bound_violation_interval", &Validation::max_rel_bound_violation_interval},
    {"landing_error_exact_m", &Validation::landing_error_exact_m},
    {"final_speed_exact", &Validation::final_speed_exact},
    {"resim_state_diff", &Validation::resim_state_diff},
    {"resim_margin_diff", &Validation::resim_margin_diff},
    {"resim_landing_diff", &Validation::resim_landing_diff},
    {"min_margin_knots", &Validation::min_margin_knots},
    {"zmp_min_knots", &Validation::zmp_min_knots},
    {"zmp_max_knots", &Validation::zmp_max_knots},
    {"max_bound_violation", &Validation::max_bound_violation},
    {"landing_error_m", &Validation::landing_error_m},
    {"min_margin_fine", &Validation::min_margin_fine},
    {"zmp_min_fine", &Validation::zmp_min_fine},
    {"zmp_max_fine", &Validation::zmp_max_fine},
    {"final_speed", &Validation::final_speed},
    {"max_resim_deviation", &Validation::max_resim_deviation},
};

std::vector<int> get_ints(const Json& j, const char* key) {
  std::vector<int> out;
  const auto it = j.find(key);
  if (it != j.end() && it->is_array())
    for (const Json& k : *it)
      if (k.is_number_integer()) out.push_back(k.get<int>());
  return out;
}

Json validation_json(const Validation& v) {
  Json j;
  for (const ValidationField& f : kValidationFields) j[f.key] = num(v.*(f.field));
  j["max_defect_interval"] = v.max_defect_interval;
  j["bound_violation_interval"] = v.bound_violation_interval;
  j["bound_violation_variable"] = v.bound_violation_variable;
  j["nonfinite_knot"] = v.nonfinite_knot;
  j["intervals_outside_support"] = v.intervals_outside_support;
  j["knots_outside_support"] = v.knots_outside_support;
  return j;
}

Validation get_validation(const Json& j) {
  Validation v;
  for (const ValidationField& f : kValidationFields) v.*(f.field) = get_num(j, f.key);
  auto index = [&](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number_integer() ? it->get<int>() : -1;
  };
  v.max_defect_interval = index("max_defect_interval");
  v.bound_violation_interval = index("bound_violation_interval");
  v.bound_violation_variable = index("bound_violation_variable");
  v.nonfinite_knot = index("nonfinite_knot");
  v.intervals_outside_support = get_ints(j, "intervals_outside_support");
  v.knots_outside_support = get_ints(j, "knots_outside_support");
  return v;
}

Json history_json(const std::vector<HistoryRow>& history) {
  Json a = Json::array();
  for (const HistoryRow& h : history) a.push_back(history_fields(h));
  return a;
}

std::vector<HistoryRow> get_history(const Json& j) {
  std::vector<HistoryRow> rows;
  const auto it = j.find("history");
  if (it == j.end() || !it->is_array()) return rows;
  for (const Json& r : *it) {
    // Records from before the times and verified measures have their first 10 columns.
    if (!r.is_array() || r.size() < 10 || r.size() > history_columns().size()) continue;
    auto text = [&](std::size_t i) { return r[i].is_string() ? r[i].get<std::string>() : r[i].dump(); };
    HistoryRow h;
    h.nlp = text(0);
    h.it.iter = static_cast<int>(read_number(text(1)));
    h.it.objective = read_number(text(2));
    h.it.primal_inf = read_number(text(3));
    h.it.dual_inf = read_number(text(4));
    h.it.step_length = read_number(text(5));  // an empty field reads as NaN
    h.it.step_norm = read_number(text(6));
    h.it.barrier_mu = read_number(text(7));
    h.it.penalty = read_number(text(8));
    h.it.qp_iterations = static_cast<int>(read_number(text(9)));
    if (r.size() == history_columns().size()) {
      h.it.wall_s = read_number(text(10));
      h.it.cpu_s = read_number(text(11));
      h.it.kkt_primal_inf = read_number(text(12));
      h.it.kkt_dual_inf = read_number(text(13));
    }
    rows.push_back(h);
  }
  return rows;
}

NlpRecord nlp_record(const NlpRun& run) {
  const SolveSummary& s = run.summary;
  NlpRecord n;
  n.nlp = run.nlp;
  n.num_variables = run.num_variables;
  n.num_constraints = run.num_constraints;
  n.nnz_jacobian = run.nnz_jacobian;
  n.nnz_hessian = run.nnz_hessian;
  n.status = to_string(s.status);
  n.native_status = s.native_status;
  n.message = s.message;
  n.solver_says_success = s.solver_says_success();
  n.success = run.success;
  SolveFigures& f = n.figures;
  f.iterations = s.iterations;
  f.objective = s.objective;
  f.primal_inf = s.primal_inf;
  f.dual_inf = s.dual_inf;
  f.wall_s = s.wall_s;
  f.cpu_s = s.cpu_s;
  f.t_eval_s = s.t_eval_s;
  f.t_linalg_s = s.t_linalg_s;
  f.f_evals = s.evals.f;
  f.grad_evals = s.evals.grad;
  f.con_evals = s.evals.con;
  f.jac_evals = s.evals.jac;
  f.hess_evals = s.evals.hess;
  f.rhs_evals = run.integrator_stats.rhs_evals;
  f.sens_evals = run.integrator_stats.sens_evals;
  f.setup_wall_s = run.setup_wall_s;
  f.setup_cpu_s = run.setup_cpu_s;
  f.check_wall_s = run.check_wall_s;
  f.check_cpu_s = run.check_cpu_s;
  n.verified = {run.verified.primal_inf, run.verified.bound_violation, run.verified.dual_inf,
                run.verified.complementarity, run.verified.message};
  return n;
}

}  // namespace

const std::vector<ColumnDoc>& history_column_docs() {
  // One meaning per column (IterationRecord); empty where the backend does not report the figure.
  static const std::vector<ColumnDoc> c = {
      {"nlp", "", "the NLP of the pipeline: (14), (18), (20), (22), (24), (26)"},
      {"iter", "count", "iteration, 0 at the start point"},
      {"objective", "mixed", "the NLP's objective at the iterate, as the backend reports it"},
      {"primal_inf", "mixed", "the backend's own largest constraint / bound violation at the iterate"},
      {"dual_inf", "", "the backend's own stationarity error in its own scaling (Ipopt's inf_du, the SQP's scaled one; empty for SLSQP, which has none)"},
      {"step_length", "", "the line search's accepted step length alpha in [0, 1] that led to the iterate (Ipopt's alpha_pr, the SQP's alpha; empty for SLSQP: NLopt reports none)"},
      {"step_norm", "mixed", "||w_k - w_{k-1}||_inf, the step taken in the NLP's variables (every backend; 0 at the start point; for Ipopt empty in its restoration phase, whose iterates are not the NLP's)"},
      {"barrier_mu", "", "the barrier parameter mu (Ipopt; empty for the others)"},
      {"penalty", "", "the merit function's penalty parameter (SQP; empty for the others)"},
      {"qp_iterations", "count", "inner QP (interior-point) iterations since the previous iterate: the step's QP and, where the SQP steered, retried or restored, its other QPs; the last row also holds those of an iteration that ended the solve without a new iterate, so that a run's rows sum to all of them (SQP; 0 for the others)"},
      {"wall_s", "s", "wall time since the NLP's solve began, when the iterate was recorded (steady clock)"},
      {"cpu_s", "s", "the process's CPU time since the NLP's solve began, when the iterate was recorded"},
      {"kkt_primal_inf", "mixed", "the verified largest violation of bounds and constraints at the iterate (measure_kkt, as runs.csv's primal_inf), each row in its own unit; empty where the backend gives no iterate (Ipopt's restoration phase)"},
      {"kkt_dual_inf", "", "the verified scaled stationarity error at the iterate (measure_kkt with least-squares multipliers, the rule of nlp_solved, as runs.csv's dual_inf): one scaling for every backend; empty where the backend gives no iterate"},
  };
  return c;
}

const std::vector<std::string>& history_columns() {
  static const std::vector<std::string> c = [] {
    std::vector<std::string> names;
    for (const ColumnDoc& d : history_column_docs()) names.push_back(d.name);
    return names;
  }();
  return c;
}

std::vector<std::string> history_fields(const HistoryRow& h) {
  // An empty field where the backend does not report the figure (NaN), as in runs.csv.
  auto opt = [](double v) { return std::isnan(v) ? std::string() : format_number(v); };
  return {h.nlp,
          std::to_string(h.it.iter),
          format_number(h.it.objective),
          format_number(h.it.primal_inf),
          opt(h.it.dual_inf),
          opt(h.it.step_length),
          opt(h.it.step_norm),
          opt(h.it.barrier_mu),
          opt(h.it.penalty),
          std::to_string(h.it.qp_iterations),
          opt(h.it.wall_s),
          opt(h.it.cpu_s),
          opt(h.it.kkt_primal_inf),
          opt(h.it.kkt_dual_inf)};
}

void sum_over_nlps(RunRecord& record) {
  SolveFigures t;
  bool says = !record.nlps.empty();
  double verified_primal = 0, verified_dual = 0;
  for (const NlpRecord& n : record.nlps) {
    const SolveFigures& f = n.figures;
    says = says && n.solver_says_success;
    t.iterations += f.iterations;
    t.objective += f.objective;
    t.primal_inf = std::max(t.primal_inf, f.primal_inf);
    t.dual_inf = std::isnan(f.dual_inf) || std::isnan(t.dual_inf) ? kNaN : std::max(t.dual_inf, f.dual_inf);
    t.wall_s += f.wall_s;
    t.cpu_s += f.cpu_s;
    t.t_eval_s += f.t_eval_s;
    t.t_linalg_s += f.t_linalg_s;
    t.f_evals += f.f_evals;
    t.grad_evals += f.grad_evals;
    t.con_evals += f.con_evals;
    t.jac_evals += f.jac_evals;
    t.hess_evals += f.hess_evals;
    t.rhs_evals += f.rhs_evals;
    t.sens_evals += f.sens_evals;
    t.setup_wall_s += f.setup_wall_s;
    t.setup_cpu_s += f.setup_cpu_s;
    t.check_wall_s += f.check_wall_s;
    t.check_cpu_s += f.check_cpu_s;
    verified_primal = std::max(verified_primal, std::isnan(n.verified.primal_inf) ? kInfinity : n.verified.primal_inf);
    verified_dual = std::max(verified_dual, std::isnan(n.verified.dual_inf) ? kInfinity : n.verified.dual_inf);
  }
  record.total = t;
  record.solver_says_success = says;
  record.verified = VerifiedFigures{};
  record.verified.primal_inf = record.nlps.empty() ? kNaN : verified_primal;
  record.verified.dual_inf = record.nlps.empty() ? kNaN : verified_dual;
  record.verified.bound_violation = record.verified.complementarity = kNaN;
}

RunRecord make_run_record(const PipelineResult& r) {
  RunRecord rec;
  rec.scenario = r.scenario.name;
  rec.source = r.scenario.source;
  rec.approach = r.scenario.approach;
  rec.goal = r.scenario.goal;
  rec.backend = r.config.backend;
  rec.integrator = r.config.integrator;
  rec.hessian_given = r.hessian_given;
  rec.hessian_used = r.hessian_used;
  rec.tol = r.config.solver.tol;
  rec.max_iter = r.config.solver.max_iter;
  rec.options = options_text(r.config.solver.backend);
  rec.time_limit_s = r.config.solver.time_limit_s;
  const IntegratorOptions& io = r.config.integrator_options;
  rec.discretization = {{"delta", r.scenario.delta},       {"N_t", r.scenario.N_t()}, {"N_s", r.scenario.N_s()},
                        {"rk4_substeps", io.rk4_substeps}, {"rtol", io.rtol},         {"atol", io.atol},
                        {"constraints_at_interval_end", r.scenario.constraints_at_interval_end},
                        {"constraints_at_subpoints", r.scenario.constraints_at_subpoints}};
  if (!r.refine_levels.empty()) rec.discretization["refine_levels"] = r.refine_levels;
  rec.status = to_string(r.status);
  rec.nlp_solved = r.nlp_solved;
  rec.plan_consistent = r.plan_consistent;
  rec.plan_check = r.plan_check;
  if (r.execution) {
    const ExecutionResult& e = *r.execution;
    rec.executable = e.executable;
    rec.execution.check = e.reasons;
    rec.execution.landing_error_m = e.landing_error;
    rec.execution.min_support_force = std::min({e.min_f_wheel, e.min_f_rear, e.min_f_front});
    rec.execution.tracking_torque_max = e.du_max.cwiseAbs().maxCoeff();
    rec.execution.end_speed = e.end_speed;
    rec.execution.sensitivity = e.sensitivity;
  }
  for (const NlpRun& run : r.nlps) {
    rec.nlps.push_back(nlp_record(run));
    for (const IterationRecord& h : run.summary.history) rec.history.push_back({run.nlp, h});
  }
  sum_over_nlps(rec);
  rec.motion_cost = r.motion_cost;
  rec.release_index = r.release_index;
  const std::size_t k = static_cast<std::size_t>(r.release_index);
  rec.release_time = k < r.motion.t.size() ? r.motion.t[k] : kNaN;
  rec.release_position[0] = r.release.p0(0);
  rec.release_position[1] = r.release.p0(1);
  rec.release_velocity[0] = r.release.v0(0);
  rec.release_velocity[1] = r.release.v0(1);
  rec.flight_time = r.release.t_f;
  rec.landing_x = r.release.x_land;
  rec.range = r.range;
  rec.validation = r.validation;
  rec.validate_wall_s = r.validate_wall_s;
  rec.validate_cpu_s = r.validate_cpu_s;
  rec.exec_wall_s = r.exec_wall_s;
  rec.exec_cpu_s = r.exec_cpu_s;
  rec.message = r.message;
  return rec;
}

RunRecord failed_record(const std::string& status, const std::string& message, double wall_s, double cpu_s) {
  RunRecord rec;
  rec.completed = false;
  rec.status = status;
  rec.message = message;
  rec.total.wall_s = wall_s;
  rec.total.cpu_s = cpu_s;
  rec.total.objective = rec.total.primal_inf = rec.total.dual_inf = kNaN;
  rec.verified.primal_inf = rec.verified.dual_inf = rec.verified.bound_violation = rec.verified.complementarity = kNaN;
  rec.goal = rec.motion_cost = rec.release_time = rec.flight_time = rec.landing_x = rec.range = kNaN;
  rec.release_position[0] = rec.release_position[1] = rec.release_velocity[0] = rec.release_velocity[1] = kNaN;
  rec.validation = nan_validation();
  rec.plan_check = "no plan: " + status;
  return rec;
}

Json to_json(const RunRecord& r, RecordJson fields) {
  Json j;
  j["scenario"] = r.scenario;
  j["source"] = r.source;
  j["approach"] = r.approach;
  j["goal"] = num(r.goal);
  j["backend"] = r.backend;
  j["integrator"] = r.integrator;
  j["hessian"] = to_string(r.hessian_used);
  j["hessian_given"] = to_string(r.hessian_given);
  j["tol"] = r.tol;
  j["max_iter"] = r.max_iter;
  j["options"] = r.options;
  j["time_limit_s"] = r.time_limit_s;
  if (!r.discretization.is_null()) j["discretization"] = r.discretization;
  j["status"] = r.status;
  j["success"] = r.success();
  j["nlp_solved"] = r.nlp_solved;
  j["plan_consistent"] = r.plan_consistent;
  j["plan_check"] = r.plan_check;
  j["executable"] = r.executable ? Json(*r.executable) : Json(nullptr);
  if (r.executable)
    j["execution"] = {{"check", r.execution.check},
                      {"landing_error_m", num(r.execution.landing_error_m)},
                      {"min_support_force", num(r.execution.min_support_force)},
                      {"tracking_torque_max", num(r.execution.tracking_torque_max)},
                      {"end_speed", num(r.execution.end_speed)},
                      {"sensitivity", num(r.execution.sensitivity)}};
  j["solver_says_success"] = r.solver_says_success;
  Json nlps = Json::array();
  for (const NlpRecord& n : r.nlps) nlps.push_back(nlp_json(n));
  j["nlps"] = nlps;
  put_figures(j, r.total);
  j["verified"] = {{"primal_inf", num(r.verified.primal_inf)}, {"dual_inf", num(r.verified.dual_inf)}};
  j["motion_cost"] = num(r.motion_cost);
  j["release_index"] = r.release_index;
  j["release_time"] = num(r.release_time);
  j["release_position"] = {num(r.release_position[0]), num(r.release_position[1])};
  j["release_velocity"] = {num(r.release_velocity[0]), num(r.release_velocity[1])};
  j["flight_time"] = num(r.flight_time);
  j["landing_x"] = num(r.landing_x);
  j["range"] = num(r.range);
  j["validation"] = validation_json(r.validation);
  j["validate_wall_s"] = num(r.validate_wall_s);
  j["validate_cpu_s"] = num(r.validate_cpu_s);
  j["exec_wall_s"] = num(r.exec_wall_s);
  j["exec_cpu_s"] = num(r.exec_cpu_s);
  const PlanTolerances tol;  // the ones plan_consistent applied (run_pipeline's defaults)
  j["plan_tolerances"] = {{"defect", tol.defect},   {"bound", tol.bound}, {"margin", tol.margin},
                          {"landing", tol.landing}, {"rest", tol.rest}, {"accuracy_fraction", tol.accuracy_fraction}};
  j["message"] = r.message;
  if (fields == RecordJson::kResult) {
    j["history"] = history_json(r.history);
    if (!r.scenario_info.is_null()) j["scenario_info"] = r.scenario_info;
    if (r.warm_source)
      j["warm_source"] = {{"goal", r.warm_source->goal}, {"status", r.warm_source->status}, {"used", r.warm_source->used}};
  }
  return j;
}

RunRecord run_record_from_json(const Json& j) {
  if (!j.is_object() || !j.contains("nlps") || !j["nlps"].is_array())
    throw std::invalid_argument("not a run record (no nlps)");
  RunRecord r;
  r.scenario = get_str(j, "scenario");
  r.source = get_str(j, "source");
  r.approach = j.contains("approach") && j["approach"].is_number() ? j["approach"].get<int>() : -1;
  r.goal = get_num(j, "goal");
  r.backend = get_str(j, "backend");
  r.integrator = get_str(j, "integrator");
  r.hessian_used = parse_hessian_mode(get_str(j, "hessian"));
  r.hessian_given = j.contains("hessian_given") ? parse_hessian_mode(get_str(j, "hessian_given")) : r.hessian_used;
  r.tol = get_num(j, "tol");
  r.max_iter = static_cast<int>(get_count(j, "max_iter"));
  r.options = get_str(j, "options");
  r.time_limit_s = get_num(j, "time_limit_s");
  if (j.contains("discretization")) r.discretization = j["discretization"];
  r.status = get_str(j, "status");
  // Records from before the three verdicts carry only "success" (then the verified KKT rule).
  r.nlp_solved = j.contains("nlp_solved") ? get_bool(j, "nlp_solved") : get_bool(j, "success");
  r.plan_consistent = get_bool(j, "plan_consistent");
  r.plan_check = get_str(j, "plan_check");
  if (j.contains("executable") && j["executable"].is_boolean()) {
    r.executable = j["executable"].get<bool>();
    const Json& e = get_obj(j, "execution");
    r.execution.check = get_str(e, "check");
    r.execution.landing_error_m = get_num(e, "landing_error_m");
    r.execution.min_support_force = get_num(e, "min_support_force");
    r.execution.tracking_torque_max = get_num(e, "tracking_torque_max");
    r.execution.end_speed = get_num(e, "end_speed");
    r.execution.sensitivity = get_num(e, "sensitivity");
  }
  r.solver_says_success = get_bool(j, "solver_says_success");
  for (const Json& n : j["nlps"]) r.nlps.push_back(get_nlp(n));
  r.total = get_figures(j);
  const Json& ver = get_obj(j, "verified");
  r.verified.primal_inf = r.nlps.empty() ? kNaN : get_num(ver, "primal_inf", kInfinity);
  r.verified.dual_inf = r.nlps.empty() ? kNaN : get_num(ver, "dual_inf", kInfinity);
  r.verified.bound_violation = r.verified.complementarity = kNaN;
  r.motion_cost = get_num(j, "motion_cost");
  r.release_index = static_cast<int>(get_count(j, "release_index"));
  r.release_time = get_num(j, "release_time");
  for (int i = 0; i < 2; ++i) {
    const Json p = j.value("release_position", Json::array()), v = j.value("release_velocity", Json::array());
    r.release_position[i] = p.size() == 2 && p[i].is_number() ? p[i].get<double>() : kNaN;
    r.release_velocity[i] = v.size() == 2 && v[i].is_number() ? v[i].get<double>() : kNaN;
  }
  r.flight_time = get_num(j, "flight_time");
  r.landing_x = get_num(j, "landing_x");
  r.range = get_num(j, "range");
  r.validation = get_validation(get_obj(j, "validation"));
  r.validate_wall_s = get_num(j, "validate_wall_s", 0);
  r.validate_cpu_s = get_num(j, "validate_cpu_s", 0);
  r.exec_wall_s = get_num(j, "exec_wall_s", 0);
  r.exec_cpu_s = get_num(j, "exec_cpu_s", 0);
  r.message = get_str(j, "message");
  r.history = get_history(j);
  if (j.contains("scenario_info")) r.scenario_info = j["scenario_info"];
  if (j.contains("warm_source") && j["warm_source"].is_object()) {
    const Json& w = j["warm_source"];
    r.warm_source = WarmSource{get_num(w, "goal"), get_str(w, "status"), get_bool(w, "used")};
  }
  return r;
}

RunRecord record_of_child(const ChildResult& child) {
  if (child.kind != ChildResult::Kind::kOk)
    return failed_record(child_status(child.kind), child.message, child.wall_s, child.cpu_s);
  try {
    return run_record_from_json(child.value);
  } catch (const std::exception& e) {
    return failed_record("crash", std::string("unreadable result: ") + e.what(), child.wall_s, child.cpu_s);
  }
}

}  // namespace tb
