#include "backends/factory/factory.hpp"
#include "bench/lib/suite_matrix.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "backends/nlp/solver.hpp"
#include "integrators/integrator.hpp"
#include "problem/common/toml_reader.hpp"
#include "problem/model/robot.hpp"

namespace tb::suite {
namespace {

std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void check_in(const std::vector<std::string>& values, const std::vector<std::string>& known, const TomlReader& r,
              const std::string& key) {
  for (const std::string& v : values) {
    bool ok = false;
    for (const std::string& k : known) ok = ok || v == k;
    if (!ok) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      r.fail(key, "unknown value '" + v + "' (known: " + list + ")");
    }
  }
}

// The Hessian mode a run will use, as its components say: exact only when asked for, the integrator gives
// second derivatives of the flow and the backend can iterate with them (SLSQP cannot).
std::string hessian_used(const std::string& backend, const std::string& integrator, const std::string& asked) {
  if (asked != "exact") return asked;
  const bool exact = create_integrator(integrator)->has_second_derivatives() && create_solver(backend)->uses_exact_hessian();
  return exact ? "exact" : "quasi-newton";
}

bool matches(const std::optional<std::string>& want, const std::string& have) { return !want || *want == have; }

}  // namespace

TolTier tol_tier(const std::string& name) {
  if (name == "low") return {"low", 1e-4};
  if (name == "default") return {"default", 1e-6};
  if (name == "high") return {"high", 1e-9};
  throw std::invalid_argument("unknown tolerance tier '" + name + "' (known: low 1e-4, default 1e-6, high 1e-9)");
}

std::string Variant::label() const {
  std::string s;
  if (delta) s += "delta=" + number_text(*delta);
  if (T_t) s += std::string(s.empty() ? "" : ",") + "T_t=" + number_text(*T_t);
  return s;
}

std::string RunSpec::scenario_label() const {
  return variant.empty() ? scenario : scenario + "@" + variant.label();
}

Matrix parse_matrix(std::string_view text, const std::string& source) {
  const toml::table tbl = parse_toml(text, source);
  const TomlReader top(tbl, source);
  Matrix m;
  m.source = source;
  m.text = std::string(text);
  m.name = std::filesystem::path(source).stem().string();

  top.only({"name", "description", "scenarios", "backends", "integrators", "hessian", "tol", "warm_start", "goals",
            "repeat", "timeout_s", "max_iter", "warm_goal_offset", "sweep", "exclude"},
           "unknown key (known: name, description, scenarios, backends, integrators, hessian, tol, warm_start, goals, "
           "repeat, timeout_s, max_iter, warm_goal_offset, sweep, exclude)");

  if (top.has("name")) {
    m.name = top.string("name", "must be a non-empty string");
    if (m.name.empty()) top.fail("name", "must be a non-empty string");
  }
  if (top.has("description")) m.description = top.string("description");
  if (!top.has("scenarios")) top.fail("scenarios", "missing (an array of scenario names or files)");
  m.scenarios = top.strings("scenarios");
  if (!top.has("backends")) top.fail("backends", "missing (an array of ipopt, slsqp, sqp)");
  m.backends = top.strings("backends");
  check_in(m.backends, solver_names(), top, "backends");
  if (top.has("integrators")) {
    m.integrators = top.strings("integrators");
    check_in(m.integrators, {"rk4", "cvodes"}, top, "integrators");
  }
  if (top.has("hessian")) {
    m.hessian = top.strings("hessian");
    check_in(m.hessian, {"exact", "quasi-newton"}, top, "hessian");
  }
  if (top.has("tol")) {
    const toml::array* a = top.node("tol").as_array();
    if (!a || a->empty()) top.fail("tol", "must be a non-empty array of tiers (low, default, high) or numbers");
    m.tols.clear();
    for (const toml::node& e : *a) {
      if (auto s = e.value_exact<std::string>()) {
        try {
          m.tols.push_back(tol_tier(*s));
        } catch (const std::invalid_argument& err) {
          top.fail("tol", err.what());
        }
      } else {
        const double v = top.as_number(e, "tol");
        if (!(v > 0) || !std::isfinite(v)) top.fail("tol", "a tolerance must be a positive number");
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.0e", v);
        m.tols.push_back(TolTier{buf, v});
      }
    }
  }
  if (top.has("warm_start")) {
    const std::vector<std::string> v = top.strings("warm_start");
    check_in(v, {"cold", "warm"}, top, "warm_start");
    m.warm_start.clear();
    for (const std::string& s : v) m.warm_start.push_back(s == "warm");
  }
  if (top.has("goals")) {
    m.goals = top.numbers("goals");
    for (double g : m.goals)
      if (!std::isfinite(g)) top.fail("goals", "goals must be finite numbers");
  }
  if (top.has("repeat")) {
    const long i = top.integer("repeat", "must be an integer in [1, 1000]");
    if (i < 1 || i > 1000) top.fail("repeat", "must be an integer in [1, 1000]");
    m.repeat = static_cast<int>(i);
  }
  if (top.has("timeout_s")) {
    m.timeout_s = top.number("timeout_s");
    if (!(m.timeout_s > 0) || !std::isfinite(m.timeout_s)) top.fail("timeout_s", "must be a positive number");
  }
  if (top.has("max_iter")) {
    const long i = top.integer("max_iter", "must be a positive integer");
    if (i < 1) top.fail("max_iter", "must be a positive integer");
    m.max_iter = static_cast<int>(i);
  }
  if (top.has("warm_goal_offset")) {
    m.warm_goal_offset = top.number("warm_goal_offset");
    if (m.warm_goal_offset == 0 || !std::isfinite(m.warm_goal_offset))
      top.fail("warm_goal_offset", "must be a non-zero number");
  }
  if (top.has("sweep")) {
    const TomlReader sw = top.table("sweep", "must be a table with delta and/or T_t arrays");
    std::vector<double> deltas, tts;
    for (const auto& [k, v] : sw.table()) {
      const std::string key(k.str());
      if (key == "delta")
        deltas = sw.numbers(key);
      else if (key == "T_t")
        tts = sw.numbers(key);
      else
        sw.fail(key, "unknown key (known: delta, T_t)");
      for (double d : sw.numbers(key))
        if (!(d > 0) || !std::isfinite(d)) sw.fail(key, "values must be positive numbers");
    }
    if (deltas.empty() && tts.empty()) top.fail("sweep", "needs a non-empty delta or T_t array");
    m.variants.clear();
    const std::vector<std::optional<double>> dl = deltas.empty() ? std::vector<std::optional<double>>{std::nullopt}
                                                                 : std::vector<std::optional<double>>(deltas.begin(), deltas.end());
    const std::vector<std::optional<double>> tl = tts.empty() ? std::vector<std::optional<double>>{std::nullopt}
                                                              : std::vector<std::optional<double>>(tts.begin(), tts.end());
    for (const auto& d : dl)
      for (const auto& t : tl) m.variants.push_back(Variant{d, t});
  }
  if (top.has("exclude")) {
    const toml::array* a = top.node("exclude").as_array();
    if (!a) top.fail("exclude", "must be an array of tables ([[exclude]])");
    for (const toml::node& e : *a) {
      const toml::table* t = e.as_table();
      if (!t || t->empty()) top.fail("exclude", "each entry must be a non-empty table");
      const TomlReader entry(*t, source, "exclude.");
      Exclude ex;
      for (const auto& [k, v] : *t) {
        const std::string key(k.str());
        const std::string s = entry.string(key);
        if (key == "scenario") ex.scenario = s;
        else if (key == "variant") ex.variant = s;
        else if (key == "backend") ex.backend = s;
        else if (key == "integrator") ex.integrator = s;
        else if (key == "hessian") ex.hessian = s;
        else if (key == "tol") ex.tol = s;
        else if (key == "warm_start") ex.warm_start = s;
        else entry.fail(key, "unknown key (known: scenario, variant, backend, integrator, hessian, tol, warm_start)");
      }
      m.excludes.push_back(ex);
    }
  }
  if (expand_runs(m).empty()) top.fail("exclude", "the matrix expands to no run");
  return m;
}

