// The small classic NLPs the backends are tested on (classic_problems.hpp): their hand-written gradients,
// Jacobians and Lagrangian Hessians against finite differences of their own values, at the start and at two
// points near it, and their stated optima against their own functions.
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <vector>

#include "tests/backends/classic_problems.hpp"
#include "tests/backends/nlp_derivative_check.hpp"

namespace tb::testing {
namespace {

std::vector<std::function<std::unique_ptr<DenseNlp>()>> every_problem() {
  return {hs071, hs035, rosenbrock_disc, infeasible_toy, [] { return extended_rosenbrock(6); },
          [] { return ill_conditioned_quadratic(8, 1e4); }};
}

TEST(ClassicProblems, DerivativesMatchFiniteDifferences) {
  for (const auto& make : every_problem()) {
    auto p = make();
    expect_nlp_derivatives(*p, p->w0, 1);
    for (unsigned seed : {2u, 3u}) expect_nlp_derivatives(*p, near_start(*p, seed), seed);
  }
}

// The stated optimum is feasible and has the stated objective.
TEST(ClassicProblems, StatedOptimaAreFeasibleWithTheirObjective) {
  int checked = 0;
  for (const auto& make : every_problem()) {
    auto p = make();
    if (p->w_star.size() == 0) continue;
    SCOPED_TRACE(p->label);
    ++checked;
    EXPECT_NEAR(p->f(p->w_star), p->f_star, 1e-6 * (1 + std::abs(p->f_star)));
    EXPECT_TRUE(((p->w_star - p->w_l).array() >= -1e-9).all());
    EXPECT_TRUE(((p->w_u - p->w_star).array() >= -1e-9).all());
    if (p->m > 0) {
      const Eigen::VectorXd c = p->c(p->w_star);
      EXPECT_TRUE(((c - p->g_l).array() >= -1e-6).all()) << c.transpose();
      EXPECT_TRUE(((p->g_u - c).array() >= -1e-6).all()) << c.transpose();
    }
  }
  EXPECT_GE(checked, 3);
}

}  // namespace
}  // namespace tb::testing
