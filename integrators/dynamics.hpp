// The continuous dynamics x_dot = phi(x, u) as integrators see it: no robot in sight.
#pragma once

#include "problem/model/ad.hpp"
#include "problem/model/tape.hpp"

namespace tb {

/// Continuous-time dynamics with nx = 6, nu = 3, evaluable on every scalar type the
/// integrators differentiate with. One implementation per model (RobotDynamics below forwards
/// to the templated problem/model/model.hpp), so integrators never see a second copy of the model.
class ContinuousDynamics {
 public:
  virtual ~ContinuousDynamics() = default;
  virtual VecS<double, kNx> f(const VecS<double, kNx>& x, const VecS<double, kNu>& u) const = 0;
  virtual VecS<AD1, kNx> f(const VecS<AD1, kNx>& x, const VecS<AD1, kNu>& u) const = 0;
  virtual VecS<AD2, kNx> f(const VecS<AD2, kNx>& x, const VecS<AD2, kNu>& u) const = 0;
  /// The recorded tape of f in z = (x, u) (problem/model/tape.hpp), recorded from the same template as f(),
  /// or nullptr: integrators then differentiate f() with the AD scalars.
  virtual const Tape* tape() const { return nullptr; }
};

}  // namespace tb
