// One interface for every integrator used by the multiple-shooting defects (acados-style:
// the transcription does not care which integrator it holds).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "integrators/dynamics.hpp"

namespace tb {

/// Counters every integrator keeps (reported by the suite as rhs_evals / sens_evals).
struct IntegratorStats {
  long rhs_evals = 0;   ///< evaluations of phi(x, u) in double
  long sens_evals = 0;  ///< evaluations that produced first (or second) derivatives
};

/// Options shared by the integrators, with documented defaults.
struct IntegratorOptions {
  int rk4_substeps = 1;     ///< RK4: substeps per interval (1 = the paper's single RK4 step)
  double rtol = 1e-8;       ///< CVODES relative tolerance
  double atol = 1e-10;      ///< CVODES absolute tolerance
  long max_steps = 20000;   ///< CVODES: internal steps per interval before it gives up
};

/// x+ = Phi(x, u; delta): the zero-order-hold flow of ContinuousDynamics over one interval.
/// Implementations own a workspace; not thread safe.
class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string name() const = 0;

  /// Whether step_hessian() is available (RK4: yes, by AD; CVODES: no -> quasi-Newton Hessian).
  virtual bool has_second_derivatives() const = 0;

  /// x_next = Phi(x, u); if jac != nullptr, jac = [dPhi/dx, dPhi/du] (6x9).
  /// Throws std::runtime_error when the integration fails (message names the integrator).
  virtual void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
                    Mat69* jac) = 0;

  /// x_next[p] = Phi(x[p], u[p]) for p < count, one f and delta for all: the values of `count` step()s
  /// without derivatives, to the bit (a batch lets an integrator share work across the steps; this default
  /// takes them one by one).
  virtual void step_values(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                           Vec6* x_next) {
    for (int p = 0; p < count; ++p) step(f, x[p], u[p], delta, x_next[p], nullptr);
  }

  /// x_next[p] and jac[p] = [dPhi/dx, dPhi/du] at (x[p], u[p]) for p < count: `count` step()s with their
  /// Jacobians, to the bit (default: one by one).
  virtual void step_jacobians(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                              Vec6* x_next, Mat69* jac) {
    for (int p = 0; p < count; ++p) step(f, x[p], u[p], delta, x_next[p], &jac[p]);
  }

  /// H = second derivative of mu^T Phi(x, u) with respect to z = (x, u) (9x9, symmetric).
  /// Throws std::logic_error when has_second_derivatives() is false.
  virtual void step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta,
                            const Vec6& mu, Mat9& H) = 0;

  /// H[p] = second derivative of mu[p]^T Phi(x[p], u[p]) in z (9x9) for p < count: `count` step_hessian()s, to
  /// the bit (default: one by one).
  virtual void step_hessians(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                             const Vec6* mu, Mat9* H) {
    for (int p = 0; p < count; ++p) step_hessian(f, x[p], u[p], delta, mu[p], H[p]);
  }

  const IntegratorStats& stats() const { return stats_; }
  void reset_stats() { stats_ = IntegratorStats{}; }

 protected:
  IntegratorStats stats_;
};

/// Creates "rk4" or "cvodes"; throws std::invalid_argument naming the unknown integrator and the known ones.
std::unique_ptr<Integrator> create_integrator(const std::string& name, const IntegratorOptions& options = {});
/// The names create_integrator() knows.
std::vector<std::string> integrator_names();

}  // namespace tb
