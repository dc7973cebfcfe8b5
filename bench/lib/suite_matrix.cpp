#include "backends/factory/factory.hpp"
#include "bench/lib/suite_matrix.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include "backends/nlp/solver.hpp"
#include "problem/model/robot.hpp"

namespace tb::suite {
namespace {

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& why) {
  throw std::invalid_argument(source + ": " + key + ": " + why);
}

std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double as_number(const toml::node& n, const std::string& source, const std::string& key) {
  if (auto i = n.value_exact<int64_t>()) return static_cast<double>(*i);
  if (auto d = n.value_exact<double>()) return *d;
  fail(source, key, "must be a number");
}

std::vector<std::string> string_array(const toml::node& n, const std::string& source, const std::string& key) {
  const toml::array* a = n.as_array();
  if (!a) fail(source, key, "must be an array of strings");
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    auto s = e.value_exact<std::string>();
    if (!s) fail(source, key, "must be an array of strings");
    out.push_back(*s);
  }
  if (out.empty()) fail(source, key, "must not be empty");
  return out;
}

std::vector<double> number_array(const toml::node& n, const std::string& source, const std::string& key) {
  const toml::array* a = n.as_array();
  if (!a) fail(source, key, "must be an array of numbers");
  std::vector<double> out;
  for (const toml::node& e : *a) out.push_back(as_number(e, source, key));
  return out;
}

void check_in(const std::vector<std::string>& values, const std::vector<std::string>& known, const std::string& source,
              const std::string& key) {
  for (const std::string& v : values) {
    bool ok = false;
    for (const std::string& k : known) ok = ok || v == k;
    if (!ok) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(source, key, "unknown value '" + v + "' (known: " + list + ")");
    }
  }
}

