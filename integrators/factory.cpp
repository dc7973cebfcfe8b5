#include <stdexcept>

#include "integrators/integrator.hpp"
#include "integrators/rk4.hpp"
#include "integrators/cvodes.hpp"

namespace tb {

std::unique_ptr<Integrator> create_integrator(const std::string& name, const IntegratorOptions& options) {
  if (name == "rk4") return std::make_unique<Rk4Integrator>(options.rk4_substeps);
  if (name == "cvodes") return std::make_unique<CvodesIntegrator>(options);
  std::string known;
  for (const std::string& n : integrator_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("--integrator: unknown integrator '" + name + "' (known: " + known + ")");
}

std::vector<std::string> integrator_names() { return {"rk4", "cvodes"}; }

}  // namespace tb
