#include "bench/lib/suite_csv.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "bench/lib/run_record.hpp"

namespace tb::suite {

namespace {
// The one list of statuses (backends/nlp/solver.hpp), then the run's own.
std::string status_meaning() {
  std::string names;
  for (const TerminationInfo& t : termination_list()) names += (names.empty() ? "" : ", ") + std::string(t.name);
  return "the backend's unified status, one of " + names +
         " (docs/statuses.md: what each means and which native status maps to it; overall row: the pipeline's "
         "first failure), or the run's: timeout (killed at the hard limit), crash (the child died), error (it threw)";
}
}  // namespace

const std::vector<ColumnDoc>& runs_column_docs() {
  // The one list of runs.csv's columns, in order, with unit and meaning: runs_columns() and COLUMNS.md are
  // made from it (README "runs.csv" describes the rows).
  static const std::vector<ColumnDoc> kColumns = {
      {"run_id", "", "the run's id: scenario stem, variant, goal, backend, integrator, Hessian, tolerance tier, start, repetition (README \"The suite's files\"); its folder under runs/"},
      {"scenario", "", "the scenario's name (a file given by path: its stem), with \"@\" and the variant label for a variant, e.g. paper-a2@delta=0.05: the key of one transcribed problem"},
      {"base_scenario", "", "the scenario's name without the variant"},
      {"variant", "", "the variant label of the matrix's [sweep] (e.g. delta=0.05), empty for the scenario as its file states it"},
      {"delta_s", "s", "interval length used (the scenario's, or the variant's / flag's)"},
      {"T_t_s", "s", "throwing time used"},
      {"rk4_substeps", "count", "RK4 substeps per interval used"},
      {"rtol", "", "CVODES relative tolerance of the defects"},
      {"atol", "", "CVODES absolute tolerance of the defects"},
      {"constraints_at_interval_end", "0/1", "balance rows also at each interval's end"},
      {"constraints_at_subpoints", "count", "sub-points per interval with velocity-bound and balance rows"},
      {"approach", "", "0, 1 or 2 (spec section 7): which pipeline of NLPs"},
      {"nlp", "", "the NLP of the pipeline: (14), (18), (20), (22), (24), (26); all for the run's overall row"},
      {"n", "count", "NLP variables (overall row: the sum over the run's NLPs)"},
      {"m", "count", "NLP constraint rows, bounds not counted (overall row: the sum)"},
      {"nnz_jac", "count", "structural nonzeros of the constraint Jacobian (overall row: the sum)"},
      {"nnz_hess", "count", "structural nonzeros of the Lagrangian Hessian's lower triangle (overall row: the sum; the pattern even where the run was quasi-Newton)"},
      {"goal_m", "m", "x_goal, the landing point asked for"},
      {"backend", "", "ipopt, slsqp or sqp"},
      {"integrator", "", "rk4 or cvodes"},
      {"hessian", "", "the Hessian mode used: exact or quasi-newton"},
      {"tol", "", "the solver tolerance (and of nlp_solved's rule)"},
      {"warm_start", "", "cold, or warm (from the solution at goal + warm_goal_offset)"},
      {"options", "", "the backend's own options given (a matrix's [options.<backend>], --option backend.key=value) as key=value;... in key order, empty for none; meta.json's backends lists every setting that differs from the solver's default"},
      {"repeat", "count", "repetition, from 1"},
      {"status", "", status_meaning()},
      {"success", "0/1", "nlp_solved and plan_consistent (overall row); an NLP's row: its nlp_solved"},
      {"iterations", "count", "solver iterations (overall row: the sum)"},
      {"objective", "mixed", "the NLP's objective; overall row: the (26a) cost of the whole motion, comparable across approaches: a sum over the knots of weighted squares of velocities, base position and torques (spec section 7), no single unit"},
      {"primal_inf", "mixed", "verified largest violation of bounds and constraints (measure_kkt), in each row's own unit (m, rad, m/s, rad/s, N m); overall row: the maximum; inf where not measurable"},
      {"dual_inf", "", "verified scaled stationarity error ||grad f + J^T lambda - z_l + z_u||_inf / s_d with least-squares multipliers (one scaling for every backend); overall row: the maximum"},
      {"wall_s", "s", "the backend's solve time (wall clock; overall row: the sum; the child's lifetime for a run that returned nothing)"},
      {"cpu_s", "s", "the backend's CPU time: the process's CPU time around the backend's solve call only, as wall_s is its wall time; set-up and checks are the columns below (overall row: the sum; the child's lifetime CPU time for a run that returned nothing)"},
      {"setup_wall_s", "s", "set-up apart from the solve: building the NLP (transcription, sparsity patterns) and its start point (initial guess, warm start), wall clock (overall row: the sum over the NLPs)"},
      {"setup_cpu_s", "s", "the same set-up in CPU time"},
      {"check_wall_s", "s", "after the solve: the verified KKT measure of the returned point (nlp_solved's rule) and the unpacking of its knots, wall clock (overall row: the sum)"},
      {"check_cpu_s", "s", "the same check in CPU time"},
      {"validate_wall_s", "s", "the plan's validation (plan_consistent): the CVODES re-simulation of every interval and its check at a second tolerance, wall clock (overall row only)"},
      {"validate_cpu_s", "s", "the same validation in CPU time (overall row only)"},
      {"exec_wall_s", "s", "the closed-loop MuJoCo execution (executable), wall clock (overall row; empty when not run)"},
      {"exec_cpu_s", "s", "the same execution in CPU time (overall row; empty when not run)"},
      {"f_evals", "count", "objective evaluations"},
      {"grad_evals", "count", "gradient evaluations"},
      {"con_evals", "count", "constraint evaluations"},
      {"jac_evals", "count", "Jacobian evaluations"},
      {"hess_evals", "count", "Hessian evaluations (SLSQP: the Hessian-vector products of its restarts)"},
      {"landing_error_m", "m", "open-loop replay (the inputs from x_0, CVODES rtol 1e-10): landing x minus the goal; decides nothing (overall row)"},
      {"min_margin_knots_Nm", "N m", "smallest balance margin min(mu_r, mu_f) over the planned knots (eqs. 10-11; overall row)"},
      {"min_margin_fine_Nm", "N m", "smallest balance margin on the open-loop replay, 10 points per interval (overall row)"},
      {"max_bound_violation", "mixed", "per NLP: the verified variable-bound violation; overall row: the largest state / input bound violation of the plan, in the bound's own unit"},
      {"final_qdot_norm", "mixed", "||qdot|| at the end of the open-loop replay, Euclidean over (x_b_dot [m/s], q1_dot, q2_dot [rad/s]) (overall row)"},
      {"t_eval_s", "s", "time inside NLP evaluations (f, grad f, c, J, H, the integrator included)"},
      {"t_linalg_s", "s", "the solver's linear algebra: Ipopt's augmented-system solves (MUMPS), the SQP's KKT factorizations and solves, SLSQP's time in NLopt outside the callbacks"},
      {"rhs_evals", "count", "the integrator's right-hand side evaluations"},
      {"sens_evals", "count", "the integrator's sensitivity evaluations (CVODES)"},
      {"objective_gap", "", "|f - f_best| / max(1, |f_best|), f_best the smallest objective among nlp_solved rows of the same scenario, goal, nlp and integrator; filled when the suite ends"},
      {"solver_says_success", "0/1", "the backend's own verdict (overall row: every NLP said success)"},
      {"nlp_solved", "0/1", "the verified KKT rule at every NLP's returned point (README \"Verdicts\")"},
      {"plan_consistent", "0/1", "each interval's exact flow from its knot within the plan tolerances (overall row; empty on an NLP's row)"},
      {"executable", "0/1", "closed-loop execution in MuJoCo lands, keeps every support loaded, ends at rest (empty: not run)"},
      {"plan_check", "", "the first failed check of plan_consistent (empty when consistent)"},
      {"max_defect", "mixed", "largest ||flow_i(x_i, u_i) - x_{i+1}||_inf over the intervals (m, rad, m/s, rad/s)"},
      {"max_rel_bound_violation_interval", "", "largest bound violation along the intervals' flows (fine grid, extrema searched between its points) divided by max(1, |bound|)"},
      {"min_margin_interval_Nm", "N m", "smallest balance margin min(mu_r, mu_f) along every interval's flow (fine grid with its ends, minima searched between its points)"},
      {"min_lambda_z_interval_N", "N", "smallest normal reaction lambda_z (eq. 6) along the intervals' flows"},
      {"landing_error_exact_m", "m", "landing x of the exact release state (the last throwing interval's flow from its knot) minus the goal"},
      {"final_qdot_norm_exact", "mixed", "||qdot|| at the end of the last interval's flow from its knot, over (m/s, rad/s, rad/s)"},
      {"intervals_outside_support", "count", "intervals whose flow falls below -0.01 N m of margin or to lambda_z <= 0"},
      {"knots_outside_support", "count", "planned knots with the ZMP outside [p_r, p_f] or lambda_z <= 0"},
      {"resim_accuracy", "mixed", "largest state difference between the re-simulation at rtol 1e-10 and at 1e-8"},
      {"exec_check", "", "why the plan is not executable (empty when it is or when not run)"},
      {"exec_landing_error_m", "m", "closed-loop MuJoCo execution: landing x minus the goal"},
      {"exec_min_support_force_N", "N", "smallest normal force of the wheel and the two casters over the executed motion"},
      {"exec_tracking_torque_max_Nm", "N m", "largest torque the tracking law added to the plan"},
      {"exec_end_qdot_norm", "mixed", "||qdot|| of the executed motion at its end (m/s and rad/s)"},
      {"landing_sensitivity", "mixed", "max_i ||d x_land / d x_i|| over the knots up to release: how much feedback the plan needs"},
      {"host", "", "the machine (node) the run ran on: timings of different nodes are not comparable"},
      {"pinned_cpu", "", "the CPU the run's process was pinned to (--pin, --jobs > 1); empty: not pinned"},
  };
  return kColumns;
}

const std::vector<std::string>& runs_columns() {
  static const std::vector<std::string> kColumns = [] {
    std::vector<std::string> c;
    for (const ColumnDoc& d : runs_column_docs()) c.push_back(d.name);
    return c;
  }();
  return kColumns;
}

std::string columns_markdown() {
  auto section = [](const std::string& title, const std::vector<ColumnDoc>& docs) {
    std::string s = "## " + title + "\n\n| column | unit | meaning |\n|---|---|---|\n";
    for (const ColumnDoc& d : docs) s += "| `" + d.name + "` | " + (d.unit.empty() ? "—" : d.unit) + " | " + d.meaning + " |\n";
    return s + "\n";
  };
  std::vector<ColumnDoc> hist = {{"run_id", "", "the run (runs.csv's run_id)"}};
  hist.insert(hist.end(), history_column_docs().begin(), history_column_docs().end());
  return "# Columns of this folder's CSV files\n\n"
         "Written by throwbench from the column lists it writes (bench/lib/suite_csv.cpp, run_record.cpp). "
         "Units: `count` an integer count, `0/1` a verdict (empty: not measured), `mixed` a figure over components "
         "of different units (as said), `—` none. Numbers are the shortest text that reads back as the same "
         "double; `nan`, `inf`, `-inf` where not finite; an empty field where there is none.\n\n" +
         section("runs.csv: one row per NLP of each run and one overall row (nlp = all)", runs_column_docs()) +
         section("history.csv: every iteration of every NLP (solve's history.csv: the same without run_id)", hist);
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
  const int c_sc = runs.column("scenario"), c_goal = runs.column("goal_m"), c_nlp = runs.column("nlp"),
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
