// Classic fourth-order Runge-Kutta with M substeps per interval (the paper's phi_{d-t}: one step).
// Derivatives are exact, two ways (Rk4Derivatives): by the chain rule through the stages on f's recorded tape
// (the default), or, the reference kept for the tests and the micro benchmarks, by evaluating the same
// templated flow with AD scalars.
#pragma once

#include <memory>
#include <vector>

#include "integrators/integrator.hpp"

namespace tb {

/// RK4 flow of x_dot = f(x, u) over delta with `substeps` equal steps, zero-order-hold u.
template <class S>
VecS<S, kNx> rk4_flow(const ContinuousDynamics& f, VecS<S, kNx> x, const VecS<S, kNu>& u, double delta,
                      int substeps) {
  const S h(delta / substeps);
  const S half(0.5), sixth(1.0 / 6.0), two(2.0);
  for (int s = 0; s < substeps; ++s) {
    const VecS<S, kNx> k1 = f.f(x, u);
    const VecS<S, kNx> k2 = f.f((x + half * h * k1).eval(), u);
    const VecS<S, kNx> k3 = f.f((x + half * h * k2).eval(), u);
    const VecS<S, kNx> k4 = f.f((x + h * k3).eval(), u);
    x = x + (h * sixth) * (k1 + two * k2 + two * k3 + k4);
  }
  return x;
}

/// How Rk4Integrator differentiates a step.
enum class Rk4Derivatives {
  /// Reverse over the 4 M stages, with f's value, Jacobian and weighted Hessian from its tape
  /// (ContinuousDynamics::tape(); forward_ad where f has none): with Y_s = (y_s, u) the argument of stage s,
  /// k_s = f(Y_s) and a_s the adjoint of k_s in mu^T Phi, the step's Hessian is
  /// sum_s (dY_s/dz)^T [d^2 (a_s^T f) / dY^2](Y_s) (dY_s/dz), since every other operation of RK4 is linear.
  tape,
  /// rk4_flow evaluated with AD1 (Jacobian) and AD2 (Hessian: second-order forward mode in all 9 variables).
  forward_ad,
};

class Rk4Integrator final : public Integrator {
 public:
  explicit Rk4Integrator(int substeps = 1, Rk4Derivatives derivatives = Rk4Derivatives::tape);
  std::string name() const override { return "rk4"; }
  bool has_second_derivatives() const override { return true; }
  void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
            Mat69* jac) override;
  void step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, const Vec6& mu,
                    Mat9& H) override;
  int substeps() const { return substeps_; }
  Rk4Derivatives derivatives() const { return derivatives_; }

 private:
  int substeps_;
  Rk4Derivatives derivatives_;
  // Per stage of the last tape step: the tape's evaluation (kept for up to kKeptStages stages), the stage's
  // argument Y_s, dY_s/dz (9x9) and df/dY (6x9).
  static constexpr int kKeptStages = 8;
  std::vector<TapeEval> eval_;
  std::vector<Vec9> Y_;
  std::vector<Mat9> dY_;
  std::vector<Mat69> F_;
  // The step's value on the tape (the same operations as tape_forward's).
  void tape_value(const Tape& tape, const Vec6& x, const Vec3& u, double delta, Vec6& x_next);
  // The forward sweep of the tape method: x_next and, if jac, dPhi/dz.
  void tape_forward(const Tape& tape, const Vec6& x, const Vec3& u, double delta, Vec6& x_next, Mat69* jac);
};

}  // namespace tb
