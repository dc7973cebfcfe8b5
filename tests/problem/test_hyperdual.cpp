// The second-order forward-mode scalar (problem/model/hyperdual.hpp) against central differences and against
// Eigen's nested AutoDiffScalar (an independent implementation), on a function that uses every
// operation, with and without constant operands.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "problem/model/hyperdual.hpp"
#include "tests/derivative_check.hpp"

namespace tb::test_hyperdual {
namespace {

constexpr int N = 3;
using HD = HyperDual<N>;
using V = Eigen::Matrix<double, N, 1>;
using M = Eigen::Matrix<double, N, N>;
using Inner = Eigen::AutoDiffScalar<V>;
using Nested = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, N, 1>>;

// Every operation of HyperDual: sums and products of variables and constants, unary minus, division
// both ways, sin, cos, sqrt, compound assignment.
template <class S>
S f(const S& x, const S& y, const S& z) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S two(2.0), c(0.7);
  S r = sin(x) * y / z + sqrt(x * y) - c * cos(z) + two / x - y * (y - S(1.5));
  r += S(3.0);
  r -= z * z * c;
  r *= S(1.25);
  r /= (S(2.0) + x);
  return -r + c / two + (x - x) * S(4.0);
}

double f_double(const V& w) { return f<double>(w(0), w(1), w(2)); }

HD f_hd(const V& w) { return f<HD>(HD::variable(w(0), 0), HD::variable(w(1), 1), HD::variable(w(2), 2)); }

V grad_hd(const V& w) {
  const HD r = f_hd(w);
  return Eigen::Map<const V>(r.g);
}

M hess_hd(const V& w) {
  const HD r = f_hd(w);
  M h;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) h(i, j) = r.hess(i, j);
  return h;
}

TEST(HyperDual, ValueGradientAndHessianMatchCentralDifferences) {
  for (const V& w : {V(0.8, 1.3, 2.1), V(2.5, 0.4, -1.7), V(0.3, 3.0, 0.9)}) {
    SCOPED_TRACE(w.transpose());
    EXPECT_NEAR(f_hd(w).v, f_double(w), 1e-15 * std::max(1.0, std::abs(f_double(w))));
    // Entry by entry, relatively (tests/derivative_check.hpp): the gradient against differences of the
    // double function, the Hessian against differences of the HyperDual gradient.
    const Eigen::VectorXd wx = w;
    const Eigen::MatrixXd g = grad_hd(w).transpose();
    const derivative_check::Report rg = derivative_check::check_dense(
        [](const Eigen::VectorXd& v) { return Eigen::VectorXd::Constant(1, f_double(V(v))); }, wx, g,
        [](int, int) { return true; });
    EXPECT_LT(rg.worst, 1e-8) << rg.describe();
    const M H = hess_hd(w);
    const derivative_check::Report rh = derivative_check::check_dense(
        [](const Eigen::VectorXd& v) { return Eigen::VectorXd(grad_hd(V(v))); }, wx, Eigen::MatrixXd(H),
        [](int, int) { return true; });
    EXPECT_LT(rh.worst, 1e-8) << rh.describe();
    EXPECT_GT(H.cwiseAbs().minCoeff(), 1e-3);  // every pair is coupled: no entry is trivially right
  }
}

TEST(HyperDual, AgreesWithNestedAutoDiffToRoundoff) {
  const V w(1.1, 0.6, 1.9);
  Eigen::Matrix<Nested, N, 1> s;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<Inner, N, 1> d;
    for (int j = 0; j < N; ++j) d(j) = Inner(i == j ? 1.0 : 0.0, V::Zero());
    s(i) = Nested(Inner(w(i), N, i), d);
  }
  const Nested r = f<Nested>(s(0), s(1), s(2));
  const HD q = f_hd(w);
  EXPECT_NEAR(q.v, r.value().value(), 1e-14);
  for (int i = 0; i < N; ++i) {
    EXPECT_NEAR(q.g[i], r.value().derivatives()(i), 1e-13);
    for (int j = 0; j < N; ++j) EXPECT_NEAR(q.hess(i, j), r.derivatives()(i).derivatives()(j), 1e-12);
  }
}

TEST(HyperDual, ConstantsStayConstantAndVariablesDoNot) {
  const HD c(2.0), x = HD::variable(0.5, 1);
  EXPECT_TRUE(c.constant);
  EXPECT_TRUE((c * c + sin(c) / c - c).constant);
  EXPECT_FALSE(x.constant);
  const HD p = c * x, q = x / c, r = c / x, s = c - x;
  for (const HD* v : {&p, &q, &r, &s}) EXPECT_FALSE(v->constant);
  EXPECT_DOUBLE_EQ(p.g[1], 2.0);
  EXPECT_DOUBLE_EQ(q.g[1], 0.5);
  EXPECT_DOUBLE_EQ(r.g[1], -2.0 / 0.25);
  EXPECT_DOUBLE_EQ(r.hess(1, 1), 4.0 / 0.125);  // d2/dx2 (2/x) = 4/x^3
  EXPECT_DOUBLE_EQ(s.g[1], -1.0);
  EXPECT_DOUBLE_EQ(p.g[0] + p.g[2] + p.hess(0, 0) + p.hess(2, 1), 0.0);
  // a NaN value propagates (the integrators test their outputs for finiteness)
  EXPECT_TRUE(std::isnan(sqrt(HD::variable(-1.0, 0)).v));
}

}  // namespace
}  // namespace tb::test_hyperdual
