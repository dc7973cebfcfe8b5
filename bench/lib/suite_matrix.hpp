// A benchmark matrix (bench/matrices/*.toml): which scenarios, backends, integrators and settings the
// suite crosses, and the list of runs it expands into.
//
// Keys (all at the top level; anything else is rejected naming the key):
//   name              string, default the file's stem
//   description       string, free text
//   scenarios         array of scenario names or files (required, non-empty)
//   backends          array of "ipopt", "slsqp", "sqp" (required, non-empty)
//   integrators       array of "rk4", "cvodes"                      (default ["rk4"])
//   hessian           array of "exact", "quasi-newton"              (default ["exact"])
//   tol               array of tiers "low" (1e-4), "default" (1e-6), "high" (1e-9) or numbers in
//                     [1e-12, 1e-3] (tb::kTolMin, kTolMax)
//                                                                   (default ["default"])
//   warm_start        array of "cold", "warm"                       (default ["cold"])
//   goals             array of goals x_goal [m]; empty = each scenario's own goal
//   repeat            repetitions of every run, interleaved (repeat r of every run before r + 1), default 1
//   timeout_s         the solvers' wall-clock limit of one run's NLPs together [s], default 600; the hard
//                     kill comes at hard_kill_s(timeout_s) (isolation.hpp)
//   max_iter          iteration limit per NLP, default 3000
//   warm_goal_offset  a warm run starts from the solution at goal + this offset [m], default -0.1
//   [sweep]           sweep of the discretization and the horizon: any of delta = [...], T_t = [...],
//                     rk4_substeps = [...] (integers >= 1), rtol = [...], atol = [...] (CVODES, > 0) and
//                     constraints_at_interval_end = [false, true], constraints_at_subpoints = [...] (integers
//                     in [0, 64]) (the cross product); each value replaces
//                     the scenario's, so include the base value to keep it
//   [options.<backend>] the backend's own options by its names (Solver::check_options), for every run of
//                     that backend; the backend must be one of `backends`
//   [[exclude]]       tables with any of scenario, variant, backend, integrator, hessian, tol, warm_start: a
//                     run matching every key given is dropped (e.g. dense SLSQP on the large sweeps);
//                     variant is a sweep label such as "delta=0.0125" ("" for no variant)
//
// Normalisation: a run whose integrator has no second derivatives (cvodes) or whose backend builds its
// own quasi-Newton Hessian (slsqp) is recorded with hessian "quasi-newton"; duplicates that this
// creates are dropped.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tb::suite {

/// A tolerance tier: a name for tables and run ids, and the value given to SolverOptions::tol.
struct TolTier {
  std::string name;  ///< "low", "default", "high", or the number as %g writes it where exact, else its shortest exact text
  double tol = 1e-6;
};

/// Parses "low" | "default" | "high"; throws std::invalid_argument naming the value otherwise.
TolTier tol_tier(const std::string& name);

/// A variant of a scenario: its discretization and horizon (empty = the scenario as its file states it).
struct Variant {
  std::optional<double> delta;  ///< interval length [s]
  std::optional<double> T_t;    ///< throwing time [s]
  std::optional<int> rk4_substeps;
  std::optional<double> rtol, atol;  ///< CVODES tolerances
  std::optional<bool> constraints_at_interval_end;
  std::optional<int> constraints_at_subpoints;
  /// Where each given axis's value came from, for errors: "m.toml: sweep.delta" or a flag ("--delta").
  std::map<std::string, std::string> origin;
  bool empty() const {
    return !delta && !T_t && !rk4_substeps && !rtol && !atol && !constraints_at_interval_end &&
           !constraints_at_subpoints;
  }
  /// "" or e.g. "delta=0.0125", "T_t=2", "delta=0.05,T_t=2", "rk4_substeps=4", "rtol=1e-10",
  /// "constraints_at_interval_end=true", "constraints_at_subpoints=1" (appended to the scenario column as "@...").
  std::string label() const;
};


struct Exclude {
  /// variant: a horizon variant's label ("delta=0.05"; "" for the scenario as its file states it).
  std::optional<std::string> scenario, variant, backend, integrator, hessian, tol, warm_start;
};