Matrix load_matrix(const std::string& name_or_path) {
  std::string path = name_or_path;
  // A regular file first; a name otherwise (`backends` is also a folder of the source tree).
  if (!std::filesystem::is_regular_file(path)) {
    const std::string builtin = source_dir() + "/bench/matrices/" + name_or_path + ".toml";
    if (std::filesystem::exists(builtin)) path = builtin;
    else throw std::invalid_argument("--matrix: no such file '" + name_or_path + "'");
  }
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--matrix: cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_matrix(ss.str(), path);
}

std::string configuration_id(const RunSpec& r) {
  // Scenario files given as paths keep only their stem in the id.
  std::string id = std::filesystem::path(r.scenario).stem().string();
  if (r.variant.delta) id += "+delta" + number_text(*r.variant.delta);
  if (r.variant.T_t) id += "+Tt" + number_text(*r.variant.T_t);
  if (r.goal) id += "+g" + number_text(*r.goal);
  return id + "_" + r.backend + "_" + r.integrator + "_" + (r.hessian == "exact" ? "exact" : "qn") + "_" + r.tol.name +
         "_" + (r.warm_start ? "warm" : "cold");
}

std::vector<RunSpec> expand_runs(const Matrix& m, int repeat) {
  const int reps = repeat > 0 ? repeat : m.repeat;
  std::vector<RunSpec> configs;
  std::set<std::string> seen;
  const std::vector<std::optional<double>> goals =
      m.goals.empty() ? std::vector<std::optional<double>>{std::nullopt}
                      : std::vector<std::optional<double>>(m.goals.begin(), m.goals.end());
  for (const std::string& sc : m.scenarios)
    for (const Variant& var : m.variants)
      for (const auto& goal : goals)
        for (const std::string& integ : m.integrators)
          for (const std::string& hess_in : m.hessian)
            for (const TolTier& tol : m.tols)
              for (bool warm : m.warm_start)
                for (const std::string& be : m.backends) {
                  RunSpec r;
                  r.scenario = sc;
                  r.variant = var;
                  r.goal = goal;
                  r.backend = be;
                  r.integrator = integ;
                  r.hessian = hessian_used(be, integ, hess_in);
                  r.tol = tol;
                  r.warm_start = warm;
                  bool excluded = false;
                  for (const Exclude& ex : m.excludes)
                    excluded = excluded || (matches(ex.scenario, sc) && matches(ex.variant, var.label()) &&
                                            matches(ex.backend, be) && matches(ex.integrator, integ) &&
                                            matches(ex.hessian, r.hessian) && matches(ex.tol, tol.name) &&
                                            matches(ex.warm_start, warm ? "warm" : "cold"));
                  if (excluded) continue;
                  const std::string id = configuration_id(r);
                  if (!seen.insert(id).second) continue;  // a duplicate made by the normalisation
                  r.run_id = id;
                  configs.push_back(r);
                }
  std::vector<RunSpec> runs;
  for (int rep = 1; rep <= reps; ++rep)
    for (RunSpec r : configs) {
      r.repeat = rep;
      r.run_id += "_r" + std::to_string(rep);
      runs.push_back(r);
    }
  return runs;
}

}  // namespace tb::suite
