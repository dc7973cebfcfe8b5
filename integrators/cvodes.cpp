// Placeholder until the CVODES integrator lands.
#include "integrators/cvodes.hpp"

#include <stdexcept>

namespace tb {
struct CvodesIntegrator::Impl {};
CvodesIntegrator::CvodesIntegrator(const IntegratorOptions& options) : options_(options) {}
CvodesIntegrator::~CvodesIntegrator() = default;
void CvodesIntegrator::step(const ContinuousDynamics&, const Vec6&, const Vec3&, double, Vec6&, Mat69*) {
  throw std::logic_error("cvodes integrator is not built yet");
}
void CvodesIntegrator::step_hessian(const ContinuousDynamics&, const Vec6&, const Vec3&, double, const Vec6&, Mat9&) {
  throw std::logic_error("cvodes: no second derivatives (use a quasi-Newton Hessian)");
}
}  // namespace tb
