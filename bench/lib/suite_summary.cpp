#include "bench/lib/suite_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <map>

namespace tb::suite {
namespace {

double median(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Python's format(v, "g"), which the report's problem text uses.
std::string g(const std::string& field) {
  const double v = read_number(field);
  if (std::isnan(v)) return "—";
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// The report's solver order (stats.solvers_of): ipopt, sqp, slsqp, then others, each family by name.
int family_rank(const std::string& solver) {
  const std::string family = solver.substr(0, solver.find('-'));
  return family == "ipopt" ? 0 : family == "sqp" ? 1 : family == "slsqp" ? 2 : 9;
}

std::string text(double v, const char* spec) {
  if (std::isnan(v)) return "—";
  char b[32];
  std::snprintf(b, sizeof b, spec, v);
  return b;
}

}  // namespace

const std::vector<std::string>& summary_columns() {
  static const std::vector<std::string> c = {"nlp",        "scenario",   "goal_m",     "integrator", "hessian",
                                             "tol",        "warm_start", "backend",    "nlp_solved", "wall_s",
                                             "cpu_s",      "iterations", "status"};
  return c;
}

CsvTable read_runs_for_summary(const std::string& dir, const std::string& what) {
  const std::string path = dir + "/runs.csv";
  if (!std::filesystem::is_regular_file(path))
    throw std::invalid_argument(what + ": no " + path + " (a folder written by throwbench suite)");
  CsvTable t = read_csv(path);
  for (const std::string& c : summary_columns())
    if (t.column(c) < 0)
      throw std::invalid_argument(what + ": " + path + " has no column " + c +
                                  " (written by another version of throwbench)");
  return t;
}

std::vector<SummaryCell> summarize(const CsvTable& runs) {
  const int c_nlp = runs.column("nlp"), c_sc = runs.column("scenario"), c_goal = runs.column("goal_m"),
            c_int = runs.column("integrator"), c_hes = runs.column("hessian"), c_tol = runs.column("tol"),
            c_ws = runs.column("warm_start"), c_be = runs.column("backend"), c_ok = runs.column("nlp_solved"),
            c_wall = runs.column("wall_s"), c_it = runs.column("iterations"), c_st = runs.column("status"),
            c_cpu = runs.column("cpu_s");
  std::vector<SummaryCell> out;
  if (c_nlp < 0 || c_sc < 0 || c_goal < 0 || c_int < 0 || c_hes < 0 || c_tol < 0 || c_ws < 0 || c_be < 0 ||
      c_ok < 0 || c_wall < 0 || c_it < 0 || c_st < 0 || c_cpu < 0)
    return out;
  struct Acc {
    SummaryCell cell;
    std::vector<double> wall, cpu, iters;  // of the nlp_solved runs
  };
  std::map<std::pair<std::string, std::string>, Acc> cells;
  for (const auto& r : runs.rows) {
    if (r[c_nlp] != "all") continue;
    const std::string problem =
        r[c_sc] + " (goal " + g(r[c_goal]) + ", " + r[c_int] + ", tol " + g(r[c_tol]) + ", " + r[c_ws] + ")";
    const std::string solver = r[c_hes] == "quasi-newton" && r[c_be] != "slsqp" ? r[c_be] + "-qn" : r[c_be];
    Acc& a = cells[{problem, solver}];
    a.cell.problem = problem;
    a.cell.solver = solver;
    ++a.cell.runs;
    a.cell.timeouts += r[c_st] == "timeout";
    if (r[c_ok] != "1") continue;
    ++a.cell.nlp_solved;
    a.wall.push_back(read_number(r[c_wall]));
    a.cpu.push_back(read_number(r[c_cpu]));
    a.iters.push_back(read_number(r[c_it]));
  }
  std::map<std::string, double> best, ipopt;  // per problem
  for (auto& [key, a] : cells) {
    SummaryCell& c = a.cell;
    c.solved = c.nlp_solved > 0 && 2 * c.nlp_solved >= c.runs;
    c.median_s = c.solved ? median(a.wall) : std::nan("");
    const auto [mn, mx] = std::minmax_element(a.wall.begin(), a.wall.end());
    c.min_s = a.wall.empty() ? std::nan("") : *mn;
    c.max_s = a.wall.empty() ? std::nan("") : *mx;
    c.cpu_median_s = c.solved ? median(a.cpu) : std::nan("");
    const auto [cmn, cmx] = std::minmax_element(a.cpu.begin(), a.cpu.end());
    c.cpu_min_s = a.cpu.empty() ? std::nan("") : *cmn;
    c.cpu_max_s = a.cpu.empty() ? std::nan("") : *cmx;
    c.iterations = median(a.iters);
    if (c.solved) {
      auto [it, fresh] = best.emplace(c.problem, c.cpu_median_s);
      if (!fresh) it->second = std::min(it->second, c.cpu_median_s);
      if (c.solver == "ipopt") ipopt[c.problem] = c.cpu_median_s;
    }
  }
  for (auto& [key, a] : cells) {
    SummaryCell& c = a.cell;
    c.x_best =
        c.solved && best.count(c.problem) && best[c.problem] > 0 ? c.cpu_median_s / best[c.problem] : std::nan("");
    c.x_ipopt = c.solved && ipopt.count(c.problem) && ipopt[c.problem] > 0 ? c.cpu_median_s / ipopt[c.problem]
                                                                            : std::nan("");
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const SummaryCell& x, const SummaryCell& y) {
    if (x.problem != y.problem) return x.problem < y.problem;
    if (family_rank(x.solver) != family_rank(y.solver)) return family_rank(x.solver) < family_rank(y.solver);
    return x.solver < y.solver;
  });
  return out;
}

std::string summary_table(const CsvTable& runs) {
  // Right-aligned in `width` characters (not bytes: "—" is three).
  auto cell = [](const std::string& v, size_t width) {
    size_t chars = 0;
    for (unsigned char ch : v) chars += (ch & 0xC0) != 0x80;
    return std::string(chars < width ? width - chars : 0, ' ') + v + " ";
  };
  std::string os, last;
  for (const SummaryCell& c : summarize(runs)) {
    if (c.problem != last) {
      os += c.problem + "\n  backend      " + cell("runs", 5) + cell("nlp_solved", 10) + cell("cpu_med_s", 10) +
            cell("cpu_min_s", 10) + cell("cpu_max_s", 10) + cell("iters", 6) + cell("x_best", 7) + cell("x_ipopt", 7);
      while (os.back() == ' ') os.pop_back();
      os += "\n";
      last = c.problem;
    }
    std::string name = c.solver;
    name.resize(std::max<size_t>(name.size(), 12), ' ');
    os += "  " + name + " " + cell(std::to_string(c.runs), 5) +
          cell(std::to_string(c.nlp_solved) + "/" + std::to_string(c.runs), 10) + cell(text(c.cpu_median_s, "%.4f"), 10) +
          cell(text(c.cpu_min_s, "%.4f"), 10) + cell(text(c.cpu_max_s, "%.4f"), 10) + cell(text(c.iterations, "%.0f"), 6) +
          cell(text(c.x_best, "%.2f"), 7) + cell(text(c.x_ipopt, "%.2f"), 7);
    while (os.back() == ' ') os.pop_back();
    if (!c.solved) os += " (not solved)";
    if (c.timeouts) os += " (" + std::to_string(c.timeouts) + " timeouts)";
    while (!os.empty() && os.back() == ' ') os.pop_back();
    os += "\n";
  }
  if (!os.empty())
    os += "CPU time (cpu_s, the report's clock): medians, minima, maxima and iterations over the nlp_solved runs (the\n"
          "report's rule: a backend solves a problem when at least half its runs are nlp_solved); x_best, x_ipopt: its\n"
          "median CPU time over the fastest solved backend's and over ipopt's. Wall times: runs.csv's wall_s.\n";
  return os;
}

std::vector<Comparison> compare_folders(const CsvTable& base, const CsvTable& fresh) {
  std::vector<Comparison> out;
  const std::vector<SummaryCell> b = summarize(base), f = summarize(fresh);
  auto find = [](const std::vector<SummaryCell>& cells, const SummaryCell& c) -> std::optional<SummaryCell> {
    for (const SummaryCell& x : cells)
      if (x.problem == c.problem && x.solver == c.solver) return x;
    return std::nullopt;
  };
  for (const SummaryCell& c : b) out.push_back({c.problem, c.solver, c, find(f, c), std::nan(""), ""});
  for (const SummaryCell& c : f)
    if (!find(b, c)) out.push_back({c.problem, c.solver, std::nullopt, c, std::nan(""), ""});
  std::stable_sort(out.begin(), out.end(), [](const Comparison& x, const Comparison& y) {
    if (x.problem != y.problem) return x.problem < y.problem;
    if (family_rank(x.solver) != family_rank(y.solver)) return family_rank(x.solver) < family_rank(y.solver);
    return x.solver < y.solver;
  });
  for (Comparison& c : out) {
    if (!c.base) { c.note = "only in NEW"; continue; }
    if (!c.fresh) { c.note = "only in BASE"; continue; }
    const SummaryCell &x = *c.base, &y = *c.fresh;
    if (!x.solved || !y.solved) {
      c.note = x.solved ? "not solved in NEW" : y.solved ? "solved in NEW only" : "solved in neither";
      continue;
    }
    c.ratio = x.cpu_median_s > 0 ? y.cpu_median_s / x.cpu_median_s : std::nan("");
    if (x.nlp_solved < 2 || y.nlp_solved < 2)
      c.note = "one run: no spread to judge by";
    else if (y.cpu_min_s <= x.cpu_max_s && x.cpu_min_s <= y.cpu_max_s)
      c.note = "within the runs' spread";
    else
      c.note = c.ratio < 1 ? "faster beyond the spread" : "slower beyond the spread";
  }
  return out;
}

std::string comparison_table(const std::vector<Comparison>& rows) {
  auto cell = [](const std::string& v, size_t width) {
    size_t chars = 0;
    for (unsigned char ch : v) chars += (ch & 0xC0) != 0x80;
    return std::string(chars < width ? width - chars : 0, ' ') + v + " ";
  };
  auto solved = [](const std::optional<SummaryCell>& c) {
    return c ? std::to_string(c->nlp_solved) + "/" + std::to_string(c->runs) : std::string("—");
  };
  auto cpu = [](const std::optional<SummaryCell>& c) { return c ? text(c->cpu_median_s, "%.4f") : "—"; };
  auto iters = [](const std::optional<SummaryCell>& c) { return c ? text(c->iterations, "%.0f") : "—"; };
  std::string os, last;
  for (const Comparison& c : rows) {
    if (c.problem != last) {
      os += c.problem + "\n  backend      " + cell("base_cpu_s", 10) + cell("new_cpu_s", 10) + cell("new/base", 8) +
            cell("base_it", 7) + cell("new_it", 7) + cell("base_ok", 7) + cell("new_ok", 7) + "note\n";
      last = c.problem;
    }
    std::string name = c.solver;
    name.resize(std::max<size_t>(name.size(), 12), ' ');
    os += "  " + name + " " + cell(cpu(c.base), 10) + cell(cpu(c.fresh), 10) + cell(text(c.ratio, "%.3f"), 8) +
          cell(iters(c.base), 7) + cell(iters(c.fresh), 7) + cell(solved(c.base), 7) + cell(solved(c.fresh), 7) +
          c.note + "\n";
  }
  if (!os.empty())
    os += "Median CPU time and iterations over the nlp_solved runs (the report's rule, as suite --summary);\n"
          "base_ok / new_ok: nlp_solved runs of all. Within the runs' spread: the two folders' CPU-time ranges\n"
          "[min, max] over their nlp_solved runs overlap (two runs each at least).\n";
  return os;
}

}  // namespace tb::suite
