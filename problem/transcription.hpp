// Multiple shooting of an OcpSpec into the NLP contract, with exact first and second derivatives.
#pragma once

#include <memory>
#include <vector>

#include "backends/nlp.hpp"
#include "integrators/integrator.hpp"
#include "problem/ocp.hpp"
#include "problem/robot_dynamics.hpp"

namespace tb {

/// Trajectory extracted from (or packed into) a decision vector.
struct Trajectory {
  std::vector<double> t;   ///< knot times, size N+1
  std::vector<Vec6> x;     ///< states, size N+1
  std::vector<Vec3> u;     ///< inputs, size N
};

/// The transcribed NLP. Decision vector w = [x_0 u_0 x_1 u_1 ... x_{N-1} u_{N-1} x_N] (9N+6 entries).
///
/// Constraint order (documented so that tests and reports can address rows):
///   for each interval i = 0..N-1: the defect x_{i+1} - Phi_i(x_i, u_i) = 0 (6 rows), then, if balance
///   is on, b(x_i, u_i) >= 0 (2 rows: mu_r, mu_f);
///   then the event rows: ballistic g(x_k) = 0 (1 row) if release_knot, qd_N = 0 (3 rows) if
///   zero_final_velocity.
/// Fixed x_0 / x_N are imposed through equal variable bounds (so every backend sees them as bounds).
class MultipleShootingNlp final : public Nlp {
 public:
  /// The integrator is borrowed (it must outlive the NLP); exact Hessians need
  /// integrator.has_second_derivatives().
  MultipleShootingNlp(OcpSpec spec, Integrator& integrator);

  std::string name() const override;
  int num_variables() const override;
  int num_constraints() const override;
  void bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const override;
  void initial_point(VecRef w0) const override;
  const Sparsity& jacobian_sparsity() const override;
  const Sparsity& hessian_sparsity() const override;
  bool has_exact_hessian() const override;
  double objective(CVecRef w) override;
  void gradient(CVecRef w, VecRef grad) override;
  void constraints(CVecRef w, VecRef c) override;
  void jacobian_values(CVecRef w, VecRef values) override;
  void hessian_values(CVecRef w, double sigma, CVecRef lambda, VecRef values) override;

  /// Sets the start point proposed by initial_point() (default: x_init held at rest, zero inputs,
  /// or the midpoint of finite bounds where no x_init is given).
  void set_initial_guess(const Eigen::VectorXd& w0);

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
};

}  // namespace tb
