// Every AD first and second derivative of the model (problem/model/model.hpp, through problem/model/ad.hpp's
// seed_ad1 / seed_ad2) against central finite differences, relative 1e-6, w.r.t. z = (x, u):
// state_derivative (eq. 5), balance_margins (eq. 10), zmp (eq. 13), ballistic t_f, x_land and
// residual (eqs. 2, 16), ee_position and ee_velocity (eq. 15); loaded and unloaded, two robots.
//
// First derivatives: AD1 Jacobian vs central differences of the double evaluation.
// Second derivatives: AD2 Hessian vs central differences of the AD1 gradient (itself checked above).
// Error of an entry: relative to itself, |ad - fd| / max(|ad|, 1e-6 * largest |ad| of its row), with
// Richardson differences at a step sweep (tests/derivative_check.hpp); exact zeros must have vanishing
// differences.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "problem/model/model.hpp"
#include "tests/derivative_check.hpp"
#include "tests/problem/test_model_fixtures.hpp"

namespace tb {
namespace test_model_derivatives {

// One model function z -> outputs, instantiated for the three scalar types.
struct Function {
  std::string name;
  std::function<std::vector<double>(const VecS<double, kNz>&)> f0;
  std::function<std::vector<AD1>(const VecS<AD1, kNz>&)> f1;
  std::function<std::vector<AD2>(const VecS<AD2, kNz>&)> f2;
};

template <class S, int N>
std::vector<S> as_vector(const Eigen::Matrix<S, N, 1>& v) {
  return std::vector<S>(v.data(), v.data() + N);
}

// Builds a Function from a generic lambda taking (x, u) of any scalar type.
template <class F>
Function make(std::string name, F fn) {
  auto split = [fn](const auto& z) {
    using S = typename std::decay_t<decltype(z)>::Scalar;
    const V6<S> x = z.template head<6>();
    const V3<S> u = z.template tail<3>();
    return fn(x, u);
  };
  return Function{std::move(name), split, split, split};
}

std::vector<Function> functions(const RobotParams& p) {
  std::vector<Function> fs;
  for (bool loaded : {false, true}) {
    const std::string tag = loaded ? " (loaded)" : " (unloaded)";
    fs.push_back(make("state_derivative" + tag, [p, loaded](const auto& x, const auto& u) {
      using S = typename std::decay_t<decltype(x)>::Scalar;
      return as_vector<S, 6>(state_derivative<S>(p, x, u, loaded));
    }));
    fs.push_back(make("balance_margins" + tag, [p, loaded](const auto& x, const auto& u) {
      using S = typename std::decay_t<decltype(x)>::Scalar;
      return as_vector<S, 2>(balance_margins<S>(p, x, u, loaded));
    }));
    fs.push_back(make("lambda, zmp" + tag, [p, loaded](const auto& x, const auto& u) {
      using S = typename std::decay_t<decltype(x)>::Scalar;
      const V2<S> lambda = ground_dynamics<S>(p, x, u, loaded).lambda;
      return std::vector<S>{lambda(0), lambda(1), zmp<S>(lambda)};
    }));
  }
  fs.push_back(make("ballistic t_f, x_land", [p](const auto& x, const auto&) {
    using S = typename std::decay_t<decltype(x)>::Scalar;
    const auto b = ballistic<S>(p, x);
    return std::vector<S>{b.t_f, b.x_land};
  }));
  fs.push_back(make("ballistic_residual", [p](const auto& x, const auto&) {
    using S = typename std::decay_t<decltype(x)>::Scalar;
    return std::vector<S>{ballistic_residual<S>(p, x, 12.5)};
  }));
  fs.push_back(make("ee_position", [p](const auto& x, const auto&) {
    using S = typename std::decay_t<decltype(x)>::Scalar;
    return as_vector<S, 2>(ee_position<S>(p, x.template head<3>().eval()));
  }));
  fs.push_back(make("ee_velocity", [p](const auto& x, const auto&) {
    using S = typename std::decay_t<decltype(x)>::Scalar;
    return as_vector<S, 2>(ee_velocity<S>(p, x));
  }));
  return fs;
}

// A state in the bounds (28) with the end effector well above the ground (the ballistic formulas).
Vec9 random_z(test::Rng& rng, const RobotParams& p) {
  for (;;) {
    Vec9 z;
    z << rng.state(), rng.input();
    if (ee_position<double>(p, z.head<3>().eval())(1) > 0.1) return z;
  }
}

TEST(ModelDerivatives, FirstAndSecondDerivativesEqualCentralDifferences) {
  double worst_grad = 0, worst_hess = 0;
  for (const RobotParams& p : test::test_robots()) {
    test::Rng rng(31);
    const auto fs = functions(p);
    for (int k = 0; k < 5; ++k) {
      const Vec9 z = random_z(rng, p);
      std::ostringstream at;
      at << p.name << " at z = (" << z.transpose() << ")";
      for (const Function& fn : fs) {
        const std::vector<double> v0 = fn.f0(z);
        const std::vector<AD1> v1 = fn.f1(seed_ad1(z));
        const std::vector<AD2> v2 = fn.f2(seed_ad2(z));
        const int m = static_cast<int>(v0.size());
        ASSERT_EQ(v1.size(), v0.size());
        ASSERT_EQ(v2.size(), v0.size());

        // Values agree across scalar types; AD2's gradient is AD1's.
        for (int i = 0; i < m; ++i) {
          const std::string what = fn.name + " output " + std::to_string(i) + ", " + at.str();
          EXPECT_NEAR(value_of(v1[i]), v0[i], 1e-13 * (1 + std::abs(v0[i]))) << what;
          EXPECT_NEAR(value_of(v2[i]), v0[i], 1e-13 * (1 + std::abs(v0[i]))) << what;
          const Vec9 g1 = gradient_of(v1[i]), g2 = gradient_of(v2[i]);
          EXPECT_LE((g2 - g1).cwiseAbs().maxCoeff(), 1e-13 * (1 + g1.cwiseAbs().maxCoeff())) << what;
          const Mat9 H = hessian_of(v2[i]);
          EXPECT_LE((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-12 * (1 + H.cwiseAbs().maxCoeff())) << what;
        }
        // Every entry relative to itself (tests/derivative_check.hpp): the AD1 Jacobian against
        // differences of the values, the AD2 Hessians (stacked, row i * 9 + j) against differences of the
        // AD1 gradients (checked first). An entry that is exactly zero must have vanishing differences.
        Eigen::MatrixXd J(m, kNz), H(m * kNz, kNz);
        for (int i = 0; i < m; ++i) {
          J.row(i) = gradient_of(v1[i]).transpose();
          H.middleRows(i * kNz, kNz) = hessian_of(v2[i]);
        }
        const derivative_check::Fn values = [&](const Eigen::VectorXd& y) {
          const std::vector<double> v = fn.f0(Vec9(y));
          return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), m));
        };
        const derivative_check::Fn gradients = [&](const Eigen::VectorXd& y) {
          const std::vector<AD1> g = fn.f1(seed_ad1(Vec9(y)));
          Eigen::VectorXd out(m * kNz);
          for (int i = 0; i < m; ++i) out.segment<kNz>(i * kNz) = gradient_of(g[i]);
          return out;
        };
        const derivative_check::Report rg =
            derivative_check::check_dense(values, z, J, [&](int r, int c) { return J(r, c) != 0.0; });
        const derivative_check::Report rh =
            derivative_check::check_dense(gradients, z, H, [&](int r, int c) { return H(r, c) != 0.0; });
        worst_grad = std::max(worst_grad, rg.worst);
        worst_hess = std::max(worst_hess, rh.worst);
        EXPECT_LT(rg.worst, 1e-6) << fn.name << " first derivatives, " << at.str() << ": " << rg.describe();
        EXPECT_EQ(rg.nonzero_outside, 0) << fn.name << " first derivatives, " << at.str() << ": " << rg.describe();
        EXPECT_LT(rh.worst, 1e-6) << fn.name << " second derivatives, " << at.str() << ": " << rh.describe();
        EXPECT_EQ(rh.nonzero_outside, 0) << fn.name << " second derivatives, " << at.str() << ": " << rh.describe();
      }
    }
  }
  std::cout << "largest relative AD-FD difference: first derivatives " << worst_grad << ", second "
            << worst_hess << std::endl;
  RecordProperty("max_rel_diff_gradient", test::sci(worst_grad));
  RecordProperty("max_rel_diff_hessian", test::sci(worst_hess));
}

