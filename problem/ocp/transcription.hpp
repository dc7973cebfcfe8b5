// Multiple shooting of an OcpSpec into the NLP contract, with exact first and second derivatives.
#pragma once

#include <memory>
#include <vector>

#include "backends/nlp/nlp.hpp"
#include "backends/nlp/stage_view.hpp"
#include "integrators/integrator.hpp"
#include "problem/ocp/ocp.hpp"
#include "problem/ocp/robot_dynamics.hpp"

namespace tb {

/// The transcribed NLP. Decision vector w = [x_0 u_0 x_1 u_1 ... x_{N-1} u_{N-1} x_N] (9N+6 entries).
/// Interval i is stage i of stages(spec): its delta, its model (loaded or not) and its balance rows.
///
/// Constraint order (documented so that tests and reports can address rows):
///   for each interval i = 0..N-1: the defect x_{i+1} - Phi_i(x_i, u_i) = 0 (6 rows), then, if balance
///   is on at stage i, b(x_i, u_i) >= 0 (2 rows: mu_r, mu_f), then, if balance_end is on at stage i
///   (OcpSpec::constraints_at_interval_end), b(Phi_i(x_i, u_i), u_i) >= 0 with interval i's model (2 rows:
///   the balance at the interval's own integrated end state, which is x_{i+1} where the defect vanishes), then
///   for each sub-point j = 1..P (OcpSpec::constraints_at_subpoints) x_min <= s_ij <= x_max on the n_box
///   velocity components (3..5) with a finite bound, in component order (n_box rows), and, if balance is on at
///   stage i, b(s_ij, u_i) >= 0 (2 rows), where s_ij = Phi_i(x_i, u_i; j delta_i / (P + 1));
///   then the event rows: ballistic g(x_k) = 0 (1 row) if release_knot, qd_N = 0 (3 rows) if
///   zero_final_velocity.
/// Fixed x_0 / x_N are imposed through equal variable bounds (so every backend sees them as bounds);
/// a fixed value wins over the state box where it lies outside it.
///
/// Jacobian pattern (row by row, ascending columns): per defect row the 9 entries of -dPhi_i/d(x_i, u_i)
/// then the 1 of x_{i+1}; per balance row 9 entries in (x_i, u_i); per end row 9 entries in (x_i, u_i)
/// (Phi_i depends on them only); per sub-point row 9 entries in (x_i, u_i) (s_ij likewise);
/// the ballistic row 6 entries in x_k; the final-velocity rows 1 entry each:
/// nnz = 60 N + 18 [per balance stage] + 18 [per end-row stage] + 9 P (n_box + 2 [with balance]) [per
/// stage] + 6 [ballistic] + 3 [qd_N].
/// Hessian pattern: the lower triangle of a dense 9x9 block on (x_i, u_i) per knot i < N and of a 6x6
/// block on x_N, each column by column (x_{i+1} enters the defects linearly; the end and sub-point rows
/// add no entry, their second derivatives lie in knot i's block): nnz = 45 N + 21.
///
/// Stage view (stage_layout(), backends/nlp/stage_view.hpp), offered for every spec: stage i < N is
/// (x_i, u_i) with the 6 defect rows of interval i as its dynamics and its balance, end and sub-point rows
/// as path rows; stage N is x_N alone; the ballistic row g(x_k) is a path row of stage k, the
/// final-velocity rows of stage N (each depends on one knot); there are no extra rows.
///
/// Phi_i, b(x_i, u_i), b(Phi_i, u_i) and the sub-points (and their first derivatives) are cached per
/// interval, keyed by (x_i, u_i). The end rows cost no integration of their own: they read the defect's
/// Phi_i and dPhi_i/dz_i, and in hessian_values() their Phi_i'' term joins the defect's in one
/// step_hessian (weights mu_i - db/ds^T l_e). Each sub-point costs one more integration of its interval
/// (over tau_j) with first and, in hessian_values(), second derivatives: constraints() and
/// jacobian_values() at the same w integrate each interval once.
class MultipleShootingNlp final : public Nlp {
 public:
  /// The integrator is borrowed (it must outlive the NLP); exact Hessians need
  /// integrator.has_second_derivatives(). Throws std::invalid_argument naming the spec and the key for
  /// an inconsistent spec (release_knot outside [0, N], x_min > x_max, non-finite x_init / x_final / W /
  /// R / rho, constraints_at_subpoints outside [0, 64], a phase with intervals < 0 or delta <= 0, a loaded phase after an unloaded one, x_final
  /// together with zero_final_velocity, or x_init and x_final both given with N = 0).
  MultipleShootingNlp(OcpSpec spec, Integrator& integrator);

  std::string name() const override;
  int num_variables() const override;
  int num_constraints() const override;
  void bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const override;
  void initial_point(VecRef w0) const override;
  const Sparsity& jacobian_sparsity() const override;
  const Sparsity& hessian_sparsity() const override;
  bool has_exact_hessian() const override;
  const StageLayout* stage_layout() const override;
  double objective(CVecRef w) override;
  void gradient(CVecRef w, VecRef grad) override;
  void constraints(CVecRef w, VecRef c) override;
  void jacobian_values(CVecRef w, VecRef values) override;
  void hessian_values(CVecRef w, double sigma, CVecRef lambda, VecRef values) override;

  /// Sets the start point proposed by initial_point() (default: every knot at rest at x_init's
  /// configuration, else x_final's, else the midpoint of the finite state bounds; zero inputs; clipped
  /// into the variable bounds, so fixed knots start at their values). Throws std::invalid_argument
  /// if w0 has not num_variables() entries.
  void set_initial_guess(const Eigen::VectorXd& w0);

  /// Balance rows' derivatives by forward AD (AD1, second-order HyperDual) instead of b's tape: the reference
  /// the tests and throwbench-micro compare with (the defects' reference is Rk4Derivatives::forward_ad).
  void set_reference_derivatives(bool on);

  /// Forgets the per-interval cache (needed only if the integrator's settings change between calls).
  void invalidate_cache();

  const OcpSpec& spec() const { return spec_; }
  int num_intervals() const { return N_; }
  /// Index of x_i / u_i in w.
  int x_index(int knot) const { return 9 * knot; }
  int u_index(int interval) const { return 9 * interval + 6; }
  Trajectory unpack(const Eigen::VectorXd& w) const;
  Eigen::VectorXd pack(const Trajectory& traj) const;

 private:
  struct Impl;
  OcpSpec spec_;
  Integrator& integrator_;
  int N_ = 0;
  std::shared_ptr<Impl> impl_;

  // Sub-point j of interval i (interval i's cache keyed at w): fills s_ij, ds_ij/dz_i and db/d(s, u).
  void subpoint_derivatives(int i, int j);
  // Queues the second derivatives of lambda^T (interval i's sub-point j rows) in z_i (hessian_values()).
  void queue_subpoint_hessian(int i, int j, CVecRef lambda);
  // Interval i's flow (its cache keyed at w): fills Phi_i and dPhi_i/dz_i.
  void flow_derivatives(int i);
  // Interval i's end rows (its cache keyed at w): fills Phi_i, dPhi_i/dz_i and db/d(s, u) at (Phi_i, u_i).
  void end_derivatives(int i);
};

}  // namespace tb
