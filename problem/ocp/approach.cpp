#include "problem/ocp/approach.hpp"

#include <stdexcept>

namespace tb {

namespace {

OcpSpec ocp_14(const Scenario& s, const Vec6&) { return make_ocp_14(s); }
OcpSpec ocp_18(const Scenario& s, const Vec6& x_rel) { return make_ocp_18(s, x_rel); }  // (14)'s knot
OcpSpec ocp_20(const Scenario& s, const Vec6& x_rel) { return make_ocp_20(s, x_rel); }  // (18)'s x_N = x_rel
OcpSpec ocp_22(const Scenario& s, const Vec6&) { return make_ocp_22(s); }
OcpSpec ocp_24(const Scenario& s, const Vec6& x_rel) { return make_ocp_24(s, x_rel); }  // (22)'s x_{N_t}
OcpSpec ocp_26(const Scenario& s, const Vec6&) { return make_ocp_26(s); }

}  // namespace

const std::vector<ApproachNlp>& approach_nlps(int approach) {
  // Approach 0: (14) finds x_rel, (18) throws from x_init to it, (20) stops from it.
  static const std::vector<ApproachNlp> a0 = {{"(14)", NlpProvides::kReleaseState, ocp_14, true},
                                              {"(18)", NlpProvides::kThrowing, ocp_18, false},
                                              {"(20)", NlpProvides::kStopping, ocp_20, false}};
  // Approach 1: (22) finds the throwing phase and x_rel = x_{N_t}, (24) stops from there.
  static const std::vector<ApproachNlp> a1 = {{"(22)", NlpProvides::kThrowing, ocp_22, false},
                                              {"(24)", NlpProvides::kStopping, ocp_24, false}};
  // Approach 2: (26), both phases at once.
  static const std::vector<ApproachNlp> a2 = {{"(26)", NlpProvides::kBoth, ocp_26, false}};
  switch (approach) {
    case 0: return a0;
    case 1: return a1;
    case 2: return a2;
    default:
      throw std::invalid_argument("approach " + std::to_string(approach) + ": must be 0, 1 or 2");
  }
}

}  // namespace tb