// The derivatives are not all trivially zero: spot values that follow from the spec directly.
TEST(ModelDerivatives, KnownDerivatives) {
  const RobotParams p = paper_robot();
  test::Rng rng(37);
  const Vec9 z = random_z(rng, p);
  const auto pe = ee_position<AD1>(p, seed_ad1(z).head<3>().eval());
  // d p_e / d x_b = (1, 0); d p_e,z / d q1 = h1 cos q1 + h2 cos(q1 + q2).
  EXPECT_DOUBLE_EQ(pe(0).derivatives()(0), 1.0);
  EXPECT_DOUBLE_EQ(pe(1).derivatives()(0), 0.0);
  EXPECT_NEAR(pe(1).derivatives()(1), p.h1 * std::cos(z(1)) + p.h2 * std::cos(z(1) + z(2)), 1e-14);
  // The velocity's derivative w.r.t. the rates is J (eq. 15).
  const auto ve = ee_velocity<AD1>(p, seed_ad1(z).head<6>().eval());
  const M23<double> J = ee_jacobian<double>(p, z.head<3>().eval());
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ve(r).derivatives()(3 + c), J(r, c), 1e-14);
  // qdd_r is affine in u with slope M^{-1} E (eq. 5): d qdd_r / d u = M^{-1} diag(1/r_w, 1, 1), and
  // its Hessian w.r.t. u is zero.
  const auto gd = ground_dynamics<double>(p, z.head<6>().eval(), z.tail<3>().eval(), true);
  const Mat3 slope = gd.M.inverse() * Vec3(1 / p.r_w, 1, 1).asDiagonal();
  const auto xd = state_derivative<AD2>(p, seed_ad2(z).head<6>().eval(), seed_ad2(z).tail<3>().eval(), true);
  for (int r = 0; r < 3; ++r) {
    const Mat9 H = hessian_of(xd(3 + r));
    EXPECT_LT((H.bottomRightCorner<3, 3>().cwiseAbs().maxCoeff()), 1e-12);
    EXPECT_GT((H.topLeftCorner<6, 6>().cwiseAbs().maxCoeff()), 1e-2);  // nonlinear in the state
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(gradient_of(xd(3 + r))(6 + c), slope(r, c), 1e-12);
  }
}

}  // namespace test_model_derivatives
}  // namespace tb
