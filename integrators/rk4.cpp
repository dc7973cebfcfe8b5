#include "integrators/rk4.hpp"

#include <stdexcept>
#include <string>

#include "problem/common/clock.hpp"

namespace tb {

Rk4Integrator::Rk4Integrator(int substeps) : substeps_(substeps) {
  if (substeps < 1) throw std::invalid_argument("rk4 substeps: must be >= 1 (got " + std::to_string(substeps) + ")");
}

void Rk4Integrator::step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
                         Mat69* jac) {
  ScopedTimer timer(stats_.time_s);
  if (!jac) {
    x_next = rk4_flow<double>(f, x, u, delta, substeps_);
    stats_.rhs_evals += 4 * substeps_;
    return;
  }
  Vec9 z;
  z << x, u;
  const VecS<AD1, kNz> za = seed_ad1(z);
  const VecS<AD1, kNx> xn = rk4_flow<AD1>(f, za.head<kNx>().eval(), za.tail<kNu>().eval(), delta, substeps_);
  for (int i = 0; i < kNx; ++i) {
    x_next(i) = xn(i).value();
    jac->row(i) = xn(i).derivatives().transpose();
  }
  stats_.sens_evals += 1;
}

void Rk4Integrator::step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta,
                                 const Vec6& mu, Mat9& H) {
  ScopedTimer timer(stats_.time_s);
  Vec9 z;
  z << x, u;
  const VecS<AD2, kNz> za = seed_ad2(z);
  const VecS<AD2, kNx> xn = rk4_flow<AD2>(f, za.head<kNx>().eval(), za.tail<kNu>().eval(), delta, substeps_);
  AD2 s(0.0);
  for (int i = 0; i < kNx; ++i) s += AD2(mu(i)) * xn(i);
  H = hessian_of(s);
  stats_.sens_evals += 1;
}

}  // namespace tb
