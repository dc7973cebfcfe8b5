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

/// The payload rule (spec section 7): the ball is held until the release knot k, so interval i (and the
/// balance check at knot i) uses the loaded model iff i < k. Every user of the rule calls this.
inline bool loaded_before_release(int interval, int release_knot) { return interval < release_knot; }

/// One OCP, transcribed by multiple shooting into w = [x_0 u_0 ... x_{N-1} u_{N-1} x_N].
/// Intervals and knots are numbered across phases. The loaded phases come first: the payload leaves at
/// payload_knot(), the end of the last loaded phase (spec section 7).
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
  /// With balance on, also b(Phi_i(x_i, u_i), u_i) >= 0 with interval i's model at i = 0..N-1: the balance
  /// rows (eqs. 10-13) at each interval's end under its own input, at the interval's integrated end state
  /// (x_{i+1} once the defect holds; as a function of (x_i, u_i) alone the rows stay inside stage i). Without
  /// it b holds at the knots only and the support force leaks negative inside the interval (u_i is held
  /// while the state moves, and at x_{i+1} the next interval's input and, at release, its model differ).
  /// The state bounds need no end rows: x_{i+1} is the interval's end state once its defect holds, and it
  /// is boxed as a variable.
  bool constraints_at_interval_end = false;
  /// P >= 0 sub-points inside each interval at which the velocity bounds (28b: every velocity component
  /// with a finite bound) and, with balance on, b >= 0 (eqs. 10-13) also hold: the states
  /// s_ij = Phi_i(x_i, u_i; j delta_i / (P + 1)), j = 1..P, each the integrator's flow of interval i over
  /// that shorter time under u_i with interval i's model (so a function of (x_i, u_i) only). Without them
  /// the bounds and b hold at the knots only, and velocity peaks and the support force leak past them
  /// inside the interval. The position bounds get no sub-point rows: a position can pass its bound inside
  /// an interval only where its velocity changes sign there (second order in delta), and where a joint
  /// rests at its bound over an interval (paper-a2-torque70: q2 = pi/2) the sub-point row and the knots'
  /// variable bounds have dependent gradients, so the multipliers are not unique and the least-squares
  /// KKT check (measure_kkt) cannot confirm the optimum. The interval's end is x_{i+1} (boxed as a
  /// variable) and, for b, constraints_at_interval_end.
  int constraints_at_subpoints = 0;

  std::optional<Vec6> x_init;       ///< x_0 fixed (18c, 20c, 22c, 24c, 26e)
  std::optional<Vec6> x_final;      ///< x_N fixed (18d)
  bool zero_final_velocity = false; ///< qd_N = 0 (20d, 24d, 26f)
  std::optional<int> release_knot;  ///< knot k with g(x_k) = 0 (14c, 22d, 26d)
  double x_goal = 0;                ///< goal of the ballistic constraint

  int num_intervals() const;
  /// Knot k at which the payload leaves: the intervals of the loaded phases (N_t for (26), N for (18)
  /// and (22), 0 for (20) and (24)).
  int payload_knot() const;
  /// Model of interval / knot i: loaded_before_release(i, payload_knot()).
  bool loaded_at(int i) const;
  double delta_at(int i) const;
  double time_at(int knot) const;
};

/// One interval of the transcription, as the phases make it: the stage-wise view of the OCP.
struct OcpStage {
  double delta = 0;     ///< interval length [s]
  bool loaded = true;   ///< dynamics and balance with the payload (loaded_before_release)
  bool balance = true;  ///< path constraint b(x_i, u_i) >= 0 imposed on this stage (eq. 11)
  bool balance_end = false;  ///< also b(Phi_i(x_i, u_i), u_i) >= 0 with this stage's model (constraints_at_interval_end)
  int subpoints = 0;  ///< box (and, with balance, b) rows at P interior sub-points (constraints_at_subpoints)
};

/// The N stages of `spec`, interval by interval (empty for (14)).
std::vector<OcpStage> stages(const OcpSpec& spec);

/// Trajectory extracted from (or packed into) a decision vector.
struct Trajectory {
  std::vector<double> t;   ///< knot times, size N+1
  std::vector<Vec6> x;     ///< states, size N+1
  std::vector<Vec3> u;     ///< inputs, size N
};

/// The stages of a planned motion (traj.u.size() intervals) whose payload leaves at knot release_knot:
/// delta_i = t_{i+1} - t_i, loaded_before_release(i, release_knot), balance on. Throws
/// std::invalid_argument unless traj has one more time than inputs.
std::vector<OcpStage> stages(const Trajectory& traj, int release_knot);

/// The cost of spec section 7 (18a, 20a, 22a, 24a, 26a): stage i < N contributes
/// qd_i^T W qd_i + rho x_b,i^2 + u_i^T R u_i, knot N qd_N^T W qd_N.
double stage_cost(const OcpSpec& spec, const Vec6& x, const Vec3& u);
double terminal_cost(const OcpSpec& spec, const Vec6& x_N);
/// The whole cost of a trajectory (any N: the weights W, R and rho of `spec` are used, not its phases).
/// Throws std::invalid_argument unless traj.x has traj.u.size() + 1 states.
double ocp_cost(const OcpSpec& spec, const Trajectory& traj);

/// The paper's parameters W = diag(1/(h1 h2), 1, 1), R = I_3 (27b).
Mat3 paper_W(const RobotParams& p);

}  // namespace tb
