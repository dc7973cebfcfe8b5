// Second-order forward-mode AD scalar (problem/model/ad.hpp's AD2): value, gradient and the symmetric Hessian
// (lower triangle, packed) with respect to N seeded variables, propagated together through every
// operation by the chain rule:
//   (a b)''    = a b'' + b a'' + a' b'^T + b' a'^T,
//   (f(a))''   = f'(a) a'' + f''(a) a' a'^T    (f = sin, cos, sqrt, 1/x).
// One multiplication costs ~N(N+1) + 2N flops; Eigen's nested AutoDiffScalar<AutoDiffScalar> (the
// previous AD2) computes all N^2 second derivatives through expression templates and was ~2.7x slower on
// the robot's state derivative (bench/micro). A value built from a double is flagged constant, so
// products and sums with constants (the model's masses, lengths, g) skip the derivative work.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace tb {

template <int N>
struct HyperDual {
  static constexpr int kN = N;
  static constexpr int kH = N * (N + 1) / 2;  // lower triangle, row by row: (i, j<=i) at i(i+1)/2 + j
  double v;
  bool constant;  // g and h are zero: operations with a constant skip the derivative work
  double g[N];
  double h[kH];

  HyperDual() : HyperDual(0.0) {}
  HyperDual(double c) : v(c), constant(true) {  // NOLINT: implicit, as for double
    for (int i = 0; i < N; ++i) g[i] = 0;
    for (int k = 0; k < kH; ++k) h[k] = 0;
  }
  struct Uninitialized {};
  explicit HyperDual(Uninitialized) {}  // every member is written by the caller
  static HyperDual variable(double x, int i) {
    HyperDual r(x);
    r.g[i] = 1;
    r.constant = false;
    return r;
  }
  HyperDual scaled(double s) const {
    HyperDual r = *this;
    r.v *= s;
    if (!constant) {
      for (int i = 0; i < N; ++i) r.g[i] *= s;
      for (int k = 0; k < kH; ++k) r.h[k] *= s;
    }
    return r;
  }

  HyperDual& operator+=(const HyperDual& b) {
    v += b.v;
    if (b.constant) return *this;
    constant = false;
    for (int i = 0; i < N; ++i) g[i] += b.g[i];
    for (int k = 0; k < kH; ++k) h[k] += b.h[k];
    return *this;
  }
  HyperDual& operator-=(const HyperDual& b) {
    v -= b.v;
    if (b.constant) return *this;
    constant = false;
    for (int i = 0; i < N; ++i) g[i] -= b.g[i];
    for (int k = 0; k < kH; ++k) h[k] -= b.h[k];
    return *this;
  }
  HyperDual& operator*=(const HyperDual& b) { return *this = *this * b; }
  HyperDual& operator/=(const HyperDual& b) { return *this = *this / b; }

  friend HyperDual operator-(const HyperDual& a) {
    HyperDual r = a;
    r.v = -r.v;
    if (a.constant) return r;
    for (int i = 0; i < N; ++i) r.g[i] = -r.g[i];
    for (int k = 0; k < kH; ++k) r.h[k] = -r.h[k];
    return r;
  }
  friend HyperDual operator+(HyperDual a, const HyperDual& b) { return a += b; }
  friend HyperDual operator-(HyperDual a, const HyperDual& b) { return a -= b; }
  friend HyperDual operator*(const HyperDual& a, const HyperDual& b) {
    if (a.constant) return b.scaled(a.v);
    if (b.constant) return a.scaled(b.v);
    HyperDual r{Uninitialized{}};
    r.constant = false;
    r.v = a.v * b.v;
    for (int i = 0; i < N; ++i) r.g[i] = a.v * b.g[i] + b.v * a.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j, ++k) r.h[k] = a.v * b.h[k] + b.v * a.h[k] + a.g[i] * b.g[j] + a.g[j] * b.g[i];
    return r;
  }
  // f(a) from f(a.v), f'(a.v), f''(a.v)
  static HyperDual chain(const HyperDual& a, double f0, double f1, double f2) {
    if (a.constant) return HyperDual(f0);
    HyperDual r{Uninitialized{}};
    r.constant = false;
    r.v = f0;
    for (int i = 0; i < N; ++i) r.g[i] = f1 * a.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j, ++k) r.h[k] = f1 * a.h[k] + f2 * a.g[i] * a.g[j];
    return r;
  }
  friend HyperDual operator/(const HyperDual& a, const HyperDual& b) {
    const double ib = 1.0 / b.v;
    if (b.constant) return a.scaled(ib);
    return a * chain(b, ib, -ib * ib, 2 * ib * ib * ib);
  }
  friend HyperDual sin(const HyperDual& a) {
    const double s = std::sin(a.v), c = std::cos(a.v);
    return chain(a, s, c, -s);
  }
  friend HyperDual cos(const HyperDual& a) {
    const double s = std::sin(a.v), c = std::cos(a.v);
    return chain(a, c, -s, -c);
  }
  friend HyperDual sqrt(const HyperDual& a) {
    const double s = std::sqrt(a.v);
    return chain(a, s, 0.5 / s, -0.25 / (s * a.v));
  }
  friend bool operator<(const HyperDual& a, const HyperDual& b) { return a.v < b.v; }
  friend bool operator>(const HyperDual& a, const HyperDual& b) { return a.v > b.v; }
  friend bool operator<=(const HyperDual& a, const HyperDual& b) { return a.v <= b.v; }
  friend bool operator>=(const HyperDual& a, const HyperDual& b) { return a.v >= b.v; }
  friend bool operator==(const HyperDual& a, const HyperDual& b) { return a.v == b.v; }
  friend bool operator!=(const HyperDual& a, const HyperDual& b) { return a.v != b.v; }

  double hess(int i, int j) const { return i >= j ? h[i * (i + 1) / 2 + j] : h[j * (j + 1) / 2 + i]; }
};

}  // namespace tb

namespace Eigen {
template <int N>
struct NumTraits<tb::HyperDual<N>> : NumTraits<double> {
  using Real = tb::HyperDual<N>;
  using NonInteger = tb::HyperDual<N>;
  using Nested = tb::HyperDual<N>;
  using Literal = tb::HyperDual<N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1 + N + N * (N + 1) / 2,
    AddCost = ReadCost,
    MulCost = 3 * ReadCost
  };
};
}  // namespace Eigen
