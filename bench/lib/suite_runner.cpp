#include "bench/lib/suite_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "bench/lib/folder_lock.hpp"
#include "bench/lib/isolation.hpp"
#include "bench/lib/output_guard.hpp"
#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_meta.hpp"
#include "problem/common/clock.hpp"

namespace tb::suite {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {



std::string clock_text(double s) {
  const long t = std::lround(std::max(0.0, s));
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

// The discretization the run used (its record's), else what its variant sets (a run that returned nothing).
void set_discretization_columns(CsvRow& row, const RunSpec& run, const RunRecord& record) {
  const Json& d = record.discretization;
  auto num = [&d](const char* key) -> std::optional<double> {
    if (d.is_object() && d.contains(key) && d[key].is_number()) return d[key].get<double>();
    return std::nullopt;
  };
  auto put = [&row](const char* column, std::optional<double> used, auto variant) {
    if (!used && variant) used = static_cast<double>(*variant);
    if (used) row.set(column, *used);
  };
  const std::optional<double> delta = num("delta"), N_t = num("N_t");
  put("delta_s", delta, run.variant.delta);
  put("T_t_s", delta && N_t ? std::optional<double>(*delta * *N_t) : std::nullopt, run.variant.T_t);
  put("rk4_substeps", num("rk4_substeps"), run.variant.rk4_substeps);
  put("rtol", num("rtol"), run.variant.rtol);
  put("atol", num("atol"), run.variant.atol);
  put("constraints_at_subpoints", num("constraints_at_subpoints"), run.variant.constraints_at_subpoints);
  if (d.is_object() && d.contains("constraints_at_interval_end") && d["constraints_at_interval_end"].is_boolean())
    row.set("constraints_at_interval_end", d["constraints_at_interval_end"].get<bool>());
  else if (run.variant.constraints_at_interval_end)
    row.set("constraints_at_interval_end", *run.variant.constraints_at_interval_end);
}

CsvRow common_row(const RunSpec& run, const RunRecord& record) {
  CsvRow row(&runs_columns());
  row.set("run_id", run.run_id)
      .set("scenario", run.scenario_label())
      .set("base_scenario", run.scenario_name())
      .set("variant", run.variant.label())
      .set("approach", record.approach >= 0 ? std::to_string(record.approach) : std::string())
      .set("goal_m", record.goal)
      .set("backend", run.backend)
      .set("integrator", run.integrator)
      .set("hessian", run.hessian)
      .set("tol", run.tol.tol)
      .set("warm_start", run.warm_start ? "warm" : "cold")
      .set("repeat", run.repeat);
  set_discretization_columns(row, run, record);
  return row;
}

// The NLP's size: n, m and the structural nonzeros.
void set_size(CsvRow& row, long n, long m, long nnz_jac, long nnz_hess) {
  row.set("n", n).set("m", m).set("nnz_jac", nnz_jac).set("nnz_hess", nnz_hess);
}

// The columns a figure set fills (per NLP: its own; overall: the sums).
void set_figures(CsvRow& row, const SolveFigures& f) {
  row.set("iterations", f.iterations)
      .set("wall_s", f.wall_s)
      .set("cpu_s", f.cpu_s)
      .set("f_evals", f.f_evals)
      .set("grad_evals", f.grad_evals)
      .set("con_evals", f.con_evals)
      .set("jac_evals", f.jac_evals)
      .set("hess_evals", f.hess_evals)
      .set("t_eval_s", f.t_eval_s)
      .set("t_linalg_s", f.t_linalg_s)
      .set("rhs_evals", f.rhs_evals)
      .set("sens_evals", f.sens_evals);
}

// The progress line's verdict: success (nlp_solved and plan_consistent), or which one failed.
const char* verdict_text(const RunRecord& r) {
  if (r.success()) return "success     ";
  return r.nlp_solved ? "INCONSISTENT" : "NOT SOLVED  ";
}

const std::string& or_unknown(const std::string& status) {
  static const std::string kUnknown = "unknown";
  return status.empty() ? kUnknown : status;
}

}  // namespace

std::vector<CsvRow> rows_for_run(const RunSpec& run, const RunRecord& record) {
  std::vector<CsvRow> rows;
  CsvRow all = common_row(run, record);
  all.set("nlp", "all").set("status", or_unknown(record.status));
  if (!record.completed) {
    all.set("success", false).set("nlp_solved", false).set("plan_consistent", false).set("solver_says_success", false);
    all.set("plan_check", record.plan_check);
    all.set("wall_s", record.total.wall_s).set("cpu_s", record.total.cpu_s);
    rows.push_back(all);
    return rows;
  }
  long n_sum = 0, m_sum = 0, jac_sum = 0, hess_sum = 0;
  for (const NlpRecord& n : record.nlps) {
    CsvRow row = common_row(run, record);
    set_figures(row, n.figures);
    set_size(row, n.num_variables, n.num_constraints, n.nnz_jacobian, n.nnz_hessian);
    n_sum += n.num_variables;
    m_sum += n.num_constraints;
    jac_sum += n.nnz_jacobian;
    hess_sum += n.nnz_hessian;
    // The verified figures (measure_kkt with least-squares multipliers), not the solver's own.
    row.set("nlp", n.nlp.empty() ? "?" : n.nlp)
        .set("status", or_unknown(n.status))
        .set("success", n.success)  // an NLP alone has no plan: its success is its nlp_solved
        .set("nlp_solved", n.success)
        .set("objective", n.figures.objective)
        .set("primal_inf", n.verified.primal_inf)
        .set("dual_inf", n.verified.dual_inf)
        .set("max_bound_violation", n.verified.bound_violation)
        .set("solver_says_success", n.solver_says_success);
    rows.push_back(row);
  }
  const bool any = !record.nlps.empty();
  const double nan = std::nan("");
  set_figures(all, record.total);
  if (any) set_size(all, n_sum, m_sum, jac_sum, hess_sum);
  // The (26a) cost of the whole motion; the NLPs' sum where the motion has none.
  const double objective = std::isfinite(record.motion_cost) ? record.motion_cost : record.total.objective;
  const Validation& v = record.validation;
  all.set("success", record.success())
      .set("nlp_solved", record.nlp_solved)
      .set("plan_consistent", record.plan_consistent)
      .set("plan_check", record.plan_check)
      .set("max_defect", v.max_defect)
      .set("max_rel_bound_violation_interval", v.max_rel_bound_violation_interval)
      .set("min_margin_interval_Nm", v.min_margin_interval)
      .set("min_lambda_z_interval_N", v.min_lambda_z_interval)
      .set("landing_error_exact_m", v.landing_error_exact_m)
      .set("final_qdot_norm_exact", v.final_speed_exact)
      .set("intervals_outside_support", static_cast<long>(v.intervals_outside_support.size()))
      .set("knots_outside_support", static_cast<long>(v.knots_outside_support.size()))
      .set("resim_accuracy", v.resim_state_diff)
      .set("objective", any ? objective : nan)
      .set("primal_inf", any ? record.verified.primal_inf : nan)
      .set("dual_inf", any ? record.verified.dual_inf : nan)
      .set("solver_says_success", record.solver_says_success)
      .set("landing_error_m", record.validation.landing_error_m)
      .set("min_margin_knots_Nm", record.validation.min_margin_knots)
      .set("min_margin_fine_Nm", record.validation.min_margin_fine)
      .set("max_bound_violation", record.validation.max_bound_violation)
      .set("final_qdot_norm", record.validation.final_speed);
  if (record.executable) {
    const RunRecord::Execution& e = record.execution;
    all.set("executable", *record.executable)
        .set("exec_check", e.check)
        .set("exec_landing_error_m", e.landing_error_m)
        .set("exec_min_support_force_N", e.min_support_force)
        .set("exec_tracking_torque_max_Nm", e.tracking_torque_max)
        .set("exec_end_qdot_norm", e.end_speed)
        .set("landing_sensitivity", e.sensitivity);
  }
  rows.push_back(all);
  return rows;
}

std::vector<std::vector<std::string>> history_rows_for_run(const RunSpec& run, const RunRecord& record) {
  std::vector<std::vector<std::string>> rows;
  for (const HistoryRow& h : record.history) {
    std::vector<std::string> r = {run.run_id};
    const std::vector<std::string> f = history_fields(h);
    r.insert(r.end(), f.begin(), f.end());
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<std::string> completed_run_ids(const CsvTable& runs) {
  std::vector<std::string> ids;
  const int c_id = runs.column("run_id"), c_nlp = runs.column("nlp");
  if (c_id < 0 || c_nlp < 0) return ids;
  for (const auto& r : runs.rows)
    if (r[c_nlp] == "all") ids.push_back(r[c_id]);
  return ids;
}

namespace {

// Every scenario (and variant) loads before anything runs: bad input is refused up front. A sweep value
// equal to the scenario's own is no variant: those runs are the plain scenario's.
std::vector<RunSpec> plan_runs(const Matrix& matrix, int repeat, const ScenarioDescriber& describe,
                               std::map<std::string, ScenarioInfo>& infos) {
  std::vector<RunSpec> runs;
  std::set<std::string> ids;
  for (RunSpec r : expand_runs(matrix, repeat)) {
    if (!infos.count(r.scenario_label())) infos[r.scenario_label()] = describe(r);
    const ScenarioInfo info = infos[r.scenario_label()];
    auto same = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b)); };
    if (r.variant.delta && same(*r.variant.delta, info.delta)) r.variant.delta.reset();
    if (r.variant.T_t && same(*r.variant.T_t, info.T_t)) r.variant.T_t.reset();
    r.run_id = configuration_id(r) + "_r" + std::to_string(r.repeat);
    if (!infos.count(r.scenario_label())) infos[r.scenario_label()] = info;
    if (ids.insert(r.run_id).second) runs.push_back(r);
  }
  return runs;
}

// Rewrites `path` without the rows of runs not in `done` (column `id_column`).
void keep_only(const std::string& path, const std::string& id_column, const std::set<std::string>& done) {
  CsvTable t = read_csv(path);
  const int c_id = t.column(id_column);
  if (c_id < 0) return;
  const size_t before = t.rows.size();
  std::erase_if(t.rows, [&](const auto& r) { return !done.count(r[c_id]); });
  if (t.rows.size() != before) write_csv_atomic(path, t);
}

// Resume: the complete runs (those with their overall row); rows of a run cut off mid-write are dropped so
// that it is redone.
std::set<std::string> resume_done(const std::string& runs_path, const std::string& hist_path) {
  std::set<std::string> done;
  const CsvTable existing = read_csv(runs_path);
  if (!existing.header.empty() && existing.header != runs_columns())
    throw std::invalid_argument("--resume: " + runs_path + " has other columns than this version writes");
  for (const std::string& id : completed_run_ids(existing)) done.insert(id);
  keep_only(runs_path, "run_id", done);
  keep_only(hist_path, "run_id", done);
  return done;
}

// What changes a run's result beyond its run id (which names scenario, variant, goal, backend, integrator,
// Hessian mode, tier, start and repetition): the matrix's other settings and the scenario files' texts
// (FNV-1a of each). A resumed suite must match the folder's, or it would count other work as done.
Json run_settings(const Matrix& effective) {
  Json files = Json::object();
  for (const std::string& sc : effective.scenarios) {
    std::stringstream ss;
    try {
      std::ifstream in(resolve_scenario_path(sc), std::ios::binary);
      ss << in.rdbuf();
    } catch (const std::invalid_argument&) {
      // not a scenario file (the describer decides what the runs are): its name stands for it
      ss << sc;
    }
    std::uint64_t h = 14695981039346656037ull;
    for (const unsigned char c : ss.str()) h = (h ^ c) * 1099511628211ull;
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    files[sc] = hex;
  }
  return {{"max_iter", effective.max_iter},   {"timeout_s", effective.timeout_s},
          {"execute", effective.execute},     {"warm_goal_offset", effective.warm_goal_offset},
          {"scenario_files", files}};
}

// --resume: the folder's recorded settings (meta.json's run_settings) must be this suite's; the first
// difference is named. A folder written before run_settings existed is resumed as it is.
void check_same_work(const std::string& meta_path, const Json& now, const std::string& out_dir) {
  Json old;
  try {
    std::ifstream in(meta_path);
    if (!in) return;
    in >> old;
  } catch (const std::exception&) {
    return;  // an unreadable meta.json is replaced
  }
  if (!old.contains("run_settings")) return;
  const Json& was = old["run_settings"];
  for (const auto& [key, value] : now.items()) {
    if (key == "scenario_files") {
      for (const auto& [sc, hash] : value.items())
        if (was.contains(key) && was[key].contains(sc) && was[key][sc] != hash)
          throw std::invalid_argument("--resume: " + out_dir + " was run with another " + sc +
                                      " scenario file (its text changed since); choose another folder");
      continue;
    }
    if (was.contains(key) && was[key] != value)
      throw std::invalid_argument("--resume: " + out_dir + " was run with " + key + " = " + was[key].dump() +
                                  ", this suite has " + value.dump() + "; choose another folder");
  }
}

// meta.json: written at the start; a resumed suite records when it was resumed.
void write_meta(const std::string& meta_path, const Matrix& effective, const SuiteOptions& options, size_t planned) {
  Json meta = collect_meta(effective, options.command_line);
  meta["timeout_s"] = effective.timeout_s;
  meta["planned_runs"] = planned;
  meta["run_settings"] = run_settings(effective);
  // The rule behind nlp_solved (README "Verdicts"), with the limits no tolerance loosens.
  meta["verified_rule"] = {{"factor", kVerifyFactor},
                           {"tol_range", {kTolMin, kTolMax}},
                           {"primal_inf_max", kVerifyPrimalMax},
                           {"dual_inf_max", kVerifyDualMax},
                           {"active_tol_max", kVerifyActiveMax},
                           {"rule", "primal_inf <= min(factor * tol, primal_inf_max), dual_inf <= min(factor * tol, "
                                    "dual_inf_max), objective finite"}};
  if (options.resume && fs::exists(meta_path)) {
    try {
      std::ifstream in(meta_path);
      Json old;
      in >> old;
      Json resumed = old.value("resumed", Json::array());
      resumed.push_back(meta["date"]);
      old["resumed"] = resumed;
      meta = old;
    } catch (const std::exception&) {
      // an unreadable meta.json is replaced
    }
  }
  write_text_atomic(meta_path, meta.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

// One run in its child; its record as the parent reads it back (result.json).
RunRecord run_in_child(const RunSpec& run, const Matrix& effective, const ScenarioInfo& info, const RunFunction& fn,
                       const fs::path& run_dir, double grace_s, double* wall_s, bool* interrupted) {
  // A run redone by --resume (cut off by a SIGKILL mid-write) starts from an empty folder: no file of the
  // earlier attempt is left beside the new ones.
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  // A warm run first solves its warm-start source (untimed): it gets a second timeout's worth. The solvers
  // stop at timeout_s (RunConfig::run_time_limit_s) and the run records a time_limit row with its point; the
  // hard kill comes a grace later, for a run that hangs.
  const double limit = hard_kill_s(run.warm_start ? 2 * effective.timeout_s : effective.timeout_s, grace_s);
  const ChildResult child = run_isolated(
      [&] { return to_json(fn(run, effective, run_dir.string()), RecordJson::kResult); }, limit,
      (run_dir / "result.json").string(), (run_dir / "log.txt").string());
  *wall_s = child.wall_s;
  *interrupted = child.kind == ChildResult::Kind::kInterrupted;
  RunRecord record = record_of_child(child);
  if (!record.completed) {  // the row still says what was to be solved
    record.approach = info.approach;
    record.goal = run.goal.value_or(info.goal);
  }
  return record;
}

}  // namespace

const std::vector<std::string>& earlier_suite_files() {
  // The report's outputs (reports/render.py) are derived from these: stale beside new rows.
  static const std::vector<std::string> f = {"runs.csv",          "history.csv",         "meta.json",
                                             "COLUMNS.md",        "runs",                "report.md",
                                             "figures",           "backend_summary.csv", "performance_profile.csv",
                                             "performance_ratios.csv", "problem_summary.csv"};
  return f;
}

SuiteTotals run_suite_matrix(const Matrix& matrix, const SuiteOptions& options, const RunFunction& fn,
                             const ScenarioDescriber& describe) {
  if (options.out_dir.empty()) throw std::invalid_argument("--out: empty folder name");
  const fs::path out(options.out_dir);
  const std::string runs_path = (out / "runs.csv").string(), hist_path = (out / "history.csv").string();
  Matrix effective = matrix;  // what the runs see: the timeout actually applied
  effective.timeout_s = options.timeout_s > 0 ? options.timeout_s : matrix.timeout_s;
  if (options.repeat > 0) effective.repeat = options.repeat;

  std::map<std::string, ScenarioInfo> infos;
  const std::vector<RunSpec> runs = plan_runs(matrix, options.repeat, describe, infos);
  if (options.resume && options.force) throw std::invalid_argument("--force: cannot be combined with --resume");
  require_kind(options.out_dir, true, "--out");
  fs::create_directories(out);
  // One writer per folder, from before the folder is read to the last row (README "The suite's files").
  const FolderLock lock(options.out_dir, "--out");
  // Earlier results are continued (--resume) or replaced (--force), never mixed with new ones by accident.
  if (options.force)  // the other entries (e.g. max_range/) stay, beside the new results
    remove_entries(options.out_dir, earlier_suite_files());
  else if (!options.resume)
    refuse_earlier_results(options.out_dir, "--out",
                           "add --resume to continue it, --force to start it afresh, or choose another folder",
                           {"suite.lock", "runs"});
  fs::create_directories(out / "runs");
  SuiteTotals totals;
  totals.planned = static_cast<int>(runs.size());
  if (options.resume) check_same_work((out / "meta.json").string(), run_settings(effective), options.out_dir);
  const std::set<std::string> done = options.resume ? resume_done(runs_path, hist_path) : std::set<std::string>{};
  write_meta((out / "meta.json").string(), effective, options, runs.size());
  write_text_atomic((out / "COLUMNS.md").string(), columns_markdown());

  CsvAppender runs_out(runs_path, runs_columns());
  CsvAppender hist_out(hist_path, suite_history_columns());
  // SIGINT, SIGTERM, SIGHUP: the run in progress is ended (its child's whole group) and not recorded.
  const InterruptGuard interrupts;
  const Stopwatch t0;
  int todo = 0;
  for (const RunSpec& r : runs) todo += !done.count(r.run_id);
  if (options.progress)
    std::fprintf(stderr, "suite %s: %zu runs (%d to do, %zu already done), timeout %g s, results in %s\n",
                 matrix.name.c_str(), runs.size(), todo, runs.size() - static_cast<size_t>(todo),
                 effective.timeout_s, options.out_dir.c_str());
  double spent = 0;
  int index = 0;
  for (const RunSpec& run : runs) {
    ++index;
    if (done.count(run.run_id)) {
      ++totals.skipped;
      continue;
    }
    if (interrupt_signal() != 0) break;
    double wall = 0;
    bool interrupted = false;
    const fs::path run_dir = out / "runs" / run.run_id;
    const RunRecord record =
        run_in_child(run, effective, infos[run.scenario_label()], fn, run_dir, options.kill_grace_s, &wall, &interrupted);
    if (interrupted) {  // no row: --resume redoes it from a clean folder
      std::error_code ec;
      fs::remove_all(run_dir, ec);
      break;
    }
    for (const auto& h : history_rows_for_run(run, record)) hist_out.append(h);
    const std::vector<CsvRow> rows = rows_for_run(run, record);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (i + 1 == rows.size() && options.at_moment) options.at_moment(SuiteMoment::kBeforeOverallRow, index);
      runs_out.append(rows[i].values());
    }
    if (options.at_moment) options.at_moment(SuiteMoment::kRunRecorded, index);

    ++totals.ran;
    spent += wall;
    totals.succeeded += record.success();
    totals.timeouts += record.status == "timeout";
    totals.errors += !record.completed && record.status != "timeout";
    if (options.progress) {
      const double eta = spent / totals.ran * (todo - totals.ran);
      std::string detail = or_unknown(record.status);
      if (!record.completed && !record.message.empty()) detail += " (" + record.message.substr(0, 120) + ")";
      // Labelled: the solver's own status is not the verdict, and the run's process lifetime (set-up and
      // checks included) is not runs.csv's wall_s (the NLPs' solve time).
      std::fprintf(stderr, "[%*d/%zu] %-58s solver %-18s verdict %s process %8.3f s | elapsed %s, ETA %s\n",
                   static_cast<int>(std::to_string(runs.size()).size()), index, runs.size(), run.run_id.c_str(),
                   detail.c_str(), verdict_text(record), wall,
                   clock_text(t0.wall_s()).c_str(), clock_text(eta).c_str());
    }
  }
  totals.elapsed_s = t0.wall_s();
  totals.interrupted = interrupt_signal();
  if (totals.interrupted != 0) return totals;  // objective_gap stays empty until the suite is resumed

  // objective_gap needs every run: filled in a final pass over the streamed file (atomic rewrite).
  CsvTable table = read_csv(runs_path);
  fill_objective_gap(table);
  write_csv_atomic(runs_path, table);
  return totals;
}

}  // namespace tb::suite
