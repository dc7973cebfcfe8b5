#include "backends/factory/factory.hpp"
#include "problem/common/text.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// %g where it reads back as v (the ids and labels of earlier folders), else the shortest text that does:
// distinct numbers give distinct run ids and labels.
std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return std::strtod(buf, nullptr) == v ? std::string(buf) : format_number(v);
}

// exclude.tol's value as the tolerance's name: a tier as it is, a number as the tol array names it
// ("1e-8" and "1e-08" are one tolerance).
std::string tol_name(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(v) ? number_text(v) : s;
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
  auto add = [&s](const std::string& item) { s += (s.empty() ? "" : ",") + item; };
  if (delta) add("delta=" + number_text(*delta));
  if (T_t) add("T_t=" + number_text(*T_t));
  if (rk4_substeps) add("rk4_substeps=" + std::to_string(*rk4_substeps));
  if (rtol) add("rtol=" + number_text(*rtol));
  if (atol) add("atol=" + number_text(*atol));
  if (constraints_at_interval_end)
    add(std::string("constraints_at_interval_end=") + (*constraints_at_interval_end ? "true" : "false"));
  if (constraints_at_subpoints) add("constraints_at_subpoints=" + std::to_string(*constraints_at_subpoints));
  return s;
}

namespace {
std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::set<std::string> as_set(const std::vector<std::string>& names) { return {names.begin(), names.end()}; }

const char* kSweepKeys = "delta, T_t, rk4_substeps, rtol, atol, constraints_at_interval_end, constraints_at_subpoints";

// One sweep value into a variant; the checks that need no scenario (division by the horizon is the
// scenario's, set_discretization in scenario_for).
void set_axis(Variant& v, const std::string& key, double value, const std::string& where) {
  auto fail = [&where](const std::string& reason) { throw std::invalid_argument(where + ": " + reason); };
  v.origin[key] = where;
  if (key == "constraints_at_interval_end") {
    v.constraints_at_interval_end = value != 0;
    return;
  }
  if (key == "constraints_at_subpoints") {
    if (value != std::round(value) || !(value >= 0 && value <= 64))
      fail("each value must be an integer in [0, 64] (got " + number_text(value) + ")");
    v.constraints_at_subpoints = static_cast<int>(value);
    return;
  }
  if (!(value > 0) || !std::isfinite(value))
    fail("each value must be a positive number (got " + number_text(value) + ")");
  if (key == "delta") v.delta = value;
  else if (key == "T_t") v.T_t = value;
  else if (key == "rtol") v.rtol = value;
  else if (key == "atol") v.atol = value;
  else if (key == "rk4_substeps") {
    if (value != std::round(value) || value > 1e6)
      fail("each value must be an integer >= 1 (got " + number_text(value) + ")");
    v.rk4_substeps = static_cast<int>(value);
  } else {
    fail(std::string("unknown key (known: ") + kSweepKeys + ")");
  }
}
}  // namespace

const std::vector<std::string>& matrix_keys() {
  static const std::vector<std::string> k = {"name",      "description", "scenarios", "backends",        "integrators",
                                             "hessian",   "tol",         "warm_start", "goals",          "repeat",
                                             "timeout_s", "max_iter",    "warm_goal_offset", "execute", "sweep",
                                             "exclude",   "options"};
  return k;
}

const std::vector<std::string>& sweep_keys() {
  static const std::vector<std::string> k = {"delta", "T_t",  "rk4_substeps", "rtol", "atol",
                                             "constraints_at_interval_end", "constraints_at_subpoints"};
  return k;
}

const std::vector<std::string>& exclude_keys() {
  static const std::vector<std::string> k = {"scenario", "variant", "backend", "integrator", "hessian", "tol",
                                             "warm_start"};
  return k;
}

void set_backend_options(Matrix& m, const std::map<std::string, std::map<std::string, std::string>>& given,
                         const std::string& where) {
  OptionsByBackend merged = m.options;
  for (const auto& [backend, options] : given) {
    if (std::find(m.backends.begin(), m.backends.end(), backend) == m.backends.end())
      throw std::invalid_argument(where + " " + backend + "." + (options.empty() ? "" : options.begin()->first) +
                                  ": the matrix has no backend " + backend + " (its backends: " + joined(m.backends) + ")");
    for (const auto& [key, value] : options) merged[backend][key] = value;
  }
  m.options = check_options_by_backend(merged, where + " ");
}

