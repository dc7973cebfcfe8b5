#include "bench/lib/suite_runner.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bench/lib/suite_meta.hpp"

namespace tb::suite {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
  }
  fs::rename(tmp, path);
}

// A JSON number that nlohmann may have stored as null (NaN / inf are not JSON numbers).
double num(const Json& j, const char* key, double fallback = std::nan("")) {
  if (!j.is_object()) return fallback;
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return fallback;
  return it->get<double>();
}

long count(const Json& j, const char* key) {
  if (!j.is_object()) return 0;
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return 0;
  return it->get<long>();
}

std::string str(const Json& j, const char* key, const std::string& fallback = "") {
  if (!j.is_object()) return fallback;
  const auto it = j.find(key);
  if (it == j.end() || !it->is_string()) return fallback;
  return it->get<std::string>();
}

std::string fmt_num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string clock_text(double s) {
  const long t = std::lround(std::max(0.0, s));
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

int expected_nlps(int approach) { return approach == 0 ? 3 : approach == 1 ? 2 : 1; }

void fill_common(CsvRow& row, const RunSpec& run, const ScenarioInfo& info, double goal, int approach) {
  row.set("run_id", run.run_id)
      .set("scenario", run.scenario_label())
      .set("approach", approach >= 0 ? std::to_string(approach) : std::string())
      .set("goal", goal)
      .set("backend", run.backend)
      .set("integrator", run.integrator)
      .set("hessian", run.hessian)
      .set("tol", run.tol.tol)
      .set("warm_start", run.warm_start ? "warm" : "cold")
      .set("repeat", run.repeat);
  (void)info;
}

}  // namespace

ChildResult run_isolated(const std::function<Json()>& fn, double timeout_s, const std::string& result_path,
                         const std::string& log_path) {
  std::error_code ec;
  fs::remove(result_path, ec);
  std::fflush(stdout);
  std::fflush(stderr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: never return into the caller's stack (no destructors, no atexit handlers of the parent).
    if (!log_path.empty()) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
        ::close(fd);
      }
    }
    int code = 0;
    Json out;
    try {
      out = fn();
    } catch (const std::exception& e) {
      out = Json{{"error", e.what()}};
      code = 3;
    } catch (...) {
      out = Json{{"error", "unknown exception"}};
      code = 3;
    }
    try {
      write_text_file(result_path, out.dump(-1, ' ', false, Json::error_handler_t::replace));
    } catch (...) {
      code = 4;
    }
    std::fflush(stdout);
    std::fflush(stderr);
    _exit(code);
  }

  ChildResult res;
  int status = 0;
  struct rusage ru {};
  bool timed_out = false;
  auto nap = std::chrono::microseconds(500);
  for (;;) {
    const pid_t r = wait4(pid, &status, WNOHANG, &ru);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("wait4 failed: ") + std::strerror(errno));
    if (seconds_since(t0) >= timeout_s) {
      ::kill(pid, SIGKILL);
      while (wait4(pid, &status, 0, &ru) < 0 && errno == EINTR) {
      }
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(20000));
  }
  res.wall_s = seconds_since(t0);
  res.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  if (timed_out) {
    res.kind = ChildResult::Kind::kTimeout;
    res.message = "killed after " + fmt_num(timeout_s) + " s";
    return res;
  }
  if (WIFSIGNALED(status)) {
    res.kind = ChildResult::Kind::kCrash;
    res.message = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
                  strsignal(WTERMSIG(status)) + ")";
    return res;
  }
  std::ifstream in(result_path);
  if (!in) {
    res.kind = ChildResult::Kind::kCrash;
    res.message = "exited with code " + std::to_string(WEXITSTATUS(status)) + " without a result";
    return res;
  }
  try {
    in >> res.value;
  } catch (const std::exception& e) {
    res.kind = ChildResult::Kind::kCrash;
    res.message = std::string("unreadable result: ") + e.what();
    return res;
  }
  if (res.value.is_object() && res.value.contains("error")) {
    res.kind = ChildResult::Kind::kError;
    res.message = str(res.value, "error");
    return res;
  }
  res.kind = ChildResult::Kind::kOk;
  return res;
}