struct Matrix {
  std::string name;
  std::string description;
  std::string source;  ///< the file it was read from
  std::string text;    ///< the file's text (recorded in meta.json)
  std::vector<std::string> scenarios;
  std::vector<std::string> backends;
  std::vector<std::string> integrators{"rk4"};
  std::vector<std::string> hessian{"exact"};
  std::vector<TolTier> tols{TolTier{"default", 1e-6}};
  std::vector<bool> warm_start{false};
  std::vector<double> goals;
  std::vector<Variant> variants{Variant{}};
  int repeat = 1;
  double timeout_s = 600;
  int max_iter = 3000;
  double warm_goal_offset = -0.1;
  bool execute = true;  ///< key `execute`: each solved plan also executed in MuJoCo (RunConfig::execute)
  std::vector<Exclude> excludes;
  /// [options.<backend>]: each backend's own options (checked, canonical text), for every run of that backend
  /// (SolverOptions::backend); --option adds to them (set_backend_options).
  std::map<std::string, std::map<std::string, std::string>> options;
};

/// Sets the given options (--option, already by backend) over the matrix's: each backend must be one of the
/// matrix's, every value is checked by the backend. Throws std::invalid_argument("<where>: ...").
void set_backend_options(Matrix& m, const std::map<std::string, std::map<std::string, std::string>>& given,
                         const std::string& where);

/// Sets `key` (a [sweep] key: delta, T_t, rk4_substeps, rtol, atol, constraints_at_interval_end as 0 / 1,
/// constraints_at_subpoints) to `value` in every variant of m, e.g. for a command-line override. Throws
/// std::invalid_argument("<where>: <reason>") for an unknown key or a value the sweep would refuse.
void override_variants(Matrix& m, const std::string& key, double value, const std::string& where);

/// One run of the suite: one scenario (variant, goal) solved once by one backend with one setting.
struct RunSpec {
  std::string run_id;       ///< unique and stable: the folder name under runs/ and the key --resume uses
  std::string scenario;     ///< scenario name or file as the matrix gives it
  Variant variant;
  std::optional<double> goal;  ///< overrides the scenario's goal
  std::string backend, integrator, hessian;
  TolTier tol;
  bool warm_start = false;
  /// The backend's own options (Matrix::options of `backend`), the same in every run of the backend: recorded
  /// in runs.csv's `options` and meta.json's run_settings, so that --resume refuses other options.
  std::map<std::string, std::string> options;
  int repeat = 1;           ///< 1-based
  /// The scenario's name: `scenario` itself, or a file's stem when it is given by path.
  std::string scenario_name() const;
  /// The scenario column: scenario_name(), plus "@" and the variant label when there is one.
  std::string scenario_label() const;
};

/// The run's id without its repetition: scenario stem, variant, goal, backend, integrator, hessian, tier, start.
std::string configuration_id(const RunSpec& run);

/// The keys a matrix file may hold: at the top level, in [sweep], in each [[exclude]] (docs/matrices.md lists
/// them all; tests/bench/test_docs.cpp holds the two together).
const std::vector<std::string>& matrix_keys();
const std::vector<std::string>& sweep_keys();
const std::vector<std::string>& exclude_keys();

/// Parses a matrix text; throws std::invalid_argument("<source>: <key>: <reason>") for a syntax error,
/// an unknown or missing key, a value of the wrong type, an unknown backend/integrator/hessian/tier/start,
/// a non-positive number where one must be positive, or a matrix that expands to no run.
Matrix parse_matrix(std::string_view text, const std::string& source);

/// Reads a matrix file: a path, or the name of one in bench/matrices/ ("quick" -> bench/matrices/quick.toml).
Matrix load_matrix(const std::string& name_or_path);
/// The built-in matrix names (bench/matrices/*.toml stems), sorted.
std::vector<std::string> matrix_names();

/// The matrix's runs in execution order: repetition r of every configuration before repetition r + 1
/// (so timings of different backends interleave), configurations in the order scenario, variant, goal,
/// integrator, hessian, tol, warm_start, backend. `repeat` > 0 overrides the matrix's repeat.
std::vector<RunSpec> expand_runs(const Matrix& m, int repeat = 0);

}  // namespace tb::suite