void override_variants(Matrix& m, const std::string& key, double value, const std::string& where) {
  for (Variant& v : m.variants) set_axis(v, key, value, where);
}

std::string RunSpec::scenario_name() const {
  // A user's file given by path is named by its stem, as the scenario's own name is (Scenario::name): paths
  // stay out of reports, tables and figure file names.
  return std::filesystem::path(scenario).stem().string();
}

std::string RunSpec::scenario_label() const {
  return variant.empty() ? scenario_name() : scenario_name() + "@" + variant.label();
}

Matrix parse_matrix(std::string_view text, const std::string& source) {
  const toml::table tbl = parse_toml(text, source);
  const TomlReader top(tbl, source);
  Matrix m;
  m.source = source;
  m.text = std::string(text);
  m.name = std::filesystem::path(source).stem().string();

  top.only(as_set(matrix_keys()), "unknown key (known: " + joined(matrix_keys()) + ")");

  if (top.has("name")) {
    m.name = top.string("name", "must be a non-empty string");
    // The default results folder is reports/results/<name>: a plain name, never a path.
    if (m.name.empty() || m.name == "." || m.name == ".." ||
        m.name.find_first_of("/\\") != std::string::npos || m.name.find('\0') != std::string::npos)
      top.fail("name", "must be a plain name, no path (got '" + m.name + "')");
  }
  if (top.has("description")) m.description = top.string("description");
  if (!top.has("scenarios")) top.fail("scenarios", "missing (an array of scenario names or files)");
  m.scenarios = top.strings("scenarios");
  // Run ids name a scenario file by its stem: two different files of one stem would share their runs.
  auto stem = [](const std::string& file) { return std::filesystem::path(file).stem().string(); };
  for (size_t i = 0; i < m.scenarios.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (m.scenarios[i] != m.scenarios[j] && stem(m.scenarios[i]) == stem(m.scenarios[j]))
        top.fail("scenarios", "'" + m.scenarios[j] + "' and '" + m.scenarios[i] + "' have the same name '" +
                                  stem(m.scenarios[i]) + "' (run ids use it): rename one");
  if (!top.has("backends")) top.fail("backends", "missing (an array of ipopt, slsqp, sqp)");
  m.backends = top.strings("backends");
  check_in(m.backends, solver_names(), top, "backends");
  if (top.has("integrators")) {
    m.integrators = top.strings("integrators");
    check_in(m.integrators, integrator_names(), top, "integrators");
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
        check_tolerance(v, source + ": tol");
        m.tols.push_back(TolTier{number_text(v), v});
      }
    }
  }
  if (top.has("execute")) m.execute = top.boolean("execute");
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
    if (!(m.timeout_s >= 1e-3 && m.timeout_s <= 1e7)) top.fail("timeout_s", "must be a number in [0.001, 1e7]");
  }
  if (top.has("max_iter")) {
    const long i = top.integer("max_iter", "must be an integer in [1, 1000000]");
    if (i < 1 || i > 1000000) top.fail("max_iter", "must be an integer in [1, 1000000]");
    m.max_iter = static_cast<int>(i);
  }
  if (top.has("warm_goal_offset")) {
    m.warm_goal_offset = top.number("warm_goal_offset");
    if (m.warm_goal_offset == 0 || !(std::abs(m.warm_goal_offset) <= 10))
      top.fail("warm_goal_offset", "must be a non-zero number in [-10, 10]");
  }
  if (top.has("sweep")) {
    const TomlReader sw = top.table("sweep", std::string("must be a table of arrays (") + kSweepKeys + ")");
    sw.only(as_set(sweep_keys()), std::string("unknown key (known: ") + kSweepKeys + ")");
    // The cross product, axes in the order of kSweepKeys (delta outermost), values in the file's order.
    std::vector<Variant> variants{Variant{}};
    bool any = false;
    for (const std::string key :
         {"delta", "T_t", "rk4_substeps", "rtol", "atol", "constraints_at_interval_end", "constraints_at_subpoints"}) {
      if (!sw.has(key)) continue;
      std::vector<double> values;
      if (key == "constraints_at_interval_end") {
        const toml::array* a = sw.node(key).as_array();
        if (!a) sw.fail(key, "must be an array of booleans");
        for (const toml::node& n : *a) {
          if (!n.is_boolean()) sw.fail(key, "must be an array of booleans");
          values.push_back(n.as_boolean()->get() ? 1.0 : 0.0);
        }
      } else {
        values = sw.numbers(key);
      }
      if (values.empty()) continue;
      any = true;
      std::vector<Variant> next;
      for (const Variant& base : variants)
        for (double v : values) {
          Variant var = base;
          set_axis(var, key, v, source + ": sweep." + key);
          next.push_back(var);
        }
      variants = next;
    }
    if (!any) top.fail("sweep", std::string("needs a non-empty array of one of ") + kSweepKeys);
    m.variants = variants;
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
        else if (key == "tol") ex.tol = tol_name(s);
        else if (key == "warm_start") ex.warm_start = s;
        else entry.fail(key, "unknown key (known: " + joined(exclude_keys()) + ")");
      }
      // Each value must name something of the matrix, or the entry would silently exclude nothing.
      std::vector<std::string> variants, tols;
      for (const Variant& v : m.variants) variants.push_back(v.label());
      for (const TolTier& t : m.tols) tols.push_back(t.name);
      auto must_name = [&](const std::optional<std::string>& value, const std::vector<std::string>& known,
                           const std::string& key) {
        if (value) check_in({*value}, known, entry, key);
      };
      must_name(ex.scenario, m.scenarios, "scenario");
      must_name(ex.variant, variants, "variant");
      must_name(ex.backend, m.backends, "backend");
      must_name(ex.integrator, m.integrators, "integrator");
      must_name(ex.hessian, {"exact", "quasi-newton"}, "hessian");
      must_name(ex.tol, tols, "tol");
      must_name(ex.warm_start, {"cold", "warm"}, "warm_start");
      m.excludes.push_back(ex);
    }
  }
  if (top.has("options")) {
    const TomlReader opts = top.table("options", "must be a table of tables ([options.<backend>])");
    OptionsByBackend given;
    for (const auto& [k, v] : *top.node("options").as_table()) {
      const std::string backend(k.str());
      // A table for a backend that does not run is a mistake.
      if (std::find(m.backends.begin(), m.backends.end(), backend) == m.backends.end())
        opts.fail(backend, "not one of the matrix's backends (" + joined(m.backends) + ")");
      const toml::table* t = v.as_table();
      if (!t) opts.fail(backend, "must be a table of option = value");
      for (const auto& [ok, ov] : *t) {
        const std::string key(ok.str());
        std::string text;
        if (auto s = ov.value_exact<std::string>()) text = *s;
        else if (auto i = ov.value_exact<int64_t>()) text = std::to_string(*i);
        else if (auto d = ov.value_exact<double>()) text = format_number(*d);
        else if (auto b = ov.value_exact<bool>()) text = *b ? "true" : "false";
        else opts.fail(backend + "." + key, "must be a string, number or boolean");
        given[backend][key] = text;
      }
    }
    m.options = check_options_by_backend(given, source + ": options.");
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
    else {
      std::string known;
      for (const std::string& n : matrix_names()) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument("--matrix: no such file or built-in matrix '" + name_or_path + "' (built-in: " +
                                  known + ")");
    }
  }
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--matrix: cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_matrix(ss.str(), path);
}

std::vector<std::string> matrix_names() { return toml_stems(source_dir() + "/bench/matrices"); }

std::string configuration_id(const RunSpec& r) {
  // Scenario files given as paths keep only their stem in the id.
  std::string id = std::filesystem::path(r.scenario).stem().string();
  if (r.variant.delta) id += "+delta" + number_text(*r.variant.delta);
  if (r.variant.T_t) id += "+Tt" + number_text(*r.variant.T_t);
  if (r.variant.rk4_substeps) id += "+M" + std::to_string(*r.variant.rk4_substeps);
  if (r.variant.rtol) id += "+rtol" + number_text(*r.variant.rtol);
  if (r.variant.atol) id += "+atol" + number_text(*r.variant.atol);
  if (r.variant.constraints_at_interval_end) id += *r.variant.constraints_at_interval_end ? "+end" : "+noend";
  if (r.variant.constraints_at_subpoints) id += "+P" + std::to_string(*r.variant.constraints_at_subpoints);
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
                  if (const auto o = m.options.find(be); o != m.options.end()) r.options = o->second;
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
