// The one list of statuses (tb::termination_list) and every backend's mapping onto it: docs/statuses.md's
// table equals the backends' own tables, and small NLPs reach the statuses that are cheap to reach.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "backends/factory/factory.hpp"
#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/nlp/solver.hpp"
#include "backends/slsqp/slsqp_solver.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb {
namespace test_statuses {

using Rows = std::map<std::string, std::vector<std::pair<std::string, std::string>>>;

// docs/statuses.md: the list's rows "| `name` | meaning |" and the mapping's "| backend | `native` | `status` |".
void read_docs(std::set<std::string>* names, Rows* mapping) {
  std::ifstream in(std::string(THROWBENCH_SOURCE_DIR) + "/docs/statuses.md");
  ASSERT_TRUE(in) << "docs/statuses.md";
  for (std::string l; std::getline(in, l);) {
    std::vector<std::string> cells;
    std::istringstream row(l);
    for (std::string c; std::getline(row, c, '|');) {
      const size_t a = c.find_first_not_of(' '), b = c.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : c.substr(a, b - a + 1));
    }
    auto code = [](const std::string& c) { return c.size() > 2 && c.front() == '`' ? c.substr(1, c.size() - 2) : c; };
    if (cells.size() == 3 && cells[1].rfind("`", 0) == 0) names->insert(code(cells[1]));
    if (cells.size() == 4 && cells[2].rfind("`", 0) == 0) (*mapping)[cells[1]].emplace_back(code(cells[2]), code(cells[3]));
  }
}

TEST(Statuses, OneListEachNameOnce) {
  std::set<std::string> names;
  int index = 0;
  for (const TerminationInfo& t : termination_list()) {
    EXPECT_EQ(static_cast<int>(t.status), index++);  // the enum's order, none left out
    EXPECT_TRUE(names.insert(t.name).second) << t.name;
    EXPECT_EQ(to_string(t.status), t.name);
    EXPECT_EQ(parse_termination(t.name), t.status);
  }
  EXPECT_EQ(index, static_cast<int>(Termination::kUnknown) + 1);
  EXPECT_EQ(to_string(Termination::kRestorationFailed), "restoration_failed");
  EXPECT_THROW(parse_termination("solved"), std::invalid_argument);
}

TEST(Statuses, TheDocsTableIsEveryBackendsMapping) {
  std::set<std::string> documented;
  Rows rows;
  read_docs(&documented, &rows);
  std::set<std::string> listed;
  for (const TerminationInfo& t : termination_list()) listed.insert(t.name);
  EXPECT_EQ(documented, listed);
  const std::map<std::string, const std::vector<std::pair<std::string, Termination>>*> code = {
      {"ipopt", &ipopt_statuses()}, {"sqp", &sqp_statuses()}, {"slsqp", &slsqp_statuses()}};
  for (const auto& [backend, list] : code) {
    SCOPED_TRACE(backend);
    std::vector<std::pair<std::string, std::string>> expected;
    for (const auto& [native, status] : *list) expected.emplace_back(native, to_string(status));
    EXPECT_EQ(rows[backend], expected);
  }
  EXPECT_EQ(rows.size(), code.size());
}

SolveSummary solve(const std::string& backend, Nlp& nlp, SolverOptions o) {
  o.time_limit_s = 30;
  return create_solver(backend)->solve(nlp, o);
}

// min x0^2 + x1^2 s.t. x0 + x1 = 1, from `start`, where every evaluation away from the start point is NaN:
// no trial point can be accepted, by the line search or by the restoration.
std::unique_ptr<testing::DenseNlp> stuck_at(double x0, double x1) {
  using Vec = Eigen::VectorXd;
  using Mat = Eigen::MatrixXd;
  auto p = std::make_unique<testing::DenseNlp>();
  p->label = "stuck";
  p->n = 2;
  p->m = 1;
  p->w_l = Vec::Constant(2, -10);
  p->w_u = Vec::Constant(2, 10);
  p->g_l = p->g_u = Vec::Constant(1, 1.0);
  p->w0 = Vec(2);
  p->w0 << x0, x1;
  const Vec w0 = p->w0;
  const double nan = std::nan("");
  p->f = [w0, nan](const Vec& x) { return x == w0 ? x.squaredNorm() : nan; };
  p->grad_f = [](const Vec& x) { return Vec(2 * x); };
  p->c = [w0, nan](const Vec& x) { return Vec(Vec::Constant(1, x == w0 ? x.sum() : nan)); };
  p->jac_c = [](const Vec&) { return Mat(Mat::Ones(1, 2)); };
  p->hess_lag = [](const Vec&, double sigma, const Vec&) { return Mat(2 * sigma * Mat::Identity(2, 2)); };
  return p;
}

// Far from feasible (violation 1), the restoration's own line search finds no point: restoration_failed, with
// no claim of infeasibility (it was numerical_trouble).
TEST(Statuses, SqpRestorationThatFindsNoPointIsRestorationFailed) {
  auto p = stuck_at(0, 0);
  const SolveSummary s = solve("sqp", *p, {});
  EXPECT_EQ(s.status, Termination::kRestorationFailed) << s.BriefReport() << "\n" << s.message;
  EXPECT_EQ(s.native_status, "restoration_failure");
  EXPECT_NE(s.message.find("restoration: the line search on the constraint violation failed"), std::string::npos)
      << s.message;
}

// At a point feasible to rounding (violation 2e-14, below any tolerance the suite accepts, above this one of
// 1e-300) no step reduces the violation: the restoration failed at a feasible point. It used to say infeasible.
TEST(Statuses, SqpStuckAtAFeasiblePointIsRestorationFailedNotInfeasible) {
  auto p = stuck_at(0.5, 0.5 + 2e-14);
  SolverOptions o;
  o.tol = 1e-300;
  const SolveSummary s = solve("sqp", *p, o);
  EXPECT_EQ(s.status, Termination::kRestorationFailed) << s.BriefReport() << "\n" << s.message;
  EXPECT_EQ(s.native_status, "restoration_failure");
  EXPECT_NE(s.message.find("no step reduces the constraint violation"), std::string::npos) << s.message;
  EXPECT_LT(s.primal_inf, 1e-12);
}

// The infeasible problem still is infeasible (its violation, 1.59, is far above rounding).
TEST(Statuses, SqpInfeasibleProblemStaysInfeasible) {
  auto p = testing::infeasible_toy();
  const SolveSummary s = solve("sqp", *p, {});
  EXPECT_EQ(s.status, Termination::kInfeasible) << s.BriefReport();
  EXPECT_EQ(s.native_status, "infeasible_stationary");
}

// Ipopt on the same problem: its restoration phase fails too, and says so (it was numerical_trouble).
TEST(Statuses, IpoptRestorationFailedIsRestorationFailed) {
  auto p = stuck_at(0, 0);
  const SolveSummary s = solve("ipopt", *p, {});
  EXPECT_EQ(s.status, Termination::kRestorationFailed) << s.FullReport();
  EXPECT_EQ(s.native_status, "Restoration_Failed");
}

}  // namespace test_statuses
}  // namespace tb
