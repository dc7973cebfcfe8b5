// The abstract optimal control problem: one description from which every paper NLP
// ((14), (18), (20), (22), (24), (26)) is built (spec section 7, paper section 4).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "problem/model/ad.hpp"
#include "problem/model/robot.hpp"

namespace tb {

/// Box bounds on the state and input (paper (28), (29)); +-inf where unbounded.
struct OcpBounds {
  Vec6 x_min, x_max;
  Vec3 u_min, u_max;
};

/// A phase: `intervals` intervals of length `delta`, all with the loaded or the unloaded model.
struct OcpPhase {
  std::string name;   ///< "throwing" or "stopping"
  int intervals = 0;  ///< N_t or N_s
  double delta = 0;   ///< interval length [s]
  bool loaded = true; ///< payload attached (superscript l in the paper)
};

/// One OCP, transcribed by multiple shooting into w = [x_0 u_0 ... x_{N-1} u_{N-1} x_N].
/// Intervals and knots are numbered across phases; interval i and the balance check at knot i use
/// the model of the phase that interval i belongs to (spec section 7).
struct OcpSpec {
  std::string name;                 ///< e.g. "(26)"
  RobotParams robot;
  std::vector<OcpPhase> phases;     ///< empty for (14): a single knot, w = x_0

  // Cost (spec section 7): sum_{i<N} (qd_i^T W qd_i + rho x_b,i^2 + u_i^T R u_i) + qd_N^T W qd_N.
  Mat3 W = Mat3::Identity();        ///< velocity weight, diag(1/(h1 h2), 1, 1) in the paper
  Mat3 R = Mat3::Identity();        ///< input weight
  double rho = 0;                   ///< base-position weight (0: the term is absent)

  OcpBounds bounds;                 ///< applied at every knot (state) and interval (input)
  bool balance = true;              ///< b(x_i, u_i) >= 0 at i = 0..N-1

  std::optional<Vec6> x_init;       ///< x_0 fixed (18c, 20c, 22c, 24c, 26e)
  std::optional<Vec6> x_final;      ///< x_N fixed (18d)
  bool zero_final_velocity = false; ///< qd_N = 0 (20d, 24d, 26f)
  std::optional<int> release_knot;  ///< knot k with g(x_k) = 0 (14c, 22d, 26d)
  double x_goal = 0;                ///< goal of the ballistic constraint

  int num_intervals() const;
  /// Model of interval / knot i: loaded iff i < k of the phase structure.
  bool loaded_at(int i) const;
  double delta_at(int i) const;
  double time_at(int knot) const;
};

/// The paper's parameters W = diag(1/(h1 h2), 1, 1), R = I_3 (27b).
Mat3 paper_W(const RobotParams& p);

}  // namespace tb
