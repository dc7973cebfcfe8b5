#include "bench/cli/cli_args.hpp"

#include <cstdio>
#include <iostream>
#include <stdexcept>

namespace tb::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::optional<int> parse_args(CLI::App& app, const std::vector<std::string>& args, const std::string& command) {
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 consumes from the back
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help() << std::flush;
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << command << ": " << one_line(e.what()) << " (see --help)\n";
    return 2;
  }
  return std::nullopt;
}

void add_execute_flag(CLI::App& app, std::string& value) {
  app.add_option("--execute", value,
                 "also execute each solved plan closed loop in MuJoCo with contacts: the verdict executable "
                 "(default on; about 0.4 s a run)")
      ->check(CLI::IsMember({"on", "off"}));
}

void add_discretization_flags(CLI::App& app, DiscretizationFlags& f) {
  // Taken as numbers and checked by set_discretization, so that a bad value gets the scenario file's rule.
  f.given = {
      {"delta",
       app.add_option("--delta", f.delta, "interval length [s]; must divide T_t and T_s (default: the scenario's)")},
      {"rk4_substeps",
       app.add_option("--rk4-substeps", f.rk4_substeps,
                      "RK4 substeps per interval, integer >= 1 (default: the scenario's, else 1)")
           ->type_name("INT")},
      {"rtol",
       app.add_option("--rtol", f.rtol, "CVODES relative tolerance > 0 (default: the scenario's, else 1e-8)")},
      {"atol",
       app.add_option("--atol", f.atol, "CVODES absolute tolerance > 0 (default: the scenario's, else 1e-10)")},
      {"constraints_at_interval_end",
       app.add_option("--constraints-at-interval-end", f.at_end,
                      "on: the balance rows also at each interval's integrated end state under its input (needs "
                      "balance); off: at the knots only (default: the scenario's)")
           ->check(CLI::IsMember({"on", "off"}))},
      {"constraints_at_subpoints",
       app.add_option("--constraints-at-subpoints", f.subpoints,
                      "P sub-points inside each interval (at j delta / (P + 1)) where the velocity bounds and, with "
                      "balance, b >= 0 also hold, integer in [0, 64]; 0: at the knots only (default: the scenario's, "
                      "else 0)")
           ->type_name("INT")},
  };
}

void apply_discretization_flags(const DiscretizationFlags& f, Scenario& s) {
  for (const auto& [key, opt] : f.given) {
    if (!opt->count()) continue;
    if (key == "constraints_at_interval_end") {
      if (f.at_end == "on" && !s.balance)
        throw std::invalid_argument(opt->get_name() + ": on needs a scenario with balance = true (" + s.name +
                                    " has false)");
      s.constraints_at_interval_end = f.at_end == "on";
      continue;
    }
    const double v = key == "delta"                      ? f.delta
                     : key == "rk4_substeps"             ? f.rk4_substeps
                     : key == "rtol"                     ? f.rtol
                     : key == "constraints_at_subpoints" ? f.subpoints
                                                         : f.atol;
    set_discretization(s, key, v, opt->get_name());
  }
}

void apply_discretization_flags(const DiscretizationFlags& f, suite::Matrix& m) {
  for (const auto& [key, opt] : f.given) {
    if (!opt->count()) continue;
    const double v = key == "constraints_at_interval_end" ? (f.at_end == "on" ? 1.0 : 0.0)
                     : key == "delta"                     ? f.delta
                     : key == "rk4_substeps"              ? f.rk4_substeps
                     : key == "rtol"                      ? f.rtol
                     : key == "constraints_at_subpoints"  ? f.subpoints
                                                          : f.atol;
    override_variants(m, key, v, opt->get_name());
  }
}

void add_option_flag(CLI::App& app, std::vector<std::string>& values) {
  app.add_option("--option", values,
                 "a backend's own option, backend.key=value (repeatable): sqp and slsqp take the options listed in "
                 "docs/matrices.md, ipopt any Ipopt option by its name (checked by Ipopt's own rules) except those the "
                 "common flags set; recorded in summary.json / runs.csv (options) and meta.json")
      ->type_name("BACKEND.KEY=VALUE")
      ->allow_extra_args(false);
}

OptionsByBackend parse_option_flags(const std::vector<std::string>& values) {
  OptionsByBackend given;
  for (const std::string& v : values) add_option_assignment(given, v, "--option");
  return check_options_by_backend(given, "--option ");
}

BackendOptions options_for_backend(const OptionsByBackend& given, const std::string& backend) {
  for (const auto& [b, options] : given)
    if (b != backend && !options.empty())
      throw std::invalid_argument("--option " + b + "." + options.begin()->first + ": the backend of this command is " +
                                  backend + ", not " + b);
  const auto it = given.find(backend);
  return it == given.end() ? BackendOptions{} : it->second;
}

Scenario load_scenario_flag(const std::string& arg) {
  std::string path;
  try {
    path = resolve_scenario_path(arg);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--scenario: ") + e.what());
  }
  return load_scenario(path);  // a file's own errors name the file and its key
}

void check_range(double v, double lo, double hi, const std::string& option) {
  if (v >= lo && v <= hi) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, ": must be a number in [%g, %g] (got %g)", lo, hi, v);
  throw std::invalid_argument(option + buf);
}

}  // namespace tb::cli
