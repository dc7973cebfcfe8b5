#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "backends/nlp/kkt.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb::test_kkt {
namespace {

using testing::DenseNlp;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// min (x - 2)^2 with one variable; bounds and one row c(x) = x set per test.
std::unique_ptr<DenseNlp> parabola(double w_l, double w_u, double g_l, double g_u) {
  auto p = std::make_unique<DenseNlp>();
  p->label = "parabola";
  p->n = 1;
  p->m = 1;
  p->w_l = Vec::Constant(1, w_l);
  p->w_u = Vec::Constant(1, w_u);
  p->g_l = Vec::Constant(1, g_l);
  p->g_u = Vec::Constant(1, g_u);
  p->w0 = Vec::Zero(1);
  p->f = [](const Vec& x) { return std::pow(x(0) - 2, 2); };
  p->grad_f = [](const Vec& x) { return Vec::Constant(1, 2 * (x(0) - 2)); };
  p->c = [](const Vec& x) { return x; };
  p->jac_c = [](const Vec&) { return Mat::Ones(1, 1); };
  p->hess_lag = [](const Vec&, double s, const Vec&) { return Mat::Constant(1, 1, 2 * s); };
  return p;
}

Vec vec(std::initializer_list<double> v) {
  Vec x(static_cast<Eigen::Index>(v.size()));
  int i = 0;
  for (double d : v) x(i++) = d;
  return x;
}

// ---- Hock-Schittkowski 71 ----

TEST(Kkt, Hs71OptimumLeastSquaresMultipliersAreIpopts) {
  auto p = testing::hs071();
  const KktMeasure k = measure_kkt(*p, p->w_star);
  // Ipopt's hs071 example reports lambda = (-0.552294, 0.161469), z_L = (1.08787, 0, 0, 0); by hand, rows 2-4
  // of grad f + lambda_1 grad c_1 + lambda_2 grad c_2 = 0 give the same (x_1 sits on its lower bound).
  EXPECT_NEAR(k.lambda(0), -0.55229366, 1e-6);
  EXPECT_NEAR(k.lambda(1), 0.16146856, 1e-6);
  EXPECT_NEAR(k.z_l(0), 1.08787121, 1e-6);
  for (int i = 1; i < 4; ++i) EXPECT_EQ(k.z_l(i), 0.0);
  EXPECT_EQ(k.z_u.lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_LT(k.dual_inf, 1e-7);
  EXPECT_LT(k.primal_inf, 1e-7);  // w_star is given to 9-10 digits
  EXPECT_LT(k.complementarity, 1e-7);
  EXPECT_EQ(k.active_constraints, 2);
  EXPECT_EQ(k.active_bounds, 1);
  EXPECT_DOUBLE_EQ(k.s_d, 1.0);  // (0.55 + 0.16 + 1.09) / 6 < s_max
  EXPECT_TRUE(k.message.empty());
}

TEST(Kkt, Hs71GivenMultipliersEstimateBoundMultipliers) {
  auto p = testing::hs071();
  const Vec lambda = vec({-0.55229366, 0.16146856});
  const KktMeasure k = measure_kkt(*p, p->w_star, &lambda);
  EXPECT_EQ(k.lambda, lambda);
  EXPECT_NEAR(k.z_l(0), 1.08787121, 1e-6);
  EXPECT_LT(k.dual_inf, 1e-6);
  EXPECT_EQ(k.ls_rounds, 0);

  // a wrong multiplier shows up as dual infeasibility: stationarity is linear in lambda, so moving
  // lambda_2 by 0.01 moves the residual by 0.01 * grad c_2 = 0.02 x on the variables off their bounds
  const Vec off = vec({-0.55229366, 0.17146856});
  const KktMeasure k2 = measure_kkt(*p, p->w_star, &off);
  EXPECT_NEAR(k2.dual_inf, 0.02 * p->w_star(1), 1e-6);
}

TEST(Kkt, NonStationaryFeasiblePointHasTheLeastSquaresResidual) {
  auto p = testing::hs071();
  // feasible, off every bound, product constraint inactive: only the equality row carries a multiplier
  const double a = std::sqrt(40.0 - 1.5 * 1.5 - 2 * 3.5 * 3.5);
  const Vec x = vec({1.5, 3.5, 3.5, a});
  const KktMeasure k = measure_kkt(*p, x);
  EXPECT_LT(k.primal_inf, 1e-12);
  EXPECT_EQ(k.active_constraints, 1);
  EXPECT_EQ(k.active_bounds, 0);
  const Vec g = p->grad_f(x), c2 = 2 * x;
  const double l2 = -g.dot(c2) / c2.squaredNorm();
  const Vec r = g + l2 * c2;
  EXPECT_NEAR(k.lambda(1), l2, 1e-10);
  EXPECT_EQ(k.lambda(0), 0.0);
  EXPECT_NEAR(k.dual_inf_unscaled, r.lpNorm<Eigen::Infinity>(), 1e-10);
  EXPECT_GT(k.dual_inf, 1.0);
  EXPECT_DOUBLE_EQ(k.dual_inf, k.dual_inf_unscaled);  // |lambda_2| / 6 < s_max
}

TEST(Kkt, InfeasiblePointGivesTheViolation) {
  auto p = testing::hs071();
  const KktMeasure k = measure_kkt(*p, vec({1, 5, 5, 1}));  // prod = 25 (active), sum of squares = 52
  EXPECT_DOUBLE_EQ(k.primal_inf, 12.0);
  EXPECT_EQ(k.bound_violation, 0.0);
}

TEST(Kkt, BoundViolatedByATenthGivesATenth) {
  auto p = testing::hs035();
  const KktMeasure k = measure_kkt(*p, vec({-0.1, 0.5, 0.5}));  // row: 1.4 <= 3
  EXPECT_NEAR(k.primal_inf, 0.1, 1e-15);
  EXPECT_NEAR(k.bound_violation, 0.1, 1e-15);
}

TEST(Kkt, Hs35OptimumUpperSideMultiplierIsPositive) {
  auto p = testing::hs035();
  const KktMeasure k = measure_kkt(*p, p->w_star);
  EXPECT_NEAR(k.lambda(0), 2.0 / 9.0, 1e-12);
  EXPECT_LT(k.dual_inf, 1e-12);
  EXPECT_EQ(k.active_bounds, 0);
}

TEST(Kkt, DependentActiveConstraintsShareTheirMultiplier) {
  // HS71 with the equality row repeated and the bound x_1 >= 1 repeated as a row: the active columns are
  // linearly dependent, the multipliers are not unique, stationarity still holds
  auto p = testing::hs071();
  const auto c = p->c;
  const auto jac = p->jac_c;
  p->m = 4;
  p->g_l = vec({25, 40, 40, 1});
  p->g_u = vec({kInf, 40, 40, kInf});
  p->c = [c](const Vec& x) {
    const Vec v = c(x);
    return vec({v(0), v(1), v(1), x(0)});
  };
  p->jac_c = [jac](const Vec& x) {
    const Mat J = jac(x);
    Mat K(4, 4);
    K << J.row(0), J.row(1), J.row(1), 1, 0, 0, 0;
    return K;
  };
  const KktMeasure k = measure_kkt(*p, p->w_star);
  EXPECT_LT(k.dual_inf, 1e-7);
  EXPECT_NEAR(k.lambda(0), -0.55229366, 1e-6);
  EXPECT_NEAR(k.lambda(1) + k.lambda(2), 0.16146856, 1e-6);
  EXPECT_NEAR(k.lambda(1), k.lambda(2), 1e-6);  // the regularized solution splits evenly
  EXPECT_NEAR(k.z_l(0) - k.lambda(3), 1.08787121, 1e-6);
  EXPECT_LE(k.lambda(3), 0.0);  // a lower side
}

// ---- signs ----

TEST(Kkt, ActiveLowerBoundWithWrongSignCarriesNoMultiplier) {
  auto p = parabola(0, kInf, -kInf, kInf);  // min (x-2)^2, x >= 0, at x = 0 the gradient is -4
  const KktMeasure k = measure_kkt(*p, Vec::Zero(1));
  EXPECT_EQ(k.active_bounds, 1);
  EXPECT_EQ(k.z_l(0), 0.0);
  EXPECT_DOUBLE_EQ(k.dual_inf, 4.0);
  // at x = 3 with upper bound 3 the gradient is +2: z_u would need to be -2
  auto q = parabola(-kInf, 3, -kInf, kInf);
  const KktMeasure k2 = measure_kkt(*q, Vec::Constant(1, 3.0));
  EXPECT_EQ(k2.z_u(0), 0.0);
  EXPECT_DOUBLE_EQ(k2.dual_inf, 2.0);
  // with the right sign the same bound absorbs the gradient
  auto r = parabola(-kInf, 1, -kInf, kInf);
  const KktMeasure k3 = measure_kkt(*r, Vec::Constant(1, 1.0));
  EXPECT_DOUBLE_EQ(k3.z_u(0), 2.0);
  EXPECT_LT(k3.dual_inf, 1e-12);
}

TEST(Kkt, InequalitySidesSelectTheMultiplierSign) {
  // c(x) = x >= 1 at x = 1: stationarity needs lambda = +2, the lower side allows only lambda <= 0
  auto p = parabola(-kInf, kInf, 1, kInf);
  const KktMeasure k = measure_kkt(*p, Vec::Constant(1, 1.0));
  EXPECT_EQ(k.lambda(0), 0.0);
  EXPECT_DOUBLE_EQ(k.dual_inf, 2.0);
  // c(x) = x <= 1 at x = 1: lambda = +2 on the upper side
  auto q = parabola(-kInf, kInf, -kInf, 1);
  const KktMeasure k2 = measure_kkt(*q, Vec::Constant(1, 1.0));
  EXPECT_NEAR(k2.lambda(0), 2.0, 1e-12);
  EXPECT_LT(k2.dual_inf, 1e-12);
  // c(x) = x >= 3 at x = 3: lambda = -2 on the lower side
  auto r = parabola(-kInf, kInf, 3, kInf);
  const KktMeasure k3 = measure_kkt(*r, Vec::Constant(1, 3.0));
  EXPECT_NEAR(k3.lambda(0), -2.0, 1e-12);
  EXPECT_LT(k3.dual_inf, 1e-12);
  // slack beyond active_tol: not active
  const KktMeasure k4 = measure_kkt(*r, Vec::Constant(1, 3.01));
  EXPECT_EQ(k4.active_constraints, 0);
  EXPECT_NEAR(k4.dual_inf, 2.02, 1e-12);
}

TEST(Kkt, SignedLeastSquaresDoesNotCycleWhenFreedColumnsBlockEachOther) {
  // min g.x with four rows a_j.x <= 0, all active at x = 0 (upper sides: lambda_j >= 0). The unconstrained
  // least-squares multipliers have wrong signs on three rows; freeing all three together makes one of them
  // negative again at once (a zero step), so freeing them together forever cycled to the round limit and left
  // lambda = (0.833, 0, 0, 0) with a residual of 0.833. The sign-constrained optimum (enumerated over the
  // 16 free sets) has a residual of 0.5 (infinity norm), e.g. lambda = (7/6, 1/3, 0, 0).
  const Mat A = (Mat(4, 3) << -1, -2, -1, 2, 1, 2, -2, 1, -1, 0, -2, 0).finished();  // rows a_j
  const Vec g = vec({0, 2, 1});
  auto p = std::make_unique<DenseNlp>();
  p->label = "cycling";
  p->n = 3;
  p->m = 4;
  p->w_l = Vec::Constant(3, -kInf);
  p->w_u = Vec::Constant(3, kInf);
  p->g_l = Vec::Constant(4, -kInf);
  p->g_u = Vec::Zero(4);
  p->w0 = Vec::Zero(3);
  p->f = [g](const Vec& x) { return g.dot(x); };
  p->grad_f = [g](const Vec&) { return g; };
  p->c = [A](const Vec& x) { return Vec(A * x); };
  p->jac_c = [A](const Vec&) { return A; };
  p->hess_lag = [](const Vec&, double, const Vec&) { return Mat::Zero(3, 3); };
  const KktMeasure k = measure_kkt(*p, Vec::Zero(3));
  EXPECT_EQ(k.active_constraints, 4);
  EXPECT_LT(k.ls_rounds, KktOptions{}.max_ls_rounds);
  EXPECT_NEAR(k.dual_inf, 0.5, 1e-9);
  EXPECT_GE(k.lambda.minCoeff(), 0.0);
  EXPECT_NEAR((g + A.transpose() * k.lambda).lpNorm<Eigen::Infinity>(), 0.5, 1e-9);
}

TEST(Kkt, ActiveToleranceIsRelativeToTheBound) {
  auto p = parabola(1000, kInf, -kInf, kInf);  // x >= 1000, gradient 2 (x - 2) > 0 there
  KktOptions o;
  o.active_tol = 1e-6;
  EXPECT_EQ(measure_kkt(*p, Vec::Constant(1, 1000.0005), nullptr, o).active_bounds, 1);  // 5e-4 < 1e-6 * 1000
  EXPECT_EQ(measure_kkt(*p, Vec::Constant(1, 1000.002), nullptr, o).active_bounds, 0);
}

TEST(Kkt, FixedVariablesAreAlwaysActiveAndLeaveTheScaling) {
  auto p = std::make_unique<DenseNlp>();
  p->label = "fixed";
  p->n = 2;
  p->m = 0;
  p->w_l = vec({1, -kInf});
  p->w_u = vec({1, kInf});
  p->g_l = p->g_u = Vec(0);
  p->w0 = vec({1, 0});
  p->f = [](const Vec& x) { return 500 * x(0) + x(1) * x(1); };
  p->grad_f = [](const Vec& x) { return vec({500, 2 * x(1)}); };
  p->c = [](const Vec&) { return Vec(0); };
  p->jac_c = [](const Vec&) { return Mat(0, 2); };
  p->hess_lag = [](const Vec&, double s, const Vec&) { return Mat(s * vec({0, 2}).asDiagonal()); };
  // even off its value (infeasible) the fixed variable carries the multiplier of its row
  const KktMeasure k = measure_kkt(*p, vec({1.5, 0.25}));
  EXPECT_EQ(k.active_bounds, 1);
  EXPECT_NEAR(k.z_l(0), 500, 1e-9);
  EXPECT_DOUBLE_EQ(k.primal_inf, 0.5);
  EXPECT_DOUBLE_EQ(k.dual_inf, 0.5);  // only the free variable's row; z of the fixed one not in s_d
  EXPECT_DOUBLE_EQ(k.s_d, 1.0);
}

TEST(Kkt, LargeMultipliersRelaxTheTestAsIpoptsScaling) {
  auto p = parabola(-kInf, kInf, -kInf, 1);  // c = x <= 1 with f = (x - 2)^2 scaled below
  p->f = [](const Vec& x) { return 1e4 * std::pow(x(0) - 2, 2); };
  p->grad_f = [](const Vec& x) { return Vec::Constant(1, 2e4 * (x(0) - 2)); };
  const Vec lambda = Vec::Constant(1, 2e4 + 10);  // residual 10, sum of multipliers / (m + n) = 1e4 + 5
  const KktMeasure k = measure_kkt(*p, Vec::Constant(1, 1.0), &lambda);
  EXPECT_DOUBLE_EQ(k.dual_inf_unscaled, 10.0);
  EXPECT_DOUBLE_EQ(k.s_d, (2e4 + 10) / 2 / 100);
  EXPECT_DOUBLE_EQ(k.dual_inf, 10.0 / k.s_d);
}

TEST(Kkt, ComplementarityOfGivenMultipliers) {
  auto p = testing::hs035();
  const Vec x = vec({0.5, 0.5, 0.5});  // row 2 <= 3: slack 1
  const Vec lambda = Vec::Constant(1, 0.25);
  EXPECT_DOUBLE_EQ(measure_kkt(*p, x, &lambda).complementarity, 0.25);
}

// ---- bad input and bad values ----

TEST(Kkt, WrongSizesThrowNamingTheNlp) {
  auto p = testing::hs071();
  EXPECT_THROW(measure_kkt(*p, Vec::Zero(3)), std::invalid_argument);
  const Vec l = Vec::Zero(5);
  try {
    measure_kkt(*p, p->w_star, &l);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hs071"), std::string::npos);
  }
}

TEST(Kkt, ThrowingOrNonFiniteNlpGivesInfiniteMeasures) {
  auto p = testing::hs071();
  p->grad_f = [](const Vec&) -> Vec { throw std::runtime_error("boom"); };
  const KktMeasure k = measure_kkt(*p, p->w_star);
  EXPECT_LT(k.primal_inf, 1e-7);  // the constraints were fine
  EXPECT_EQ(k.dual_inf, kInf);
  EXPECT_NE(k.message.find("boom"), std::string::npos);

  auto q = testing::hs071();
  q->c = [](const Vec&) { return Vec::Constant(2, std::nan("")); };
  const KktMeasure k2 = measure_kkt(*q, q->w_star);
  EXPECT_EQ(k2.primal_inf, kInf);
  EXPECT_EQ(k2.dual_inf, kInf);
  EXPECT_FALSE(k2.message.empty());

  const KktMeasure k3 = measure_kkt(*testing::hs071(), Vec::Constant(4, std::nan("")));
  EXPECT_EQ(k3.primal_inf, kInf);
}

// ---- paper scale: a synthetic multiple-shooting-like NLP with a constructed KKT point ----

// N intervals of 6 states and 3 inputs (n = 9N + 6 = 816 for N = 90), linear defects
// x_{i+1} - A_i x_i - B_i u_i = 0 and 5 linear path rows per interval (m = 11 N = 990), x_0 fixed by equal
// bounds, many active bounds and rows, a linear objective chosen so that w is a KKT point with known multipliers.
class SyntheticOcp final : public Nlp {
 public:
  explicit SyntheticOcp(int N, unsigned seed) : N_(N), n_(9 * N + 6), m_(11 * N) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(-1, 1);
    w_ = Vec(n_);
    for (int i = 0; i < n_; ++i) w_(i) = 3 * U(rng);
    std::vector<Eigen::Triplet<double>> t;
    for (int i = 0; i < N_; ++i) {
      const int r0 = 11 * i, xi = 9 * i, ui = 9 * i + 6, xn = 9 * (i + 1);
      for (int a = 0; a < 6; ++a) {
        t.emplace_back(r0 + a, xn + a, 1.0);
        for (int b = 0; b < 6; ++b) t.emplace_back(r0 + a, xi + b, -(a == b ? 1.0 : 0.0) - 0.1 * U(rng));
        for (int b = 0; b < 3; ++b) t.emplace_back(r0 + a, ui + b, -0.05 * U(rng));
      }
      for (int a = 6; a < 11; ++a)
        for (int b = 0; b < 9; ++b) t.emplace_back(r0 + a, xi + b, U(rng));
    }
    J_ = Eigen::SparseMatrix<double, Eigen::RowMajor>(m_, n_);
    J_.setFromTriplets(t.begin(), t.end());
    for (int k = 0; k < J_.outerSize(); ++k)
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(J_, k); it; ++it)
        sp_.rows.push_back(static_cast<int>(it.row())), sp_.cols.push_back(static_cast<int>(it.col())),
            vals_.push_back(it.value());
    const Vec c = J_ * w_;

    // constraint bounds and multipliers (Ipopt's signs)
    lambda_ = Vec::Zero(m_), g_l_ = Vec(m_), g_u_ = Vec(m_);
    // few enough active columns (675 rows + 111 bounds < 816) that the multipliers are unique
    for (int j = 0; j < m_; ++j) {
      const int kind = j % 11;
      const bool even = (j / 11) % 2 == 0;
      const double mag = 0.1 + std::abs(U(rng));
      g_l_(j) = c(j) - 1, g_u_(j) = c(j) + 2;  // inactive unless set below
      if (kind < 6) {
        g_l_(j) = g_u_(j) = c(j);
        lambda_(j) = U(rng) * 5;
      } else if (kind == 6 && even) {  // active upper side, positive multiplier
        g_l_(j) = -kInf, g_u_(j) = c(j), lambda_(j) = mag;
      } else if (kind == 7 && even) {  // active lower side, negative multiplier
        g_l_(j) = c(j), g_u_(j) = c(j) + 5, lambda_(j) = -mag;
      } else if (kind == 8 && !even) {  // weakly active: on its bound with a zero multiplier
        g_l_(j) = -kInf, g_u_(j) = c(j);
      }
    }
    w_l_ = w_ - Vec::Constant(n_, 1.0), w_u_ = w_ + Vec::Constant(n_, 1.0);
    z_l_ = Vec::Zero(n_), z_u_ = Vec::Zero(n_);
    for (int i = 0; i < 6; ++i) w_l_(i) = w_u_(i) = w_(i), z_l_(i) = U(rng) > 0 ? 3 : 0, z_u_(i) = 3 - z_l_(i);
    for (int i = 6; i < n_; ++i) {
      const int r = i % 9, knot = i / 9;
      if (r == 6 && knot % 2 == 0) w_l_(i) = w_(i), z_l_(i) = 0.2 + std::abs(U(rng));       // u_0 on its lower bound
      else if (r == 7 && knot % 2 == 1) w_u_(i) = w_(i), z_u_(i) = 0.2 + std::abs(U(rng));  // u_1 on its upper bound
      else if (r == 2 && knot % 6 == 0) w_l_(i) = w_(i);                                    // weakly active
      else if (r == 4) w_u_(i) = kInf;
    }
    grad_ = -(J_.transpose() * lambda_ - z_l_ + z_u_);
  }

