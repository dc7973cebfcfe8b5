#include <stdexcept>

#include "integrators/integrator.hpp"
#include "integrators/rk4.hpp"
#include "integrators/cvodes.hpp"

namespace tb {

std::unique_ptr<Integrator> create_integrator(const std::string& name, const IntegratorOptions& options) {
  if (name == "rk4") return std::make_unique<Rk4Integrator>(options.rk4_substeps);
  if (name == "cvodes") return std::make_unique<CvodesIntegrator>(options);
  throw std::invalid_argument("--integrator: unknown integrator '" + name + "' (known: rk4, cvodes)");
}

}  // namespace tb
