// SUNDIALS CVODES: BDF with Newton iterations and a dense linear solver, the right-hand side's
// Jacobian by AD, forward sensitivities for dPhi/d(x, u). No second derivatives.
#pragma once

#include <memory>

#include "integrators/integrator.hpp"

namespace tb {

class CvodesIntegrator final : public Integrator {
 public:
  explicit CvodesIntegrator(const IntegratorOptions& options = {});
  ~CvodesIntegrator() override;
  CvodesIntegrator(const CvodesIntegrator&) = delete;
  CvodesIntegrator& operator=(const CvodesIntegrator&) = delete;

  std::string name() const override { return "cvodes"; }
  bool has_second_derivatives() const override { return false; }
  void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
            Mat69* jac) override;
  void step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, const Vec6& mu,
                    Mat9& H) override;
  const IntegratorOptions& options() const { return options_; }

 private:
  struct Impl;
  IntegratorOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tb
