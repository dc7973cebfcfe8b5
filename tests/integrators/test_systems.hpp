// Dynamics used by the integrator tests besides the robot: a linear system whose exact flow is known,
// and dynamics that make an integration fail.
#pragma once

#include <cmath>
#include <limits>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

#include "integrators/dynamics.hpp"

namespace tb::test {

/// x_dot = A x + B u: three damped oscillators (angular frequencies 2, 3, 5 rad/s), each driven by one input.
/// Under zero-order hold the exact flow is [x+; u] = exp(delta [A B; 0 0]) [x; u].
class LinearDynamics final : public ContinuousDynamics {
 public:
  LinearDynamics() {
    A_.setZero();
    B_.setZero();
    const double omega[3] = {2.0, 3.0, 5.0};
    const double zeta[3] = {0.1, 0.05, 0.2};
    for (int k = 0; k < 3; ++k) {
      A_(k, 3 + k) = 1.0;
      A_(3 + k, k) = -omega[k] * omega[k];
      A_(3 + k, 3 + k) = -2.0 * zeta[k] * omega[k];
      B_(3 + k, k) = 1.0;
    }
    A_(3, 1) = 0.5;  // couple the oscillators so dPhi/dx is not block diagonal
    A_(4, 2) = -0.3;
  }
  VecS<double, kNx> f(const VecS<double, kNx>& x, const VecS<double, kNu>& u) const override { return eval(x, u); }
  VecS<AD1, kNx> f(const VecS<AD1, kNx>& x, const VecS<AD1, kNu>& u) const override { return eval(x, u); }
  VecS<AD2, kNx> f(const VecS<AD2, kNx>& x, const VecS<AD2, kNu>& u) const override { return eval(x, u); }

  /// Exact x+ and [dPhi/dx, dPhi/du] over delta.
  void exact(const Vec6& x, const Vec3& u, double delta, Vec6& x_next, Mat69& jac) const {
    Mat9 M = Mat9::Zero();
    M.topLeftCorner<kNx, kNx>() = A_;
    M.topRightCorner<kNx, kNu>() = B_;
    const Mat9 E = (delta * M).exp();
    jac = E.topRows<kNx>();
    Vec9 z;
    z << x, u;
    x_next = jac * z;
  }

 private:
  template <class S>
  VecS<S, kNx> eval(const VecS<S, kNx>& x, const VecS<S, kNu>& u) const {
    VecS<S, kNx> xd;
    for (int i = 0; i < kNx; ++i) {
      S acc(0.0);
      for (int j = 0; j < kNx; ++j)
        if (A_(i, j) != 0.0) acc += S(A_(i, j)) * x(j);
      for (int j = 0; j < kNu; ++j)
        if (B_(i, j) != 0.0) acc += S(B_(i, j)) * u(j);
      xd(i) = acc;
    }
    return xd;
  }
  Mat6 A_;
  Eigen::Matrix<double, 6, 3> B_;
};

/// Returns NaN everywhere (a model evaluated outside its domain).
class NanDynamics final : public ContinuousDynamics {
 public:
  VecS<double, kNx> f(const VecS<double, kNx>&, const VecS<double, kNu>&) const override { return nan<double>(); }
  VecS<AD1, kNx> f(const VecS<AD1, kNx>&, const VecS<AD1, kNu>&) const override { return nan<AD1>(); }
  VecS<AD2, kNx> f(const VecS<AD2, kNx>&, const VecS<AD2, kNu>&) const override { return nan<AD2>(); }

 private:
  template <class S>
  static VecS<S, kNx> nan() {
    VecS<S, kNx> v;
    for (int i = 0; i < kNx; ++i) v(i) = S(std::numeric_limits<double>::quiet_NaN());
    return v;
  }
};

/// x0_dot = x0^2 (other states at rest): from x0 = 1 the solution 1 / (1 - t) blows up at t = 1.
class BlowUpDynamics final : public ContinuousDynamics {
 public:
  VecS<double, kNx> f(const VecS<double, kNx>& x, const VecS<double, kNu>&) const override { return eval(x); }
  VecS<AD1, kNx> f(const VecS<AD1, kNx>& x, const VecS<AD1, kNu>&) const override { return eval(x); }
  VecS<AD2, kNx> f(const VecS<AD2, kNx>& x, const VecS<AD2, kNu>&) const override { return eval(x); }

 private:
  template <class S>
  static VecS<S, kNx> eval(const VecS<S, kNx>& x) {
    VecS<S, kNx> xd;
    for (int i = 0; i < kNx; ++i) xd(i) = S(0.0);
    xd(0) = x(0) * x(0);
    return xd;
  }
};

/// Throws from the double evaluation (a model that rejects its input).
class ThrowingDynamics final : public ContinuousDynamics {
 public:
  VecS<double, kNx> f(const VecS<double, kNx>&, const VecS<double, kNu>&) const override {
    throw std::domain_error("model rejected the state");
  }
  VecS<AD1, kNx> f(const VecS<AD1, kNx>&, const VecS<AD1, kNu>&) const override {
    throw std::domain_error("model rejected the state");
  }
  VecS<AD2, kNx> f(const VecS<AD2, kNx>&, const VecS<AD2, kNu>&) const override {
    throw std::domain_error("model rejected the state");
  }
};

/// A generic robot state inside the bounds (28) and an input within them, not at rest.
inline Vec6 robot_state() {
  Vec6 x;
  x << 9.3647, 1.1, 0.9, 0.4, -1.5, 2.5;
  return x;
}
inline Vec3 robot_input() { return Vec3(2.0, 12.0, -8.0); }

/// Largest absolute entry of a - b over the largest absolute entry of b (b != 0).
template <class A, class B>
double rel_err(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

}  // namespace tb::test