  std::string name() const override { return "synthetic_ocp"; }
  int num_variables() const override { return n_; }
  int num_constraints() const override { return m_; }
  void bounds(VecRef wl, VecRef wu, VecRef gl, VecRef gu) const override { wl = w_l_, wu = w_u_, gl = g_l_, gu = g_u_; }
  void initial_point(VecRef w0) const override { w0 = w_; }
  const Sparsity& jacobian_sparsity() const override { return sp_; }
  const Sparsity& hessian_sparsity() const override { return hs_; }
  bool has_exact_hessian() const override { return true; }
  double objective(CVecRef w) override { return grad_.dot(w); }
  void gradient(CVecRef, VecRef g) override { g = grad_; }
  void constraints(CVecRef w, VecRef c) override { c = J_ * w; }
  void jacobian_values(CVecRef, VecRef v) override {
    for (size_t k = 0; k < vals_.size(); ++k) v(static_cast<Eigen::Index>(k)) = vals_[k];
  }
  void hessian_values(CVecRef, double, CVecRef, VecRef) override {}

  const Vec& point() const { return w_; }
  const Vec& lambda() const { return lambda_; }
  const Vec& z_l() const { return z_l_; }
  const Vec& z_u() const { return z_u_; }
  void shift_gradient(int i, double d) { grad_(i) += d; }