// Integrators that give second derivatives of the flow (see Integrator::has_second_derivatives).
bool integrator_has_hessian(const std::string& name) { return name == "rk4"; }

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
  toml::table tbl;
  try {
    tbl = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw std::invalid_argument(os.str());
  }
  Matrix m;
  m.source = source;
  m.text = std::string(text);
  m.name = std::filesystem::path(source).stem().string();

  static const std::set<std::string> kKnown = {"name",     "description", "scenarios",   "backends",  "integrators",
                                               "hessian",  "tol",         "warm_start",  "goals",     "repeat",
                                               "timeout_s", "max_iter",   "warm_goal_offset", "sweep", "exclude"};
  for (const auto& [k, v] : tbl) {
    const std::string key(k.str());
    if (!kKnown.count(key))
      fail(source, key,
           "unknown key (known: name, description, scenarios, backends, integrators, hessian, tol, warm_start, goals, "
           "repeat, timeout_s, max_iter, warm_goal_offset, sweep, exclude)");
  }

  if (auto n = tbl["name"]) {
    auto s = n.value_exact<std::string>();
    if (!s || s->empty()) fail(source, "name", "must be a non-empty string");
    m.name = *s;
  }
  if (auto n = tbl["description"]) {
    auto s = n.value_exact<std::string>();
    if (!s) fail(source, "description", "must be a string");
    m.description = *s;
  }
  if (!tbl["scenarios"]) fail(source, "scenarios", "missing (an array of scenario names or files)");
  m.scenarios = string_array(*tbl["scenarios"].node(), source, "scenarios");
  if (!tbl["backends"]) fail(source, "backends", "missing (an array of ipopt, slsqp, sqp)");
  m.backends = string_array(*tbl["backends"].node(), source, "backends");
  check_in(m.backends, solver_names(), source, "backends");
  if (auto n = tbl["integrators"]) {
    m.integrators = string_array(*n.node(), source, "integrators");
    check_in(m.integrators, {"rk4", "cvodes"}, source, "integrators");
  }
  if (auto n = tbl["hessian"]) {
    m.hessian = string_array(*n.node(), source, "hessian");
    check_in(m.hessian, {"exact", "quasi-newton"}, source, "hessian");
  }
  if (auto n = tbl["tol"]) {
    const toml::array* a = n.as_array();
    if (!a || a->empty()) fail(source, "tol", "must be a non-empty array of tiers (low, default, high) or numbers");
    m.tols.clear();
    for (const toml::node& e : *a) {
      if (auto s = e.value_exact<std::string>()) {
        try {
          m.tols.push_back(tol_tier(*s));
        } catch (const std::invalid_argument& err) {
          fail(source, "tol", err.what());
        }
      } else {
        const double v = as_number(e, source, "tol");
        if (!(v > 0) || !std::isfinite(v)) fail(source, "tol", "a tolerance must be a positive number");
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.0e", v);
        m.tols.push_back(TolTier{buf, v});
      }
    }
  }
  if (auto n = tbl["warm_start"]) {
    const std::vector<std::string> v = string_array(*n.node(), source, "warm_start");
    check_in(v, {"cold", "warm"}, source, "warm_start");
    m.warm_start.clear();
    for (const std::string& s : v) m.warm_start.push_back(s == "warm");
  }
  if (auto n = tbl["goals"]) {
    m.goals = number_array(*n.node(), source, "goals");
    for (double g : m.goals)
      if (!std::isfinite(g)) fail(source, "goals", "goals must be finite numbers");
  }
  if (auto n = tbl["repeat"]) {
    auto i = n.value_exact<int64_t>();
    if (!i || *i < 1 || *i > 1000) fail(source, "repeat", "must be an integer in [1, 1000]");
    m.repeat = static_cast<int>(*i);
  }
  if (auto n = tbl["timeout_s"]) {
    m.timeout_s = as_number(*n.node(), source, "timeout_s");
    if (!(m.timeout_s > 0) || !std::isfinite(m.timeout_s)) fail(source, "timeout_s", "must be a positive number");
  }
  if (auto n = tbl["max_iter"]) {
    auto i = n.value_exact<int64_t>();
    if (!i || *i < 1) fail(source, "max_iter", "must be a positive integer");
    m.max_iter = static_cast<int>(*i);
  }
  if (auto n = tbl["warm_goal_offset"]) {
    m.warm_goal_offset = as_number(*n.node(), source, "warm_goal_offset");
    if (m.warm_goal_offset == 0 || !std::isfinite(m.warm_goal_offset))
      fail(source, "warm_goal_offset", "must be a non-zero number");
  }
  if (auto n = tbl["sweep"]) {
    const toml::table* s = n.as_table();
    if (!s) fail(source, "sweep", "must be a table with delta and/or T_t arrays");
    std::vector<double> deltas, tts;
    for (const auto& [k, v] : *s) {
      const std::string key = "sweep." + std::string(k.str());
      if (k.str() == "delta")
        deltas = number_array(v, source, key);
      else if (k.str() == "T_t")
        tts = number_array(v, source, key);
      else
        fail(source, key, "unknown key (known: delta, T_t)");
      for (double d : number_array(v, source, key))
        if (!(d > 0) || !std::isfinite(d)) fail(source, key, "values must be positive numbers");
    }
    if (deltas.empty() && tts.empty()) fail(source, "sweep", "needs a non-empty delta or T_t array");
    m.variants.clear();
    const std::vector<std::optional<double>> dl = deltas.empty() ? std::vector<std::optional<double>>{std::nullopt}
                                                                 : std::vector<std::optional<double>>(deltas.begin(), deltas.end());
    const std::vector<std::optional<double>> tl = tts.empty() ? std::vector<std::optional<double>>{std::nullopt}
                                                              : std::vector<std::optional<double>>(tts.begin(), tts.end());
    for (const auto& d : dl)
      for (const auto& t : tl) m.variants.push_back(Variant{d, t});
  }
  if (auto n = tbl["exclude"]) {
    const toml::array* a = n.as_array();
    if (!a) fail(source, "exclude", "must be an array of tables ([[exclude]])");
    for (const toml::node& e : *a) {
      const toml::table* t = e.as_table();
      if (!t || t->empty()) fail(source, "exclude", "each entry must be a non-empty table");
      Exclude ex;
      for (const auto& [k, v] : *t) {
        const std::string key = "exclude." + std::string(k.str());
        auto s = v.value_exact<std::string>();
        if (!s) fail(source, key, "must be a string");
        if (k.str() == "scenario") ex.scenario = *s;
        else if (k.str() == "variant") ex.variant = *s;
        else if (k.str() == "backend") ex.backend = *s;
        else if (k.str() == "integrator") ex.integrator = *s;
        else if (k.str() == "hessian") ex.hessian = *s;
        else if (k.str() == "tol") ex.tol = *s;
        else if (k.str() == "warm_start") ex.warm_start = *s;
        else fail(source, key, "unknown key (known: scenario, variant, backend, integrator, hessian, tol, warm_start)");
      }
      m.excludes.push_back(ex);
    }
  }
  if (expand_runs(m).empty()) fail(source, "exclude", "the matrix expands to no run");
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
                  r.hessian = (!integrator_has_hessian(integ) || be == "slsqp") ? "quasi-newton" : hess_in;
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