std::vector<CsvRow> rows_for_run(const RunSpec& run, const ScenarioInfo& info, const ChildResult& child,
                                 std::vector<std::vector<std::string>>* history) {
  std::vector<CsvRow> rows;
  if (child.kind != ChildResult::Kind::kOk) {
    CsvRow all;
    fill_common(all, run, info, run.goal.value_or(info.goal), info.approach);
    const char* status = child.kind == ChildResult::Kind::kTimeout ? "timeout"
                         : child.kind == ChildResult::Kind::kCrash ? "crash"
                                                                   : "error";
    all.set("nlp", "all").set("status", status).set("success", false).set("solver_says_success", false);
    all.set("wall_s", child.wall_s).set("cpu_s", child.cpu_s);
    rows.push_back(all);
    return rows;
  }
  const Json& v = child.value;
  const double goal = num(v, "goal", run.goal.value_or(info.goal));
  const int approach = v.contains("approach") && v["approach"].is_number() ? v["approach"].get<int>() : info.approach;
  const Json nlps = v.contains("nlps") && v["nlps"].is_array() ? v["nlps"] : Json::array();

  bool all_verified = !nlps.empty(), all_said = !nlps.empty();
  long iters = 0, fe = 0, ge = 0, ce = 0, je = 0, he = 0, rhs = 0, sens = 0;
  double obj = 0, pinf = 0, dinf = 0, wall = 0, cpu = 0, teval = 0, tlin = 0;
  for (const Json& n : nlps) {
    CsvRow row;
    fill_common(row, run, info, goal, approach);
    const std::string nlp = str(n, "nlp", "?");
    // Verified figures (measure_kkt with least-squares multipliers), not the solver's own: the suite's
    // own measurement (suite_verified) where present, else the pipeline's.
    const char* vkey = n.contains("suite_verified") ? "suite_verified" : "verified";
    const Json ver = n.contains(vkey) && n[vkey].is_object() ? n[vkey] : Json::object();
    const double f = num(n, "objective"), p = num(ver, "primal_inf"), d = num(ver, "dual_inf");
    const bool ok = verified_success(p, d, f, run.tol.tol);
    const bool said = n.value("solver_says_success", false);
    row.set("nlp", nlp)
        .set("status", str(n, "status", "unknown"))
        .set("success", ok)
        .set("iterations", count(n, "iterations"))
        .set("objective", f)
        .set("primal_inf", p)
        .set("dual_inf", d)
        .set("wall_s", num(n, "wall_s"))
        .set("cpu_s", num(n, "cpu_s"))
        .set("f_evals", count(n, "f_evals"))
        .set("grad_evals", count(n, "grad_evals"))
        .set("con_evals", count(n, "con_evals"))
        .set("jac_evals", count(n, "jac_evals"))
        .set("hess_evals", count(n, "hess_evals"))
        .set("max_bound_violation", num(ver, "bound_violation"))
        .set("t_eval_s", num(n, "t_eval_s"))
        .set("t_linalg_s", num(n, "t_linalg_s"))
        .set("rhs_evals", count(n, "rhs_evals"))
        .set("sens_evals", count(n, "sens_evals"))
        .set("solver_says_success", said);
    rows.push_back(row);
    all_verified = all_verified && ok;
    all_said = all_said && said;
    iters += count(n, "iterations");
    fe += count(n, "f_evals");
    ge += count(n, "grad_evals");
    ce += count(n, "con_evals");
    je += count(n, "jac_evals");
    he += count(n, "hess_evals");
    rhs += count(n, "rhs_evals");
    sens += count(n, "sens_evals");
    obj += f;
    pinf = std::max(pinf, std::isnan(p) ? INFINITY : p);
    dinf = std::max(dinf, std::isnan(d) ? INFINITY : d);
    wall += num(n, "wall_s", 0);
    cpu += num(n, "cpu_s", 0);
    teval += num(n, "t_eval_s", 0);
    tlin += num(n, "t_linalg_s", 0);
  }
  // history: rows [nlp, iter, objective, primal_inf, dual_inf, step] as text (output_results' history_rows).
  if (history && v.contains("history") && v["history"].is_array())
    for (const Json& h : v["history"]) {
      if (!h.is_array() || h.size() != history_columns().size() - 1) continue;
      std::vector<std::string> hr = {run.run_id};
      for (const Json& f : h) hr.push_back(f.is_string() ? f.get<std::string>() : f.dump());
      history->push_back(hr);
    }
  // A motion counts as solved when every NLP of its approach's pipeline was solved and verified.
  all_verified = all_verified && approach >= 0 && static_cast<int>(nlps.size()) == expected_nlps(approach);
  CsvRow all;
  fill_common(all, run, info, goal, approach);
  const Json val = v.contains("validation") ? v["validation"] : Json::object();
  all.set("nlp", "all")
      .set("status", str(v, "status", "unknown"))
      .set("success", all_verified)
      .set("iterations", iters)
      .set("objective", nlps.empty() ? std::nan("") : num(v, "motion_cost", obj))
      .set("primal_inf", nlps.empty() ? std::nan("") : pinf)
      .set("dual_inf", nlps.empty() ? std::nan("") : dinf)
      .set("wall_s", wall)
      .set("cpu_s", cpu)
      .set("f_evals", fe)
      .set("grad_evals", ge)
      .set("con_evals", ce)
      .set("jac_evals", je)
      .set("hess_evals", he)
      .set("t_eval_s", teval)
      .set("t_linalg_s", tlin)
      .set("rhs_evals", rhs)
      .set("sens_evals", sens)
      .set("solver_says_success", all_said);
  for (const char* k : {"landing_error_m", "min_margin_knots", "min_margin_fine", "max_bound_violation", "final_speed"})
    if (val.contains(k)) all.set(k, num(val, k));
  rows.push_back(all);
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

std::string summary_table(const CsvTable& runs) {
  const int c_nlp = runs.column("nlp"), c_sc = runs.column("scenario"), c_goal = runs.column("goal"),
            c_int = runs.column("integrator"), c_hes = runs.column("hessian"), c_tol = runs.column("tol"),
            c_ws = runs.column("warm_start"), c_be = runs.column("backend"), c_succ = runs.column("success"),
            c_wall = runs.column("wall_s"), c_it = runs.column("iterations"), c_st = runs.column("status");
  if (c_nlp < 0 || c_wall < 0) return "";
  struct Cell {
    std::vector<double> wall;
    std::vector<double> iters;
    int success = 0, timeouts = 0;
  };
  std::map<std::string, std::map<std::string, Cell>> groups;
  std::vector<std::string> order;
  for (const auto& r : runs.rows) {
    if (r[c_nlp] != "all") continue;
    // One group per NLP (scenario, goal, integrator, tolerance, start); the Hessian mode is a property of
    // the backend's run, so dense SLSQP (always its own BFGS) is compared on the same NLP as the others.
    const std::string setting = r[c_sc] + " goal " + r[c_goal] + ", " + r[c_int] + ", tol " + r[c_tol] + ", " + r[c_ws];
    if (!groups.count(setting)) order.push_back(setting);
    const std::string& hes = r[c_hes];
    const std::string label = hes.empty() || hes == "exact" ? r[c_be] : r[c_be] + " (" + hes + ")";
    Cell& c = groups[setting][label];
    c.wall.push_back(r[c_wall].empty() ? std::nan("") : std::stod(r[c_wall]));
    if (!r[c_it].empty()) c.iters.push_back(std::stod(r[c_it]));
    c.success += r[c_succ] == "1";
    c.timeouts += r[c_st] == "timeout";
  }
  auto median = [](std::vector<double> v) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  std::ostringstream os;
  for (const std::string& setting : order) {
    os << setting << "\n";
    char buf[256];
    std::snprintf(buf, sizeof buf, "  %-22s %5s %9s %10s %10s %10s %8s %9s %9s\n", "backend", "runs", "verified",
                  "median_s", "min_s", "max_s", "iters", "x_best", "x_ipopt");
    os << buf;
    double best = INFINITY, ipopt = std::nan("");
    for (const auto& [be, c] : groups[setting]) {
      const double m = median(c.wall);
      if (!std::isnan(m)) best = std::min(best, m);
      if (be == "ipopt") ipopt = m;
    }
    for (const auto& [be, c] : groups[setting]) {
      const double m = median(c.wall);
      const auto [mn, mx] = std::minmax_element(c.wall.begin(), c.wall.end());
      std::snprintf(buf, sizeof buf, "  %-22s %5zu %6d/%-2zu %10.4f %10.4f %10.4f %8.0f %9.2f %9.2f%s\n", be.c_str(),
                    c.wall.size(), c.success, c.wall.size(), m, *mn, *mx, median(c.iters), m / best, m / ipopt,
                    c.timeouts ? "  (timeouts)" : "");
      os << buf;
    }
  }
  return os.str();
}

SuiteTotals run_suite_matrix(const Matrix& matrix, const SuiteOptions& options, const RunFunction& fn,
                             const ScenarioDescriber& describe) {
  if (options.out_dir.empty()) throw std::invalid_argument("--out: empty folder name");
  const fs::path out(options.out_dir);
  const std::string runs_path = (out / "runs.csv").string(), hist_path = (out / "history.csv").string(),
                    meta_path = (out / "meta.json").string();
  if (!options.resume && fs::exists(runs_path) && fs::file_size(runs_path) > 0)
    throw std::invalid_argument("--out: " + options.out_dir +
                                " already holds a runs.csv (add --resume to continue it, or choose another folder)");
  const double timeout = options.timeout_s > 0 ? options.timeout_s : matrix.timeout_s;
  Matrix effective = matrix;  // what the runs see: the timeout actually applied
  effective.timeout_s = timeout;
  if (options.repeat > 0) effective.repeat = options.repeat;

  // Every scenario (and variant) must load before anything runs: bad input is refused up front.
  // A sweep value equal to the scenario's own is no variant: those runs are the plain scenario's.
  std::map<std::string, ScenarioInfo> infos;
  std::vector<RunSpec> runs;
  std::set<std::string> ids;
  for (RunSpec r : expand_runs(matrix, options.repeat)) {
    if (!infos.count(r.scenario_label())) infos[r.scenario_label()] = describe(r);
    const ScenarioInfo info = infos[r.scenario_label()];
    auto same = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b)); };
    if (r.variant.delta && same(*r.variant.delta, info.delta)) r.variant.delta.reset();
    if (r.variant.T_t && same(*r.variant.T_t, info.T_t)) r.variant.T_t.reset();
    r.run_id = configuration_id(r) + "_r" + std::to_string(r.repeat);
    if (!infos.count(r.scenario_label())) infos[r.scenario_label()] = info;
    if (ids.insert(r.run_id).second) runs.push_back(r);
  }

  fs::create_directories(out / "runs");
  SuiteTotals totals;
  totals.planned = static_cast<int>(runs.size());

  // Resume: keep only complete runs (those with their overall row); a run cut off mid-write is redone.
  std::set<std::string> done;
  if (options.resume) {
    CsvTable existing = read_csv(runs_path);
    if (!existing.header.empty() && existing.header != runs_columns())
      throw std::invalid_argument("--resume: " + runs_path + " has other columns than this version writes");
    for (const std::string& id : completed_run_ids(existing)) done.insert(id);
    const int c_id = existing.column("run_id");
    if (c_id >= 0) {
      const size_t before = existing.rows.size();
      std::erase_if(existing.rows, [&](const auto& r) { return !done.count(r[c_id]); });
      if (existing.rows.size() != before) write_csv_atomic(runs_path, existing);
    }
    CsvTable hist = read_csv(hist_path);
    const int h_id = hist.column("run_id");
    if (h_id >= 0) {
      const size_t before = hist.rows.size();
      std::erase_if(hist.rows, [&](const auto& r) { return !done.count(r[h_id]); });
      if (hist.rows.size() != before) write_csv_atomic(hist_path, hist);
    }
  }

  // meta.json: written at the start; a resumed suite records when it was resumed.
  Json meta = collect_meta(effective, options.command_line);
  meta["timeout_s"] = timeout;
  meta["planned_runs"] = runs.size();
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
  write_text_file(meta_path, meta.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");

  CsvAppender runs_out(runs_path, runs_columns());
  CsvAppender hist_out(hist_path, history_columns());
  const auto t0 = std::chrono::steady_clock::now();
  int todo = 0;
  for (const RunSpec& r : runs) todo += !done.count(r.run_id);
  if (options.progress)
    std::fprintf(stderr, "suite %s: %zu runs (%d to do, %zu already done), timeout %g s, results in %s\n",
                 matrix.name.c_str(), runs.size(), todo, runs.size() - static_cast<size_t>(todo), timeout,
                 options.out_dir.c_str());
  double spent = 0;
  int index = 0;
  for (const RunSpec& run : runs) {
    ++index;
    if (done.count(run.run_id)) {
      ++totals.skipped;
      continue;
    }
    const fs::path run_dir = out / "runs" / run.run_id;
    fs::create_directories(run_dir);
    const ScenarioInfo& info = infos[run.scenario_label()];
    // A warm run first solves its warm-start source (untimed): it gets a second timeout's worth.
    const double limit = run.warm_start ? 2 * timeout : timeout;
    const ChildResult child =
        run_isolated([&] { return fn(run, effective, run_dir.string()); }, limit, (run_dir / "result.json").string(),
                     (run_dir / "log.txt").string());
    std::vector<std::vector<std::string>> history;
    const std::vector<CsvRow> rows = rows_for_run(run, info, child, &history);
    for (const auto& h : history) hist_out.append(h);
    for (const CsvRow& row : rows) runs_out.append(row.values());

    ++totals.ran;
    spent += child.wall_s;
    const CsvRow& all = rows.back();
    const bool ok = all.get("success") == "1";
    totals.succeeded += ok;
    totals.timeouts += child.kind == ChildResult::Kind::kTimeout;
    totals.errors += child.kind == ChildResult::Kind::kError || child.kind == ChildResult::Kind::kCrash;
    if (options.progress) {
      const double elapsed = seconds_since(t0);
      const double eta = spent / totals.ran * (todo - totals.ran);
      std::string detail = all.get("status");
      if (!child.message.empty()) detail += " (" + child.message.substr(0, 120) + ")";
      std::fprintf(stderr, "[%*d/%zu] %-58s %-18s %s %8.3f s | elapsed %s, ETA %s\n",
                   static_cast<int>(std::to_string(runs.size()).size()), index, runs.size(), run.run_id.c_str(),
                   detail.c_str(), ok ? "verified" : "FAILED  ", child.wall_s, clock_text(elapsed).c_str(),
                   clock_text(eta).c_str());
    }
  }
  totals.elapsed_s = seconds_since(t0);

  // objective_gap needs every run: filled in a final pass over the streamed file (atomic rewrite).
  CsvTable table = read_csv(runs_path);
  fill_objective_gap(table);
  write_csv_atomic(runs_path, table);
  return totals;
}

}  // namespace tb::suite
