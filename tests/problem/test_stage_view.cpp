// The transcription's stage view (backends/nlp/stage_view.hpp): a layout over the flat NLP that covers
// every variable and row once and holds every Jacobian and Hessian entry in its stage blocks or extra rows.
#include <gtest/gtest.h>

#include <string>

#include "backends/nlp/stage_view.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace tb::test_stage_view {
namespace {

Scenario coarse(const std::string& name, double delta) {
  Scenario s = load_scenario(name);
  s.delta = delta;
  return s;
}

std::string check(const MultipleShootingNlp& nlp, const StageLayout& l) {
  return check_stage_layout(l, nlp.num_variables(), nlp.num_constraints(), nlp.jacobian_sparsity(),
                            nlp.hessian_sparsity());
}

TEST(StageView, PaperA2CoarseCoversEveryEntry) {
  Rk4Integrator rk4;
  const MultipleShootingNlp nlp(make_ocp_26(coarse("paper-a2", 0.125)), rk4);
  const StageLayout* l = nlp.stage_layout();
  ASSERT_NE(l, nullptr);
  const int N = nlp.num_intervals();
  ASSERT_EQ(N, 18);  // 1 s + 1.25 s at 0.125 s
  EXPECT_EQ(check(nlp, *l), "");
  ASSERT_EQ(l->num_stages(), N + 1);
  // stage i: x_i, u_i, its 6 defect rows and its 2 balance rows; stage N: x_N alone
  for (int i = 0; i < N; ++i) {
    const StageLayout::Stage& s = l->stages[i];
    EXPECT_EQ(s.x, 9 * i);
    EXPECT_EQ(s.u, 9 * i + 6);
    EXPECT_EQ(s.nu, 3);
    EXPECT_EQ(s.dyn, 8 * i);
    EXPECT_EQ(s.ndyn, 6);
    ASSERT_EQ(s.path.size(), i == 8 ? 3u : 2u);  // the release knot's stage also holds the ballistic row
    EXPECT_EQ(s.path[0], 8 * i + 6);
    EXPECT_EQ(s.path[1], 8 * i + 7);
  }
  EXPECT_EQ(l->stages[N].x, 9 * N);
  EXPECT_EQ(l->stages[N].nu, 0);
  EXPECT_EQ(l->stages[N].ndyn, 0);
  // the ballistic row (one knot: the release knot k = 8) and qd_N = 0, the last 4 rows, as path rows
  const int m = nlp.num_constraints();
  ASSERT_EQ(l->stages[8].path.size(), 3u);
  EXPECT_EQ(l->stages[8].path[2], m - 4);
  ASSERT_EQ(l->stages[N].path.size(), 3u);
  for (int r = 0; r < 3; ++r) EXPECT_EQ(l->stages[N].path[r], m - 3 + r);
  EXPECT_TRUE(l->extra_rows.empty());
}

TEST(StageView, SubpointRowsArePathRows) {
  Rk4Integrator rk4;
  const MultipleShootingNlp nlp(make_ocp_26(coarse("aggressive-c1-s1", 0.25)), rk4);
  const StageLayout* l = nlp.stage_layout();
  ASSERT_NE(l, nullptr);
  EXPECT_EQ(check(nlp, *l), "");
  // balance (2) + one sub-point: the 3 boxed velocities and its balance (2)
  EXPECT_EQ(l->stages[0].path.size(), 7u);
}

// The interval-end rows b(Phi_i(x_i, u_i), u_i) are functions of (x_i, u_i): path rows of stage i, so the
// scenarios that have them (at their own discretization) get a stage view too.
TEST(StageView, IntervalEndRowsArePathRows) {
  for (const char* name : {"paper-a2-torque70", "aggressive-c1-s2", "aggressive-c2-s2", "aggressive-c3-s2"}) {
    SCOPED_TRACE(name);
    const Scenario sc = load_scenario(name);
    ASSERT_TRUE(sc.constraints_at_interval_end);
    Rk4Integrator rk4;
    const MultipleShootingNlp nlp(make_ocp_26(sc), rk4);
    const StageLayout* l = nlp.stage_layout();
    ASSERT_NE(l, nullptr);
    EXPECT_EQ(check(nlp, *l), "");
    ASSERT_EQ(l->num_stages(), nlp.num_intervals() + 1);
    EXPECT_TRUE(l->extra_rows.empty());
    // stage 0: balance (2), end rows (2), P sub-points of the 3 boxed velocities and balance (2)
    const int P = sc.constraints_at_subpoints;
    EXPECT_EQ(l->stages[0].path.size(), static_cast<size_t>(2 + 2 + 5 * P));
    EXPECT_EQ(l->stages[0].path[2], 8);  // the end rows follow the 6 defects and the 2 knot balance rows
  }
}

TEST(StageView, CheckNamesTheFirstViolation) {
  Rk4Integrator rk4;
  const MultipleShootingNlp nlp(make_ocp_26(coarse("paper-a2", 0.25)), rk4);
  const StageLayout good = *nlp.stage_layout();
  StageLayout l = good;
  l.stages.back().path.pop_back();
  EXPECT_NE(check(nlp, l).find("not listed"), std::string::npos) << check(nlp, l);
  l = good;
  l.stages[1].path.push_back(l.stages[0].path[0]);
  EXPECT_NE(check(nlp, l).find("listed twice"), std::string::npos) << check(nlp, l);
  // moving a balance row of stage 0 to stage 1: its entries in (x_0, u_0) are then outside
  l = good;
  l.stages[1].path.push_back(l.stages[0].path.back());
  l.stages[0].path.pop_back();
  EXPECT_NE(check(nlp, l).find("Jacobian entry"), std::string::npos) << check(nlp, l);
  l = good;
  l.stages[0].nu = 0;  // u_0 in no stage
  EXPECT_NE(check(nlp, l).find("in no stage"), std::string::npos) << check(nlp, l);
  l = good;
  l.stages[0].ndyn = 5;  // fewer dynamics rows than x_1 has components
  EXPECT_NE(check(nlp, l).find("dynamics rows"), std::string::npos) << check(nlp, l);
}

TEST(StageView, HessianCouplingStagesIsRejected) {
  // two stages of one state each, x_1 = x_0 (one dynamics row): a Hessian entry (x_1, x_0) leaves the blocks
  StageLayout l;
  l.stages.resize(2);
  l.stages[0] = {0, 1, 1, 0, 0, 1, {}};
  l.stages[1] = {1, 1, 2, 0, 1, 0, {}};
  const Sparsity jac{{0, 0}, {0, 1}};
  EXPECT_EQ(check_stage_layout(l, 2, 1, jac, Sparsity{{0, 1}, {0, 1}}), "");
  EXPECT_NE(check_stage_layout(l, 2, 1, jac, Sparsity{{1}, {0}}).find("couples stages 1 and 0"), std::string::npos);
  // a dynamics row's entry in x_1 must be on its own component: a second state component breaks it
  EXPECT_NE(check_stage_layout(l, 2, 1, Sparsity{{0}, {2}}, Sparsity{}).find("outside"), std::string::npos);
}

}  // namespace
}  // namespace tb::test_stage_view
