// Automatic differentiation types shared by the model, the integrators and the transcription.
//
// Forward mode with fixed-size derivative vectors (Eigen's AutoDiff module):
//   AD1: first derivatives with respect to the 9 stage variables (x, u) = (x_b, q1, q2, xd_b, q1d, q2d, u_w, u1, u2);
//   AD2: second-order forward mode (problem/model/hyperdual.hpp), so one evaluation yields value, gradient and
//        Hessian.
// The model is written once as templates on the scalar (problem/model/model.hpp) and instantiated with
// double, AD1 and AD2: values and exact derivatives come from the same code.
#pragma once

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "problem/model/hyperdual.hpp"

namespace tb {

inline constexpr int kNx = 6;  // state x = (q_r, qd_r)
inline constexpr int kNu = 3;  // input u = (u_w, u1, u2)
inline constexpr int kNz = kNx + kNu;

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Mat69 = Eigen::Matrix<double, 6, 9>;

using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNz, 1>>;
using AD2 = HyperDual<kNz>;

template <class S, int R>
using VecS = Eigen::Matrix<S, R, 1>;

/// Seeds z = (x, u) as AD1 independent variables.
inline VecS<AD1, kNz> seed_ad1(const Vec9& z) {
  VecS<AD1, kNz> out;
  for (int i = 0; i < kNz; ++i) out(i) = AD1(z(i), kNz, i);
  return out;
}

/// Seeds z = (x, u) as AD2 independent variables.
inline VecS<AD2, kNz> seed_ad2(const Vec9& z) {
  VecS<AD2, kNz> out;
  for (int i = 0; i < kNz; ++i) out(i) = AD2::variable(z(i), i);
  return out;
}

/// Value of an AD2 scalar.
inline double value_of(const AD2& s) { return s.v; }
inline double value_of(const AD1& s) { return s.value(); }
inline double value_of(double s) { return s; }

/// Gradient of an AD2 scalar with respect to the seeded variables.
inline Vec9 gradient_of(const AD2& s) { return Eigen::Map<const Vec9>(s.g); }
inline Vec9 gradient_of(const AD1& s) { return s.derivatives(); }

/// Hessian of an AD2 scalar with respect to the seeded variables.
inline Mat9 hessian_of(const AD2& s) {
  Mat9 h;
  for (int i = 0; i < kNz; ++i)
    for (int j = 0; j <= i; ++j) h(i, j) = h(j, i) = s.hess(i, j);
  return h;
}

}  // namespace tb
