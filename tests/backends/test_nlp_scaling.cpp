// Ipopt's gradient-based scaling rule (backends/nlp/nlp_scaling.hpp), and that the backends which apply it
// themselves (SLSQP, the sparse SQP) return results of the unscaled NLP.
#include <gtest/gtest.h>

#include <cmath>

#include "backends/factory/factory.hpp"
#include "backends/nlp/nlp_scaling.hpp"
#include "backends/nlp/solver.hpp"
#include "tests/backends/classic_problems.hpp"

namespace tb::test_nlp_scaling {
namespace {

using Vec = Eigen::VectorXd;

TEST(NlpScaling, GradientBasedRule) {
  // 3 variables (the last fixed), 3 rows: row 0 has max |entry| 400 among free columns, row 1 only a
  // large entry on the fixed column, row 2 is tiny.
  Sparsity jac;
  const std::vector<std::pair<int, int>> nz = {{0, 0}, {0, 1}, {1, 0}, {1, 2}, {2, 1}};
  for (const auto& [r, c] : nz) jac.rows.push_back(r), jac.cols.push_back(c);
  Vec values(5);
  values << -400, 3, 50, 1e6, 1e-3;
  const std::vector<char> fixed = {0, 0, 1};
  Vec grad(3);
  grad << 10, -2500, 1e9;  // the objective's norm includes every column
  const NlpScaling s = gradient_based_scaling(grad, values, jac, 3, fixed);
  EXPECT_DOUBLE_EQ(s.s_f, 100.0 / 1e9);
  ASSERT_EQ(s.s_c.size(), 3);
  EXPECT_DOUBLE_EQ(s.s_c(0), 100.0 / 400.0);
  EXPECT_DOUBLE_EQ(s.s_c(1), 1.0);  // 50 <= 100 once the fixed column is left out
  EXPECT_DOUBLE_EQ(s.s_c(2), 1.0);  // never scaled up
  // the floor (Ipopt's nlp_scaling_min_value 1e-8)
  grad(0) = 1e12;
  EXPECT_DOUBLE_EQ(gradient_based_scaling(grad, values, jac, 3, fixed).s_f, 1e-8);
  // a custom g_max
  EXPECT_DOUBLE_EQ(gradient_based_scaling(grad, values, jac, 3, fixed, 1000.0).s_c(0), 1.0);
}

// HS71 with its objective times 1e5 and its inequality row times 1e2: gradients far above 100, so
// the scaling is active; the optimum is the same point.
std::unique_ptr<testing::DenseNlp> badly_scaled_hs071() {
  auto p = testing::hs071();
  const auto f = p->f;
  const auto grad_f = p->grad_f;
  const auto c = p->c;
  const auto jac_c = p->jac_c;
  const auto hess = p->hess_lag;
  p->f = [f](const Vec& x) { return 1e5 * f(x); };
  p->grad_f = [grad_f](const Vec& x) { return Vec(1e5 * grad_f(x)); };
  p->c = [c](const Vec& x) {
    Vec v = c(x);
    v(0) *= 1e2;
    return v;
  };
  p->jac_c = [jac_c](const Vec& x) {
    Eigen::MatrixXd J = jac_c(x);
    J.row(0) *= 1e2;
    return J;
  };
  p->hess_lag = [hess](const Vec& x, double sigma, const Vec& l) {
    Vec l2 = l;
    l2(0) *= 1e2;
    return Eigen::MatrixXd(hess(x, 1e5 * sigma, l2));
  };
  p->g_l(0) *= 1e2;
  p->g_u(0) *= 1e2;
  p->f_star *= 1e5;
  return p;
}

class ScaledBackends : public ::testing::TestWithParam<const char*> {};

TEST_P(ScaledBackends, ReturnTheUnscaledNlpsResults) {
  auto p = badly_scaled_hs071();
  SolverOptions o;
  o.time_limit_s = 60;
  const SolveSummary s = create_solver(GetParam())->solve(*p, o);
  SCOPED_TRACE(s.FullReport());
  ASSERT_EQ(s.status, Termination::kSuccess);
  EXPECT_NEAR(s.objective, p->f_star, 1e-6 * std::abs(p->f_star));  // unscaled objective
  EXPECT_LT((s.w - p->w_star).lpNorm<Eigen::Infinity>(), 1e-4);
  EXPECT_NEAR(s.objective, p->objective(s.w), 1e-9 * std::abs(p->f_star));
  EXPECT_LE(s.primal_inf, 1e-6);  // on the unscaled rows
  for (const IterationRecord& r : s.history) EXPECT_GE(r.objective, 0.5 * p->f_star);  // unscaled history
}

INSTANTIATE_TEST_SUITE_P(SlsqpAndSqp, ScaledBackends, ::testing::Values("slsqp", "sqp"));

}  // namespace
}  // namespace tb::test_nlp_scaling
