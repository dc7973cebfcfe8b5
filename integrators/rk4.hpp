// Classic fourth-order Runge-Kutta with M substeps per interval (the paper's phi_{d-t}: one step).
// Derivatives are exact: the same templated flow is evaluated with AD scalars.
#pragma once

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

class Rk4Integrator final : public Integrator {
 public:
  explicit Rk4Integrator(int substeps = 1);
  std::string name() const override { return "rk4"; }
  bool has_second_derivatives() const override { return true; }
  void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
            Mat69* jac) override;
  void step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, const Vec6& mu,
                    Mat9& H) override;
  int substeps() const { return substeps_; }

 private:
  int substeps_;
};

}  // namespace tb
