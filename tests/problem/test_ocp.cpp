// The OCP's stage-wise view (stages, the payload rule) and its cost (spec section 7).
#include <gtest/gtest.h>

#include <stdexcept>

#include "problem/ocp/ocp.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb::test_ocp {
namespace {

TEST(Ocp, PayloadRule) {
  EXPECT_TRUE(loaded_before_release(0, 1));
  EXPECT_TRUE(loaded_before_release(39, 40));
  EXPECT_FALSE(loaded_before_release(40, 40));  // unloaded from the release knot on
  EXPECT_FALSE(loaded_before_release(0, 0));
}

// Sizes, loaded flags and deltas of the stage list of each single-phase and two-phase NLP.
TEST(Ocp, StagesOfEachNlp) {
  const Scenario s = load_scenario("paper-a2");
  const Vec6 x_rel = (Vec6() << 9.9, 1.0, 0.5, 0.5, 2.0, 2.0).finished();

  EXPECT_TRUE(stages(make_ocp_14(s)).empty());  // a single knot, no interval
  EXPECT_EQ(make_ocp_14(s).payload_knot(), 0);

  const OcpSpec o26 = make_ocp_26(s);
  const std::vector<OcpStage> s26 = stages(o26);
  ASSERT_EQ(s26.size(), 90u);
  EXPECT_EQ(o26.payload_knot(), 40);
  for (int i = 0; i < 90; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(s26[i].loaded, i < 40);  // (26b) for i < k = N_t, (26c) after
    EXPECT_EQ(s26[i].loaded, o26.loaded_at(i));
    EXPECT_EQ(s26[i].delta, 0.025);
    EXPECT_TRUE(s26[i].balance);
  }

  const OcpSpec o22 = make_ocp_22(s);
  const std::vector<OcpStage> s22 = stages(o22);
  ASSERT_EQ(s22.size(), 40u);
  EXPECT_EQ(o22.payload_knot(), 40);
  for (const OcpStage& st : s22) {
    EXPECT_TRUE(st.loaded);
    EXPECT_EQ(st.delta, 0.025);
    EXPECT_TRUE(st.balance);
  }
  EXPECT_EQ(stages(make_ocp_18(s, x_rel)).size(), 40u);
  EXPECT_TRUE(stages(make_ocp_18(s, x_rel)).back().loaded);

  const OcpSpec o24 = make_ocp_24(s, x_rel);
  const std::vector<OcpStage> s24 = stages(o24);
  ASSERT_EQ(s24.size(), 50u);
  EXPECT_EQ(o24.payload_knot(), 0);
  for (const OcpStage& st : s24) {
    EXPECT_FALSE(st.loaded);
    EXPECT_EQ(st.delta, 0.025);
  }
  EXPECT_EQ(stages(make_ocp_20(s, x_rel)).size(), 50u);
  EXPECT_FALSE(stages(make_ocp_20(s, x_rel)).front().loaded);

  // Without the balance constraint no stage carries it.
  for (const OcpStage& st : stages(make_ocp_26(load_scenario("paper-a2-torque70-nobalance")))) EXPECT_FALSE(st.balance);
}

TEST(Ocp, StagesFollowThePhases) {
  OcpSpec o;
  o.phases = {{"throwing", 2, 0.1, true}, {"empty", 0, 0.5, true}, {"stopping", 3, 0.2, false}};
  o.balance = false;
  const std::vector<OcpStage> st = stages(o);
  ASSERT_EQ(st.size(), 5u);
  EXPECT_EQ(o.payload_knot(), 2);
  const double delta[] = {0.1, 0.1, 0.2, 0.2, 0.2};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(st[i].delta, delta[i]);
    EXPECT_EQ(st[i].delta, o.delta_at(i));
    EXPECT_EQ(st[i].loaded, i < 2);
    EXPECT_FALSE(st[i].balance);
  }
}

TEST(Ocp, StagesOfAPlannedMotion) {
  Trajectory tr;
  tr.t = {0.0, 0.1, 0.3, 0.6};
  tr.x.assign(4, Vec6::Zero());
  tr.u.assign(3, Vec3::Zero());
  const std::vector<OcpStage> st = stages(tr, 2);
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[0].delta, 0.1);
  EXPECT_EQ(st[1].delta, 0.3 - 0.1);
  EXPECT_EQ(st[2].delta, 0.6 - 0.3);
  EXPECT_TRUE(st[0].loaded);
  EXPECT_TRUE(st[1].loaded);
  EXPECT_FALSE(st[2].loaded);
  tr.t.pop_back();
  EXPECT_THROW(stages(tr, 2), std::invalid_argument);
}

// The cost of spec section 7 against a hand computation on 2 intervals.
TEST(Ocp, CostOfATwoIntervalTrajectory) {
  OcpSpec o;
  o.W = Eigen::Vector3d(4.0, 1.0, 1.0).asDiagonal();
  o.R = Eigen::Vector3d(1.0, 2.0, 3.0).asDiagonal();
  o.rho = 5.0;
  Trajectory tr;
  tr.t = {0.0, 0.025, 0.05};
  tr.x = {(Vec6() << 1.0, 0.3, 0.4, 1.0, 2.0, 0.0).finished(),   // x_b = 1, qd = (1, 2, 0)
          (Vec6() << 2.0, -0.3, 0.7, 0.0, 1.0, 1.0).finished(),  // x_b = 2, qd = (0, 1, 1)
          (Vec6() << 3.0, 0.1, 0.2, 0.5, 0.0, 0.0).finished()};  // qd_N = (0.5, 0, 0)
  tr.u = {Vec3(1.0, 0.0, 1.0), Vec3(0.0, 1.0, 0.0)};
  // stage 0: qd^T W qd = 4 + 4 = 8, rho x_b^2 = 5, u^T R u = 1 + 3 = 4         -> 17
  // stage 1: qd^T W qd = 1 + 1 = 2, rho x_b^2 = 20, u^T R u = 2                  -> 24
  // knot N:  qd^T W qd = 4 * 0.25 = 1 (no rho, no input term)                    -> 1
  EXPECT_EQ(stage_cost(o, tr.x[0], tr.u[0]), 17.0);
  EXPECT_EQ(stage_cost(o, tr.x[1], tr.u[1]), 24.0);
  EXPECT_EQ(terminal_cost(o, tr.x[2]), 1.0);
  EXPECT_EQ(ocp_cost(o, tr), 42.0);
  // A non-symmetric W enters through its quadratic form only.
  o.W(0, 1) = 2.0;  // + 2 qd_0 qd_1
  EXPECT_EQ(terminal_cost(o, tr.x[2]), 1.0);
  EXPECT_EQ(ocp_cost(o, tr), 42.0 + 2.0 * 1.0 * 2.0);
  tr.u.pop_back();
  EXPECT_THROW(ocp_cost(o, tr), std::invalid_argument);
}

}  // namespace
}  // namespace tb::test_ocp
