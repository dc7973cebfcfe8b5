// docs/scenarios.md, robots.md and matrices.md list every key their readers accept: the scenario reader's
// own lists (read from its "unknown key (expected one of: ...)" errors), the robot's parameter names, the
// matrix reader's key lists. A key added to a reader without its line in the docs fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "backends/factory/factory.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::test_docs {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The keys of a docs page: the first cell of every table row, "| `key` |".
std::set<std::string> documented(const std::string& page) {
  std::set<std::string> keys;
  std::istringstream lines(read(std::string(THROWBENCH_SOURCE_DIR) + "/docs/" + page));
  for (std::string l; std::getline(lines, l);)
    if (l.rfind("| `", 0) == 0) keys.insert(l.substr(3, l.find('`', 3) - 3));
  return keys;
}

// The keys a reader lists in its error for an unknown key, each with `prefix`: "... (expected one of: a, b)".
std::vector<std::string> listed_in_error(const std::string& text, const std::string& prefix) {
  std::string what;
  try {
    (void)parse_scenario(text, "probe.toml");
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  const std::string marker = "expected one of: ";
  const size_t a = what.find(marker);
  EXPECT_NE(a, std::string::npos) << what;
  if (a == std::string::npos) return {};
  const std::string list = what.substr(a + marker.size(), what.rfind(')') - a - marker.size());
  std::vector<std::string> keys;
  std::istringstream items(list);
  for (std::string k; std::getline(items, k, ',');) keys.push_back(prefix + k.substr(k.find_first_not_of(' ')));
  return keys;
}

std::string with_line_after(std::string text, const std::string& header, const std::string& line) {
  const size_t at = text.find(header);
  EXPECT_NE(at, std::string::npos) << header;
  return at == std::string::npos ? text : text.insert(at + header.size(), "\n" + line);
}

TEST(Docs, EveryScenarioKeyIsDocumented) {
  const std::set<std::string> docs = documented("scenarios.md");
  const std::string good = read(std::string(THROWBENCH_SOURCE_DIR) + "/problem/scenarios/paper-a2.toml");
  std::vector<std::string> keys = listed_in_error("zz_unknown = 1\n" + good, "");
  for (const std::string& k : listed_in_error(with_line_after(good, "[bounds]", "zz_unknown = 1"), "bounds."))
    keys.push_back(k);
  for (const std::string& k : listed_in_error(with_line_after(good, "[initial]", "zz_unknown = 1"), "initial."))
    keys.push_back(k);
  EXPECT_GT(keys.size(), 20u);
  for (const std::string& k : keys) EXPECT_TRUE(docs.count(k)) << k << " is accepted but not in docs/scenarios.md";
  for (const std::string& k : docs)
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k << " is documented but not accepted";
}

TEST(Docs, EveryRobotKeyIsDocumented) {
  const std::set<std::string> docs = documented("robots.md");
  std::set<std::string> keys(robot_param_names().begin(), robot_param_names().end());
  keys.insert("name");
  EXPECT_EQ(docs, keys);
}

TEST(Docs, EveryMatrixKeyIsDocumented) {
  const std::set<std::string> docs = documented("matrices.md");
  std::set<std::string> keys(suite::matrix_keys().begin(), suite::matrix_keys().end());
  for (const std::string& k : suite::sweep_keys()) keys.insert("sweep." + k);
  for (const std::string& k : suite::exclude_keys()) keys.insert("exclude." + k);
  // Every option a backend declares (Ipopt's are its own registry's: one row for them).
  keys.insert("options.ipopt");
  for (const std::string b : {"sqp", "slsqp"})
    for (const OptionSpec& o : create_solver(b)->option_specs()) keys.insert("options." + b + "." + o.name);
  EXPECT_EQ(docs, keys);
  // The reader refuses what is not in its lists, naming the key.
  EXPECT_THROW((void)suite::parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"sqp\"]\nzz = 1\n", "m.toml"),
               std::invalid_argument);
}

// A user's scenario given by path is named by its stem: in runs.csv's scenario column, hence in the report's
// tables and figure file names, and in the run id.
TEST(UserScenario, NamedByItsFileStem) {
  suite::RunSpec r;
  r.scenario = "/home/user/throws/far-goal.toml";
  EXPECT_EQ(r.scenario_name(), "far-goal");
  EXPECT_EQ(r.scenario_label(), "far-goal");
  r.variant.delta = 0.05;
  EXPECT_EQ(r.scenario_label(), "far-goal@delta=0.05");
  r.backend = "sqp";
  r.integrator = "rk4";
  r.hessian = "exact";
  r.tol = suite::TolTier{"default", 1e-6};
  EXPECT_EQ(suite::configuration_id(r), "far-goal+delta0.05_sqp_rk4_exact_default_cold");
  suite::RunSpec builtin;
  builtin.scenario = "paper-a2";
  EXPECT_EQ(builtin.scenario_label(), "paper-a2");
}

}  // namespace tb::test_docs
