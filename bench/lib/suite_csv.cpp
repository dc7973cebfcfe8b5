#include "bench/lib/suite_csv.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "bench/lib/run_record.hpp"

namespace tb::suite {

const std::vector<std::string>& runs_columns() {
  static const std::vector<std::string> kColumns = {
      "run_id",           "scenario",         "approach",        "nlp",           "goal",          "backend",
      "integrator",       "hessian",          "tol",             "warm_start",    "repeat",        "status",
      "success",          "iterations",       "objective",       "primal_inf",    "dual_inf",      "wall_s",
      "cpu_s",            "f_evals",          "grad_evals",      "con_evals",     "jac_evals",     "hess_evals",
      "landing_error_m",  "min_margin_knots", "min_margin_fine", "max_bound_violation", "final_speed", "t_eval_s",
      "t_linalg_s",       "rhs_evals",        "sens_evals",      "objective_gap", "solver_says_success",
      // The verdicts (README "Verdicts"): success = nlp_solved && plan_consistent; executable empty = not run.
      "nlp_solved",       "plan_consistent",  "executable",      "plan_check",
      // The measures behind plan_consistent (tb::Validation).
      "max_defect",       "max_rel_bound_violation_interval", "min_margin_interval", "min_lambda_z_interval", "landing_error_exact_m", "final_speed_exact",
      "intervals_outside_support", "knots_outside_support", "resim_accuracy",
      // The measures behind executable (closed loop in MuJoCo, bench/execute; empty when not run).
      "exec_check", "exec_landing_error_m", "exec_min_support_force", "exec_tracking_torque_max", "exec_end_speed",
      "landing_sensitivity"};
  return kColumns;
}

const std::vector<std::string>& suite_history_columns() {
  static const std::vector<std::string> kColumns = [] {
    std::vector<std::string> c = {"run_id"};
    c.insert(c.end(), history_columns().begin(), history_columns().end());
    return c;
  }();
  return kColumns;
}

int fill_objective_gap(CsvTable& runs) {
  const int c_sc = runs.column("scenario"), c_goal = runs.column("goal"), c_nlp = runs.column("nlp"),
            c_int = runs.column("integrator"), c_succ = runs.column("nlp_solved"), c_obj = runs.column("objective"),
            c_gap = runs.column("objective_gap");
  if (c_sc < 0 || c_goal < 0 || c_nlp < 0 || c_int < 0 || c_succ < 0 || c_obj < 0 || c_gap < 0) return 0;
  auto key = [&](const std::vector<std::string>& r) {
    return r[c_sc] + "\x1f" + r[c_goal] + "\x1f" + r[c_nlp] + "\x1f" + r[c_int];
  };
  std::map<std::string, double> best;
  for (const auto& r : runs.rows) {
    const double f = read_number(r[c_obj]);
    if (r[c_succ] != "1" || !std::isfinite(f)) continue;
    auto [it, inserted] = best.emplace(key(r), f);
    if (!inserted) it->second = std::min(it->second, f);
  }
  int filled = 0;
  for (auto& r : runs.rows) {
    const double f = read_number(r[c_obj]);
    const auto it = best.find(key(r));
    if (it == best.end() || !std::isfinite(f)) {
      r[c_gap].clear();
      continue;
    }
    r[c_gap] = format_number(std::abs(f - it->second) / std::max(1.0, std::abs(it->second)));
    ++filled;
  }
  return filled;
}

}  // namespace tb::suite
