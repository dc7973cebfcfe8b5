// The approaches as data: names and order of each pipeline, what each NLP provides, how it is built.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "problem/ocp/approach.hpp"

namespace tb::test_approach {
namespace {

std::vector<std::string> names(int approach) {
  std::vector<std::string> n;
  for (const ApproachNlp& a : approach_nlps(approach)) n.push_back(a.name);
  return n;
}

TEST(Approach, NamesAndOrder) {
  EXPECT_EQ(names(0), (std::vector<std::string>{"(14)", "(18)", "(20)"}));
  EXPECT_EQ(names(1), (std::vector<std::string>{"(22)", "(24)"}));
  EXPECT_EQ(names(2), (std::vector<std::string>{"(26)"}));
  EXPECT_THROW(approach_nlps(3), std::invalid_argument);
  EXPECT_THROW(approach_nlps(-1), std::invalid_argument);
}

TEST(Approach, WhatEachNlpProvides) {
  const auto& a0 = approach_nlps(0);
  EXPECT_EQ(a0[0].provides, NlpProvides::kReleaseState);
  EXPECT_EQ(a0[1].provides, NlpProvides::kThrowing);
  EXPECT_EQ(a0[2].provides, NlpProvides::kStopping);
  const auto& a1 = approach_nlps(1);
  EXPECT_EQ(a1[0].provides, NlpProvides::kThrowing);
  EXPECT_EQ(a1[1].provides, NlpProvides::kStopping);
  EXPECT_EQ(approach_nlps(2)[0].provides, NlpProvides::kBoth);
  // Only (14) starts at x_init at rest instead of the transcription's default point.
  for (int approach = 0; approach <= 2; ++approach)
    for (const ApproachNlp& a : approach_nlps(approach)) EXPECT_EQ(a.start_at_x_init, a.name == "(14)") << a.name;
}

TEST(Approach, EachNlpIsBuiltFromTheScenarioAndItsPredecessor) {
  const Scenario s = load_scenario("paper-a2");
  const Vec6 x_rel = (Vec6() << 9.9, 1.0, 0.5, 0.5, 2.0, 2.0).finished();
  for (int approach = 0; approach <= 2; ++approach)
    for (const ApproachNlp& a : approach_nlps(approach)) {
      SCOPED_TRACE(a.name);
      const OcpSpec o = a.make(s, x_rel);
      EXPECT_EQ(o.name, a.name);
      const int N = a.name == "(14)" ? 0 : a.name == "(26)" ? 90 : a.provides == NlpProvides::kThrowing ? 40 : 50;
      EXPECT_EQ(o.num_intervals(), N);
    }
  // The predecessor's last knot: the fixed x_N of (18), the fixed x_0 of (20) and (24).
  EXPECT_EQ(*approach_nlps(0)[1].make(s, x_rel).x_final, x_rel);
  EXPECT_EQ(*approach_nlps(0)[2].make(s, x_rel).x_init, x_rel);
  EXPECT_EQ(*approach_nlps(1)[1].make(s, x_rel).x_init, x_rel);
  // The first NLP of a pipeline does not depend on it.
  EXPECT_EQ(*approach_nlps(1)[0].make(s, x_rel).x_init, s.x_init);
  EXPECT_EQ(*approach_nlps(2)[0].make(s, x_rel).x_init, s.x_init);
}

}  // namespace
}  // namespace tb::test_approach
