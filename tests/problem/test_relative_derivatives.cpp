// The relative derivative checker (tests/derivative_check.hpp) and its use on the paper-scale NLP: (26) of
// paper-a2 (816 variables, RK4) at two random points, every Jacobian entry judged relative to itself, so
// that an error of 0.05 % in a single entry, even an O(1e-3) control column of a defect, fails by orders of
// magnitude; on a coarse grid also every Lagrangian-Hessian entry and every structural zero. The checker is
// shown to see such an error (an entry x 1.0005) where an absolute rule |A - D| / (1 + |A|) does not.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"
#include "tests/derivative_check.hpp"
#include "tests/problem/nlp_points.hpp"

namespace tb {
namespace test_relative_derivatives {

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace dc = derivative_check;

// f(w) = (1e2 w0 w1, 1e-3 sin(w2) + w0^3, exp(w1) w2): entries from 1e-3 to 1e2 in one row.
VectorXd toy(const VectorXd& w) {
  return VectorXd{{1e2 * w(0) * w(1), 1e-3 * std::sin(w(2)) + w(0) * w(0) * w(0), std::exp(w(1)) * w(2)}};
}
MatrixXd toy_jacobian(const VectorXd& w) {
  MatrixXd J = MatrixXd::Zero(3, 3);
  J(0, 0) = 1e2 * w(1);
  J(0, 1) = 1e2 * w(0);
  J(1, 0) = 3 * w(0) * w(0);
  J(1, 2) = 1e-3 * std::cos(w(2));
  J(2, 1) = std::exp(w(1)) * w(2);
  J(2, 2) = std::exp(w(1));
  return J;
}

TEST(RelativeDerivativeChecker, SeesAFiveInTenThousandErrorInASmallEntry) {
  const VectorXd w{{0.7, -0.3, 1.1}};
  const MatrixXd J = toy_jacobian(w);
  auto in_pattern = [&](int r, int c) { return J(r, c) != 0.0; };
  const dc::Report exact = dc::check_dense(toy, w, J, in_pattern);
  EXPECT_LT(exact.worst, 1e-9) << exact.describe();
  EXPECT_EQ(exact.checked, 6);
  EXPECT_EQ(exact.nonzero_outside, 0);

  // J(1, 2) = 4.5e-4 next to J(1, 0) = 1.47 in its row: 0.05 % off.
  MatrixXd bad = J;
  bad(1, 2) *= 1.0005;
  const dc::Report r = dc::check_dense(toy, w, bad, in_pattern);
  EXPECT_NEAR(r.worst, 5e-4, 1e-6) << r.describe();
  EXPECT_EQ(r.row, 1);
  EXPECT_EQ(r.col, 2);
  // The absolute rule of the older checks sees 2e-7 there, under its 1e-6 threshold.
  EXPECT_LT(std::abs(bad(1, 2) - J(1, 2)) / (1 + std::abs(bad(1, 2))), 1e-6);

  // A value in a structural zero, and one left out of the pattern, are both counted.
  MatrixXd extra = J;
  extra(0, 2) = 1e-3;
  EXPECT_EQ(dc::check_dense(toy, w, extra, in_pattern).nonzero_outside, 1);
  EXPECT_EQ(dc::check_dense(toy, w, J, [&](int r2, int c) { return in_pattern(r2, c) && !(r2 == 2 && c == 1); })
                .nonzero_outside,
            1);

  // The sparse form (grouped columns) judges the same entries alike.
  Sparsity p;
  std::vector<double> a;
  for (int c = 0; c < 3; ++c)
    for (int r2 = 0; r2 < 3; ++r2)
      if (J(r2, c) != 0.0) p.rows.push_back(r2), p.cols.push_back(c), a.push_back(bad(r2, c));
  const dc::Report s = dc::check_sparse(toy, w, 3, p, a);
  EXPECT_NEAR(s.worst, 5e-4, 1e-6) << s.describe();
  EXPECT_EQ(s.checked, 6);
}

TEST(RelativeDerivativeChecker, ColumnGroupsShareNoRow) {
  // A banded pattern: column c has rows c and c + 1 (8 columns, 9 rows).
  Sparsity p;
  for (int c = 0; c < 8; ++c)
    for (int r = c; r <= c + 1; ++r) p.rows.push_back(r), p.cols.push_back(c);
  const auto groups = dc::column_groups(p, 9, 8);
  EXPECT_EQ(groups.size(), 2u);  // even and odd columns
  int total = 0;
  for (const auto& g : groups) {
    std::set<int> rows;
    for (int c : g) {
      for (int k = 0; k < p.nnz(); ++k)
        if (p.cols[k] == c) {
          EXPECT_TRUE(rows.insert(p.rows[k]).second) << "row " << p.rows[k] << " twice";
        }
      ++total;
    }
  }
  EXPECT_EQ(total, 8);
}

using test_points::near_guess;

/// (26) of paper-a2, at the paper's delta = 0.025 s or a coarser one.
Scenario paper_a2(double delta) {
  Scenario s = load_scenario("paper-a2");
  s.delta = delta;
  return s;
}

struct PaperA2 {
  explicit PaperA2(double delta = 0.025) : nlp(make_ocp_26(paper_a2(delta)), rk4) {}
  Rk4Integrator rk4;
  MultipleShootingNlp nlp;
  VectorXd c(const VectorXd& w) {
    VectorXd v(nlp.num_constraints());
    nlp.constraints(w, v);
    return v;
  }
  std::vector<double> jacobian(const VectorXd& w) {
    VectorXd v(nlp.jacobian_sparsity().nnz());
    nlp.jacobian_values(w, v);
    return {v.data(), v.data() + v.size()};
  }
  /// grad L = sigma grad f + J^T lambda, from the NLP's first derivatives (checked first).
  VectorXd grad_lagrangian(const VectorXd& w, double sigma, const VectorXd& lambda) {
    VectorXd g(nlp.num_variables());
    nlp.gradient(w, g);
    g *= sigma;
    const std::vector<double> v = jacobian(w);
    const Sparsity& sp = nlp.jacobian_sparsity();
    for (int e = 0; e < sp.nnz(); ++e) g(sp.cols[e]) += lambda(sp.rows[e]) * v[e];
    return g;
  }
};

constexpr double kTol = 1e-6;  // relative, per entry

TEST(PaperA2RelativeDerivatives, JacobianEntriesAtRandomPoints) {
  PaperA2 a;
  ASSERT_EQ(a.nlp.num_variables(), 816);
  const Sparsity& sp = a.nlp.jacobian_sparsity();
  const int m = a.nlp.num_constraints();
  auto c = [&](const VectorXd& v) { return a.c(v); };
  for (unsigned seed : {3u, 17u}) {
    SCOPED_TRACE(seed);
    const VectorXd w = near_guess(a.nlp, seed);
    const std::vector<double> J = a.jacobian(w);
    const dc::SparseDifferences diff = dc::sparse_differences(c, w, m, sp);
    const dc::Report r = dc::judge_sparse(diff, sp, J);
    std::printf("seed %u: Jacobian %s\n", seed, r.describe().c_str());
    EXPECT_LT(r.worst, kTol) << r.describe();
    EXPECT_GT(r.checked, 7000);
    if (seed != 3u) continue;
    // The same differences against the Jacobian with one control entry of a defect off by 0.05 %: in
    // column u1 of interval 20, the largest entry below 1e-2 (a defect row; the balance rows' entries are
    // O(1)), times 1.0005.
    const int col = a.nlp.u_index(20) + 1;
    int k_bad = -1;
    for (int k = 0; k < sp.nnz(); ++k)
      if (sp.cols[k] == col && std::abs(J[k]) < 1e-2 && (k_bad < 0 || std::abs(J[k]) > std::abs(J[k_bad])))
        k_bad = k;
    ASSERT_GE(k_bad, 0);
    EXPECT_GT(std::abs(J[k_bad]), 1e-4);
    std::vector<double> bad = J;
    bad[k_bad] *= 1.0005;
    const dc::Report rb = dc::judge_sparse(diff, sp, bad);
    EXPECT_EQ(rb.row, sp.rows[k_bad]);
    EXPECT_EQ(rb.col, col);
    EXPECT_GT(rb.worst, 100 * kTol) << rb.describe();
  }
}

// Every entry of the dense Jacobian and Lagrangian Hessian, one column at a time, on a coarse grid (delta =
// 0.25 s, 87 variables; the Hessian's differences cost a Jacobian, the sensitivities, per evaluation):
// entries outside the patterns must be zero and have vanishing differences.
TEST(PaperA2RelativeDerivatives, DenseCheckWithStructuralZerosOnACoarseGrid) {
  PaperA2 a(0.25);
  const int n = a.nlp.num_variables(), m = a.nlp.num_constraints();
  ASSERT_EQ(n, 9 * 9 + 6);
  const VectorXd w = near_guess(a.nlp, 13);
  const Sparsity& js = a.nlp.jacobian_sparsity();
  const std::vector<double> jv = a.jacobian(w);
  MatrixXd J = MatrixXd::Zero(m, n);
  std::set<std::pair<int, int>> jp;
  for (int e = 0; e < js.nnz(); ++e) J(js.rows[e], js.cols[e]) += jv[e], jp.insert({js.rows[e], js.cols[e]});
  const dc::Report rj = dc::check_dense([&](const VectorXd& v) { return a.c(v); }, w, J,
                                        [&](int r, int c) { return jp.count({r, c}) > 0; });
  std::printf("coarse Jacobian %s\n", rj.describe().c_str());
  EXPECT_LT(rj.worst, kTol) << rj.describe();
  EXPECT_EQ(rj.nonzero_outside, 0) << rj.describe();

  std::mt19937 gen(14);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  VectorXd lambda(m);
  for (int i = 0; i < m; ++i) lambda(i) = U(gen);
  const Sparsity& hs = a.nlp.hessian_sparsity();
  VectorXd hv(hs.nnz());
  a.nlp.hessian_values(w, 1.3, lambda, hv);
  MatrixXd H = MatrixXd::Zero(n, n);
  std::set<std::pair<int, int>> hp;
  for (int e = 0; e < hs.nnz(); ++e) {
    H(hs.rows[e], hs.cols[e]) += hv(e);
    if (hs.rows[e] != hs.cols[e]) H(hs.cols[e], hs.rows[e]) += hv(e);
    hp.insert({hs.rows[e], hs.cols[e]});
    hp.insert({hs.cols[e], hs.rows[e]});
  }
  const dc::Report rh = dc::check_dense([&](const VectorXd& v) { return a.grad_lagrangian(v, 1.3, lambda); }, w, H,
                                        [&](int r, int c) { return hp.count({r, c}) > 0; });
  std::printf("coarse Hessian %s\n", rh.describe().c_str());
  EXPECT_LT(rh.worst, kTol) << rh.describe();
  EXPECT_EQ(rh.nonzero_outside, 0) << rh.describe();
}

}  // namespace test_relative_derivatives
}  // namespace tb
