// The robot's ground dynamics (eq. 5) behind the ContinuousDynamics interface.
#pragma once

#include "integrators/dynamics.hpp"
#include "problem/model/model.hpp"

namespace tb {

/// phi(x, u) of the loaded (with payload) or unloaded robot, eq. (5).
class RobotDynamics final : public ContinuousDynamics {
 public:
  RobotDynamics(const RobotParams& params, bool loaded)
      : params_(params), loaded_(loaded), tape_(record_state_derivative_tape(params, loaded)) {}
  VecS<double, kNx> f(const VecS<double, kNx>& x, const VecS<double, kNu>& u) const override {
    return state_derivative<double>(params_, x, u, loaded_);
  }
  VecS<AD1, kNx> f(const VecS<AD1, kNx>& x, const VecS<AD1, kNu>& u) const override {
    return state_derivative<AD1>(params_, x, u, loaded_);
  }
  VecS<AD2, kNx> f(const VecS<AD2, kNx>& x, const VecS<AD2, kNu>& u) const override {
    return state_derivative<AD2>(params_, x, u, loaded_);
  }
  /// phi's tape, recorded from state_derivative<Trace> (the same template as f()).
  const Tape* tape() const override { return &tape_; }
  const RobotParams& params() const { return params_; }
  bool loaded() const { return loaded_; }

 private:
  RobotParams params_;
  bool loaded_;
  Tape tape_;
};

}  // namespace tb