 private:
  int N_, n_, m_;
  Vec w_, w_l_, w_u_, g_l_, g_u_, lambda_, z_l_, z_u_, grad_;
  Eigen::SparseMatrix<double, Eigen::RowMajor> J_;
  Sparsity sp_, hs_;
  std::vector<double> vals_;
};

TEST(Kkt, PaperScaleSyntheticKktPointIsRecovered) {
  SyntheticOcp nlp(90, 7);
  ASSERT_EQ(nlp.num_variables(), 816);
  ASSERT_EQ(nlp.num_constraints(), 990);
  const KktMeasure k = measure_kkt(nlp, nlp.point());
  EXPECT_EQ(k.primal_inf, 0.0);
  EXPECT_LT(k.dual_inf, 1e-9);
  EXPECT_LT(k.complementarity, 1e-12);
  EXPECT_EQ(k.active_constraints, 540 + 3 * 45);
  EXPECT_EQ(k.active_bounds, 6 + 45 + 45 + 15);
  EXPECT_LT((k.lambda - nlp.lambda()).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_LT((k.z_l - nlp.z_l()).tail(810).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_LT((k.z_u - nlp.z_u()).tail(810).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_GE(k.z_l.minCoeff(), 0.0);
  EXPECT_GE(k.z_u.minCoeff(), 0.0);

  // the known multipliers, given, verify too
  const Vec l = nlp.lambda();
  const KktMeasure kg = measure_kkt(nlp, nlp.point(), &l);
  EXPECT_LT(kg.dual_inf, 1e-9);
  EXPECT_LT((kg.z_l - nlp.z_l()).tail(810).lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(Kkt, PaperScaleNonStationaryPointIsSeen) {
  SyntheticOcp nlp(90, 11);
  // push the gradient of an input with no active bound (u_2 of interval 40): no multiplier can absorb
  // all of it, so the residual stays of the order of the push
  nlp.shift_gradient(9 * 40 + 8, 1.0);
  const KktMeasure k = measure_kkt(nlp, nlp.point());
  EXPECT_GT(k.dual_inf, 1e-3);
  EXPECT_LT(k.dual_inf, 1.0 + 1e-9);  // at most the push itself (lambda, z of the KKT point remain available)
  EXPECT_GE(k.ls_rounds, 1);
}

}  // namespace
}  // namespace tb::test_kkt
