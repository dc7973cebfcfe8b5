#include "bench/lib/suite_runner.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bench/lib/cpu_pin.hpp"
#include "bench/lib/folder_lock.hpp"
#include "bench/lib/isolation.hpp"
#include "bench/lib/output_guard.hpp"
#include "bench/lib/pipeline.hpp"
#include "bench/lib/run_cost.hpp"
#include "bench/lib/suite_meta.hpp"
#include "problem/common/clock.hpp"
#include "problem/ocp/scenario.hpp"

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

// The last heartbeat line (heartbeat_line) the run's child wrote into its log, "" when none yet.
std::string last_heartbeat(const std::string& log_path) {
  std::ifstream in(log_path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
  in.seekg(from);
  std::string tail(static_cast<size_t>(size - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  const size_t end = tail.rfind('\n');  // a line still being written waits for its end
  if (end == std::string::npos) return "";
  tail.resize(end);
  const size_t at = tail.rfind("heartbeat ");
  if (at == std::string::npos || (at > 0 && tail[at - 1] != '\n')) return "";
  return tail.substr(at, tail.find('\n', at) - at);
}

}  // namespace

RunningStatus::RunningStatus(bool terminal, std::string run_label, std::string log_path)
    : terminal_(terminal), label_(std::move(run_label)), log_(std::move(log_path)),
      next_s_(terminal ? kTerminalPeriod : kPlainFirst) {}

std::string RunningStatus::line(double elapsed_s) const {
  std::string s = label_ + " running " + clock_text(elapsed_s);
  const std::string beat = last_heartbeat(log_);
  if (!beat.empty()) s += " (" + beat + ")";
  return s;
}

void RunningStatus::operator()(double elapsed_s) {
  if (elapsed_s < next_s_) return;
  if (terminal_) {
    // One line redrawn in place, cut to the terminal's width so that it never wraps.
    std::string s = line(elapsed_s);
    struct winsize w {};
    const size_t width = ::ioctl(STDERR_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 1 ? w.ws_col - 1 : 119;
    if (s.size() > width) s.resize(width);
    std::fprintf(stderr, "\r\033[K%s", s.c_str());
    std::fflush(stderr);
    drawn_ = true;
    next_s_ = elapsed_s + kTerminalPeriod;
  } else {
    std::fprintf(stderr, "%s\n", line(elapsed_s).c_str());
    next_s_ = next_s_ < kPlainSlow ? next_s_ + kPlainFirst : next_s_ + kPlainSlow;
  }
}

void RunningStatus::clear() {
  if (!drawn_) return;
  std::fprintf(stderr, "\r\033[K");
  drawn_ = false;
}

namespace {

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
      .set("options", options_text(run.options))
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
      .set("setup_wall_s", f.setup_wall_s)
      .set("setup_cpu_s", f.setup_cpu_s)
      .set("check_wall_s", f.check_wall_s)
      .set("check_cpu_s", f.check_cpu_s)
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
  all.set("validate_wall_s", record.validate_wall_s).set("validate_cpu_s", record.validate_cpu_s);
  // The (26a) cost of the whole motion; empty where a phase is missing (a sum of the NLPs' own costs would be
  // another figure under the same name).
  const double objective = record.motion_cost;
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
      .set("objective", any && !std::isnan(objective) ? format_number(objective) : std::string())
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
        .set("exec_wall_s", record.exec_wall_s)
        .set("exec_cpu_s", record.exec_cpu_s)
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

std::string host_name() {
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  return host;
}

// Where this suite runs, for meta.json (and again at each resume): host, jobs, the pinned CPUs with what is
// readable of them, and the Slurm job when it runs in one.
Json placement(const SuiteOptions& options) {
  Json p = {{"host", host_name()}, {"jobs", options.jobs}};
  Json cpus = Json::array();
  for (const int c : options.cpus) cpus.push_back(cpu_description(c));
  p["pinned_cpus"] = cpus;
  p["allowed_cpus"] = cpu_list_text(allowed_cpus());
  Json slurm = Json::object();
  for (const char* key : {"SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT",
                          "SLURM_JOB_NODELIST", "SLURMD_NODENAME", "SLURM_CPUS_ON_NODE", "SLURM_JOB_CPUS_PER_NODE"})
    if (const char* v = std::getenv(key)) slurm[key] = v;
  if (!slurm.empty()) p["slurm"] = slurm;
  return p;
}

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
// Hessian mode, tier, start and repetition): the matrix's other settings, the backends' options and the scenario files' texts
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
  // The backends' own options: constant per backend over the matrix, so here and not in the run id.
  Json options = Json::object();
  for (const std::string& b : effective.backends) {
    const auto it = effective.options.find(b);
    options[b] = it == effective.options.end() ? std::string() : options_text(it->second);
  }
  return {{"max_iter", effective.max_iter},   {"timeout_s", effective.timeout_s},
          {"execute", effective.execute},     {"warm_goal_offset", effective.warm_goal_offset},
          {"backend_options", options},       {"scenario_files", files}};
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
void write_meta(const std::string& meta_path, const Matrix& effective, const SuiteOptions& options,
                const Json& settings, const std::vector<PlannedRun>& mine, const std::vector<PlannedRun>& all) {
  Json meta = collect_meta(effective, options.command_line);
  meta["timeout_s"] = effective.timeout_s;
  meta["planned_runs"] = mine.size();
  meta["run_settings"] = settings;
  meta["placement"] = placement(options);
  // What `throwbench merge` checks a folder against: this folder's runs and the whole matrix's.
  Json ids = Json::array(), all_ids = Json::array();
  double cost = 0;
  for (const PlannedRun& p : mine) ids.push_back(p.run.run_id), cost += p.cost;
  for (const PlannedRun& p : all) all_ids.push_back(p.run.run_id);
  meta["run_ids"] = ids;
  meta["matrix_run_ids"] = all_ids;
  meta["shard"] = {{"index", options.shard_index}, {"count", options.shard_count}, {"expected_cost_s", cost}};
  // Each scenario's own goal (its file's x_goal): a goal sweep's runs.csv says which goal each run had, not which
  // one the scenario stands for, and the report shows a scenario's motion and paper row at it.
  Json own_goals = Json::object();
  for (const std::string& sc : effective.scenarios) {
    try {
      own_goals[fs::path(sc).stem().string()] = load_scenario(sc).goal;  // keyed as runs.csv's base_scenario
    } catch (const std::exception&) {
      // not a scenario file (the describer decides what the runs are; planning has read the real ones):
      // no goal of its own, and no reason to stop a suite over a note for its report
    }
  }
  meta["scenario_goals"] = own_goals;
  // What history.csv's qp_iterations count (the report reads a folder without the key as the older rule: the
  // taken steps' QPs only, so its SQP Newton steps are a lower bound)
  meta["history_qp_iterations"] = "since_previous_row";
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
      // A resumed shard may run on another node: each resumption's placement is kept.
      Json where = old.value("resumed_placement", Json::array());
      where.push_back(meta["placement"]);
      old["resumed_placement"] = where;
      old.erase("end");
      old.erase("totals");
      for (const char* key : {"planned_runs", "run_ids", "matrix_run_ids", "shard"}) old[key] = meta[key];
      meta = old;
    } catch (const std::exception&) {
      // an unreadable meta.json is replaced
    }
  }
  write_text_atomic(meta_path, meta.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

// One run started in its child (pinned to `cpu` when >= 0); its record comes from finish_run.
std::unique_ptr<IsolatedChild> start_run(const RunSpec& run, const Matrix& effective, const RunFunction& fn,
                                         const fs::path& run_dir, double grace_s, int cpu) {
  // A run redone by --resume (cut off by a SIGKILL mid-write) starts from an empty folder: no file of the
  // earlier attempt is left beside the new ones.
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  // A warm run first solves its warm-start source (untimed): it gets a second timeout's worth. The solvers
  // stop at timeout_s (RunConfig::run_time_limit_s) and the run records a time_limit row with its point; the
  // hard kill comes a grace later, for a run that hangs.
  const double limit = hard_kill_s(run.warm_start ? 2 * effective.timeout_s : effective.timeout_s, grace_s);
  return std::make_unique<IsolatedChild>(
      [&run, &effective, &fn, run_dir] { return to_json(fn(run, effective, run_dir.string()), RecordJson::kResult); },
      limit, (run_dir / "result.json").string(), (run_dir / "log.txt").string(), cpu);
}

// The record as the parent reads it back (result.json).
RunRecord finish_run(const ChildResult& child, const RunSpec& run, const ScenarioInfo& info) {
  RunRecord record = record_of_child(child);
  if (!record.completed) {  // the row still says what was to be solved
    record.approach = info.approach;
    record.goal = run.goal.value_or(info.goal);
  }
  return record;
}

// At the suite's end: when it ended and what it did, in meta.json.
void finish_meta(const std::string& meta_path, const SuiteTotals& totals) {
  Json meta;
  try {
    std::ifstream in(meta_path);
    in >> meta;
  } catch (const std::exception&) {
    return;  // written at the start; unreadable now means someone else replaced it
  }
  meta["end"] = utc_date();
  meta["totals"] = {{"planned", totals.planned}, {"ran", totals.ran},       {"resumed", totals.skipped},
                    {"success", totals.succeeded}, {"timeouts", totals.timeouts}, {"errors", totals.errors},
                    {"elapsed_s", totals.elapsed_s}, {"interrupted", totals.interrupted}};
  write_text_atomic(meta_path, meta.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

}  // namespace

std::vector<PlannedRun> plan_suite(const Matrix& matrix, int repeat, const ScenarioDescriber& describe) {
  std::map<std::string, ScenarioInfo> infos;
  std::vector<PlannedRun> out;
  for (const RunSpec& r : plan_runs(matrix, repeat, describe, infos)) {
    const ScenarioInfo& i = infos[r.scenario_label()];
    out.push_back({r, i, expected_cost(r, RunSize{i.approach, i.intervals, i.rk4_substeps, i.subpoints, matrix.timeout_s})});
  }
  return out;
}

std::vector<PlannedRun> shard_of(const std::vector<PlannedRun>& all, int index, int count) {
  std::vector<double> costs;
  for (const PlannedRun& p : all) costs.push_back(p.cost);
  const std::vector<int> shard = partition_by_cost(costs, count);
  std::vector<PlannedRun> mine;
  for (size_t i = 0; i < all.size(); ++i)
    if (shard[i] == index) mine.push_back(all[i]);
  return mine;
}

const std::vector<std::string>& earlier_suite_files() {
  // The report's outputs (reports/render.py) are derived from these: stale beside new rows. Every file the
  // renderer writes is here (ReportPatched.ComparesTheSolversAcrossGoals checks it).
  static const std::vector<std::string> f = {"runs.csv",
                                             "history.csv",
                                             "meta.json",
                                             "COLUMNS.md",
                                             "runs",
                                             "report.md",
                                             "figures",
                                             "backend_summary.csv",
                                             "problem_summary.csv",
                                             "across_goals.csv",
                                             "time_split.csv",
                                             "newton_steps.csv",
                                             "performance_profile.csv",
                                             "performance_profile_wall.csv",
                                             "performance_profile_iterations.csv",
                                             "performance_profile_evaluations.csv",
                                             "performance_ratios.csv",
                                             "performance_ratios_wall.csv",
                                             "performance_ratios_iterations.csv",
                                             "performance_ratios_evaluations.csv"};
  return f;
}

SuiteTotals run_suite_matrix(const Matrix& matrix, const SuiteOptions& options, const RunFunction& fn,
                             const ScenarioDescriber& describe) {
  if (options.out_dir.empty()) throw std::invalid_argument("--out: empty folder name");
  if (options.jobs < 1) throw std::invalid_argument("--jobs: must be at least 1");
  if (!options.cpus.empty() && static_cast<int>(options.cpus.size()) != options.jobs)
    throw std::invalid_argument("--pin: " + std::to_string(options.cpus.size()) + " CPUs for --jobs " +
                                std::to_string(options.jobs) + " (one CPU per job)");
  if (options.shard_count < 1 || options.shard_index < 0 || options.shard_index >= options.shard_count)
    throw std::invalid_argument("--shard: " + std::to_string(options.shard_index) + "/" +
                                std::to_string(options.shard_count) + " is not a shard K/N with 0 <= K < N");
  const fs::path out(options.out_dir);
  const std::string runs_path = (out / "runs.csv").string(), hist_path = (out / "history.csv").string();
  Matrix effective = matrix;  // what the runs see: the timeout actually applied
  effective.timeout_s = options.timeout_s > 0 ? options.timeout_s : matrix.timeout_s;
  if (options.repeat > 0) effective.repeat = options.repeat;

  const std::vector<PlannedRun> all = plan_suite(effective, options.repeat, describe);
  const std::vector<PlannedRun> runs = shard_of(all, options.shard_index, options.shard_count);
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
  Json settings = run_settings(effective);
  if (options.shard_count > 1)  // a folder of one shard resumes that shard only
    settings["shard"] = std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count);
  if (options.resume) check_same_work((out / "meta.json").string(), settings, options.out_dir);
  const std::set<std::string> done = options.resume ? resume_done(runs_path, hist_path) : std::set<std::string>{};
  write_meta((out / "meta.json").string(), effective, options, settings, runs, all);
  write_text_atomic((out / "COLUMNS.md").string(), columns_markdown());

  CsvAppender runs_out(runs_path, runs_columns());
  CsvAppender hist_out(hist_path, suite_history_columns());
  // SIGINT, SIGTERM, SIGHUP: the runs in progress are ended (each child's whole group) and not recorded.
  const InterruptGuard interrupts;
  const Stopwatch t0;
  std::vector<size_t> todo;  // positions in `runs`, in order
  double todo_cost = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (done.count(runs[i].run.run_id)) {
      ++totals.skipped;
      continue;
    }
    todo.push_back(i);
    todo_cost += runs[i].cost;
  }
  if (options.progress) {
    std::string where;
    if (options.shard_count > 1)
      where += ", shard " + std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count) + " of " +
               std::to_string(all.size()) + " runs";
    if (options.jobs > 1) where += ", " + std::to_string(options.jobs) + " jobs";
    if (!options.cpus.empty()) where += ", pinned to CPU " + cpu_list_text(options.cpus);
    std::fprintf(stderr, "suite %s: %zu runs (%zu to do, %d already done)%s, timeout %g s, results in %s\n",
                 matrix.name.c_str(), runs.size(), todo.size(), totals.skipped, where.c_str(), effective.timeout_s,
                 options.out_dir.c_str());
  }
  const std::string host = host_name();
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  struct Slot {
    std::unique_ptr<IsolatedChild> child;
    std::unique_ptr<RunningStatus> status;  // the run in progress on stderr (with progress)
    size_t at = 0;  // position in `runs`
  };
  // Erases a status line drawn on a terminal, before a line of the suite's own.
  auto clear_status = [](std::vector<Slot>& all_slots) {
    for (Slot& s : all_slots)
      if (s.status) s.status->clear();
  };
  std::vector<Slot> slots(static_cast<size_t>(options.jobs));
  double spent = 0, spent_cost = 0;  // the finished runs' process time and expected cost: the ETA's rate
  size_t next = 0;
  bool stopping = false;
  auto nap = std::chrono::microseconds(500);
  for (;;) {
    if (interrupt_signal() != 0) stopping = true;
    for (size_t j = 0; j < slots.size() && !stopping; ++j)
      if (!slots[j].child && next < todo.size()) {
        slots[j].at = todo[next++];
        const RunSpec& run = runs[slots[j].at].run;
        slots[j].child = start_run(run, effective, fn, out / "runs" / run.run_id, options.kill_grace_s,
                                   options.cpus.empty() ? -1 : options.cpus[j]);
        const std::string label =
            "[" + std::to_string(slots[j].at + 1) + "/" + std::to_string(runs.size()) + "] " + run.run_id;
        slots[j].status = std::make_unique<RunningStatus>(terminal, label,
                                                          (out / "runs" / run.run_id / "log.txt").string());
      }
    bool any = false, ended = false;
    for (size_t j = 0; j < slots.size(); ++j) {
      if (!slots[j].child) continue;
      any = true;
      ChildResult child;
      if (!slots[j].child->poll(child)) continue;
      slots[j].child.reset();
      clear_status(slots);
      slots[j].status.reset();
      ended = true;
      const PlannedRun& planned = runs[slots[j].at];
      const RunSpec& run = planned.run;
      const fs::path run_dir = out / "runs" / run.run_id;
      if (child.kind == ChildResult::Kind::kInterrupted) {  // no row: --resume redoes it from a clean folder
        std::error_code ec;
        fs::remove_all(run_dir, ec);
        stopping = true;
        continue;
      }
      const RunRecord record = finish_run(child, run, planned.info);
      for (const auto& h : history_rows_for_run(run, record)) hist_out.append(h);
      const int index = static_cast<int>(slots[j].at + 1);
      std::vector<CsvRow> rows = rows_for_run(run, record);
      for (std::size_t i = 0; i < rows.size(); ++i) {
        rows[i].set("host", host);  // where it ran (a merged folder's runs come from many nodes)
        if (!options.cpus.empty()) rows[i].set("pinned_cpu", options.cpus[j]);
        if (i + 1 == rows.size() && options.at_moment) options.at_moment(SuiteMoment::kBeforeOverallRow, index);
        runs_out.append(rows[i].values());
      }
      if (options.at_moment) options.at_moment(SuiteMoment::kRunRecorded, index);
      ++totals.ran;
      spent += child.wall_s;
      spent_cost += planned.cost;
      totals.succeeded += record.success();
      totals.timeouts += record.status == "timeout";
      totals.errors += !record.completed && record.status != "timeout";
      if (options.progress) {
        // Weighted by expected cost (run_cost.hpp): runs differ 300-fold, a plain mean would mislead.
        const double rate = spent_cost > 0 ? spent / spent_cost : 0;
        const double eta = rate * std::max(0.0, todo_cost - spent_cost) / options.jobs;
        std::string detail = or_unknown(record.status);
        if (!record.completed && !record.message.empty()) detail += " (" + record.message.substr(0, 120) + ")";
        // Labelled: the solver's own status is not the verdict; set-up, solve (runs.csv's wall_s and cpu_s) and
        // checks (verification, validation, execution) are apart, and the run's process lifetime holds them all.
        const SolveFigures& f = record.total;
        const double checks = f.check_wall_s + record.validate_wall_s + record.exec_wall_s;
        std::fprintf(stderr,
                     "[%*zu/%zu] %-58s solver %-18s verdict %s setup %.3f s  solve %.3f s (cpu %.3f s)  checks %.3f s  "
                     "process %.3f s | elapsed %s, ETA %s\n",
                     static_cast<int>(std::to_string(runs.size()).size()), slots[j].at + 1, runs.size(),
                     run.run_id.c_str(), detail.c_str(), verdict_text(record), f.setup_wall_s, f.wall_s, f.cpu_s,
                     checks, child.wall_s, clock_text(t0.wall_s()).c_str(), clock_text(eta).c_str());
      }
    }
    if (!any && (stopping || next >= todo.size())) break;
    if (ended) {
      nap = std::chrono::microseconds(500);
    } else {
      // The runs in progress: on a terminal the first one's line, redrawn in place; otherwise each one's
      // plain lines.
      if (options.progress)
        for (Slot& s : slots)
          if (s.child && s.status) {
            (*s.status)(s.child->elapsed_s());
            if (terminal) break;
          }
      std::this_thread::sleep_for(nap);
      nap = std::min(nap * 2, std::chrono::microseconds(20000));
    }
  }
  clear_status(slots);
  totals.elapsed_s = t0.wall_s();
  totals.interrupted = interrupt_signal();
  if (totals.interrupted != 0) return totals;  // objective_gap stays empty until the suite is resumed

  // objective_gap needs every run: filled in a final pass over the streamed file (atomic rewrite).
  CsvTable table = read_csv(runs_path);
  fill_objective_gap(table);
  write_csv_atomic(runs_path, table);
  finish_meta((out / "meta.json").string(), totals);
  return totals;
}

}  // namespace tb::suite
