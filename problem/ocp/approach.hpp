// The approaches as data (spec section 7, paper section 4): which NLPs each solves, in which order, what
// each contributes to the motion, and how each is built from the scenario and its predecessor's result.
#pragma once

#include <string>
#include <vector>

#include "problem/ocp/ocp.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb {

/// What an NLP's solution contributes to the whole motion.
enum class NlpProvides {
  kReleaseState,  ///< only the kinematic release state x_rel ((14)); no phase of the motion
  kThrowing,      ///< the throwing phase, knots 0..N_t ((18), (22))
  kStopping,      ///< the stopping phase, appended after the release knot ((20), (24))
  kBoth,          ///< the whole motion, both phases ((26))
};

/// One NLP of an approach's pipeline. Each NLP after the first is attempted only when its predecessor
/// succeeded, and is built from the state that predecessor ends in (its last knot: x_rel after (14),
/// (18) and (22)).
struct ApproachNlp {
  std::string name;      ///< "(14)", "(18)", "(20)", "(22)", "(24)", "(26)"
  NlpProvides provides;
  /// The OCP from the scenario and the predecessor's last knot (the first NLP ignores the state).
  OcpSpec (*make)(const Scenario& s, const Vec6& previous_end);
  /// Start from the scenario's x_init at rest, clipped into the bounds, instead of the transcription's
  /// default point ((14), which fixes no knot, so its default would be the middle of its bounds).
  bool start_at_x_init = false;
};

/// The pipeline of an approach: 0: (14) -> (18) -> (20), 1: (22) -> (24), 2: (26).
/// Throws std::invalid_argument for another approach.
const std::vector<ApproachNlp>& approach_nlps(int approach);

}  // namespace tb
