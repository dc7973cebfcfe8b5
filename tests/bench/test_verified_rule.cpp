// The verdict nlp_solved (bench/lib/pipeline.hpp, README "Verdicts"): tb::verified_success on measures
// made by hand, in plain numbers (ten times the run's tolerance, a finite objective), and on a point of a
// hand-made NLP whose KKT errors are known exactly, measured with the pipeline's verification_options;
// and the pipeline lengths of the three approaches.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/nlp/kkt.hpp"
#include "bench/lib/pipeline.hpp"

namespace tb {
namespace test_verified_rule {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(VerifiedRule, TenTimesTheToleranceInPlainNumbers) {
  // tol = 1e-6: both measures up to 1e-5 pass, a little more fails.
  EXPECT_TRUE(verified_success(0.0, 0.0, 1.0, 1e-6));
  EXPECT_TRUE(verified_success(9.9e-6, 9.9e-6, -3.0, 1e-6));
  EXPECT_FALSE(verified_success(1.01e-5, 0.0, 1.0, 1e-6));
  EXPECT_FALSE(verified_success(0.0, 1.01e-5, 1.0, 1e-6));
  EXPECT_FALSE(verified_success(2e-5, 2e-5, 1.0, 1e-6));
  // The same measures against another tolerance: the rule scales with it.
  EXPECT_FALSE(verified_success(9.9e-6, 0.0, 1.0, 1e-8));
  EXPECT_TRUE(verified_success(9.9e-8, 9.9e-8, 1.0, 1e-8));
  EXPECT_TRUE(verified_success(9e-4, 9e-4, 1.0, 1e-4));
  EXPECT_FALSE(verified_success(1.1e-3, 0.0, 1.0, 1e-4));
}

TEST(VerifiedRule, NonFiniteObjectiveOrMeasureIsNeverSolved) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(verified_success(0.0, 0.0, kNaN, 1e-6));
  EXPECT_FALSE(verified_success(0.0, 0.0, inf, 1e-6));
  EXPECT_FALSE(verified_success(0.0, 0.0, -inf, 1e-6));
  EXPECT_FALSE(verified_success(kNaN, 0.0, 1.0, 1e-6));
  EXPECT_FALSE(verified_success(0.0, kNaN, 1.0, 1e-6));
  EXPECT_FALSE(verified_success(inf, 0.0, 1.0, 1e-6));  // measure_kkt's value for a point it cannot measure
  EXPECT_FALSE(verified_success(0.0, inf, 1.0, 1e-6));
}

TEST(VerifiedRule, VerificationOptionsInPlainNumbers) {
  // active_tol = min(max(1e-4, 10 tol), 1e-3); least-squares regularization 1e-13.
  EXPECT_EQ(verification_options(1e-6).active_tol, 1e-4);
  EXPECT_EQ(verification_options(1e-8).active_tol, 1e-4);
  EXPECT_DOUBLE_EQ(verification_options(1e-4).active_tol, 1e-3);
  EXPECT_EQ(verification_options(1e-6).ls_regularization, 1e-13);
  // Never wider than 1e-3, whatever the tolerance.
  EXPECT_EQ(verification_options(1e-3).active_tol, 1e-3);
  EXPECT_EQ(verification_options(1e300).active_tol, 1e-3);
}

TEST(VerifiedRule, AbsoluteLimitsNoToleranceLoosens) {
  // At tol 1e-3 the factor would allow 1e-2; the absolute limits stop at 1e-3 (as Ipopt's constr_viol_tol).
  EXPECT_TRUE(verified_success(1e-3, 1e-3, 1.0, 1e-3));
  EXPECT_FALSE(verified_success(1.1e-3, 0.0, 1.0, 1e-3));
  EXPECT_FALSE(verified_success(0.0, 1.1e-3, 1.0, 1e-3));
  // `solve --tol 1e300` at the start point of paper-a2 measured primal 3.9, dual 2.8e-14: not solved.
  EXPECT_FALSE(verified_success(3.9, 2.8e-14, 39463.9, 1e300));
  EXPECT_FALSE(verified_success(0.0, 0.5, 1.0, std::numeric_limits<double>::infinity()));
}

TEST(VerifiedRule, ToleranceRangeIsRefusedByName) {
  EXPECT_NO_THROW(check_tolerance(1e-12, "--tol"));
  EXPECT_NO_THROW(check_tolerance(1e-6, "--tol"));
  EXPECT_NO_THROW(check_tolerance(1e-3, "--tol"));
  for (const double bad : {1e300, 2e-3, 1e-13, 1e-300, 0.0, -1e-6, kNaN, std::numeric_limits<double>::infinity()}) {
    try {
      check_tolerance(bad, "--tol");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--tol: a tolerance must be a number in [1e-12, 0.001]", 0), 0u)
          << e.what();
    }
  }
}

/// min 0.5 w0^2  s.t.  w1 = 0,  w2 >= 1 (bound), f independent of w1 and w2 except 2 w2: at (a, b, 1) the
/// primal error is |b| and the stationarity error |a| (the bound multiplier absorbs the 2; the equality's
/// multiplier is 0); Ipopt's scaling s_d = max(100, sum |multipliers| / (n + m)) / 100 = 1.
class KnownErrors final : public Nlp {
 public:
  std::string name() const override { return "known-errors"; }
  int num_variables() const override { return 3; }
  int num_constraints() const override { return 1; }
  void bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const override {
    w_l << -kInf, -kInf, 1.0;
    w_u << kInf, kInf, kInf;
    g_l << 0.0;
    g_u << 0.0;
  }
  void initial_point(VecRef w0) const override { w0.setZero(); }
  const Sparsity& jacobian_sparsity() const override { return jac_; }
  const Sparsity& hessian_sparsity() const override { return hes_; }
  bool has_exact_hessian() const override { return true; }
  double objective(CVecRef w) override { return 0.5 * w(0) * w(0) + 2 * w(2); }
  void gradient(CVecRef w, VecRef g) override { g << w(0), 0.0, 2.0; }
  void constraints(CVecRef w, VecRef c) override { c << w(1); }
  void jacobian_values(CVecRef, VecRef v) override { v << 1.0; }
  void hessian_values(CVecRef, double sigma, CVecRef, VecRef v) override { v << sigma; }

 private:
  Sparsity jac_{{0}, {1}};
  Sparsity hes_{{0}, {0}};
};

/// nlp_solved of one NLP as run_pipeline decides it: measure_kkt with verification_options, then the rule.
bool nlp_solved_at(double a, double b, double w2, double tol) {
  KnownErrors nlp;
  const Eigen::VectorXd w{{a, b, w2}};
  const KktMeasure k = measure_kkt(nlp, w, nullptr, verification_options(tol));
  return verified_success(k.primal_inf, k.dual_inf, nlp.objective(w), tol);
}

TEST(VerifiedRule, HandMadeNlpMeasuredAsThePipelineDoes) {
  KnownErrors nlp;
  const Eigen::VectorXd w{{8e-6, -3e-6, 1.0}};
  const KktMeasure k = measure_kkt(nlp, w, nullptr, verification_options(1e-6));
  EXPECT_NEAR(k.primal_inf, 3e-6, 1e-15);
  EXPECT_NEAR(k.dual_inf, 8e-6, 1e-12);
  EXPECT_EQ(k.s_d, 1.0);
  EXPECT_NEAR(k.z_l(2), 2.0, 1e-9);
  EXPECT_TRUE(nlp_solved_at(8e-6, -3e-6, 1.0, 1e-6));
  // Each error alone just beyond 1e-5 fails the rule at tol 1e-6, and passes at tol 1e-5.
  EXPECT_FALSE(nlp_solved_at(1.2e-5, 0.0, 1.0, 1e-6));
  EXPECT_FALSE(nlp_solved_at(0.0, 1.2e-5, 1.0, 1e-6));
  EXPECT_TRUE(nlp_solved_at(1.2e-5, 1.2e-5, 1.0, 1e-5));
  // A bound violated by 2e-5: primal error 2e-5, not solved at 1e-6.
  EXPECT_FALSE(nlp_solved_at(0.0, 0.0, 1.0 - 2e-5, 1e-6));
  // A bound 5e-5 away (inside active_tol = 1e-4) still carries its multiplier: solved.
  EXPECT_TRUE(nlp_solved_at(0.0, 0.0, 1.0 + 5e-5, 1e-6));
  // 1e-3 away it is inactive: the gradient 2 is unexplained, not solved.
  EXPECT_FALSE(nlp_solved_at(0.0, 0.0, 1.0 + 1e-3, 1e-6));
}

TEST(VerifiedRule, EveryRecordedIterateIsMeasuredByTheSameRule) {
  // measure_history: the verified measures at each iterate a backend recorded, in one scaling for all.
  KnownErrors nlp;
  std::vector<IterationRecord> history(3);
  history[0].w = Eigen::VectorXd{{8e-6, -3e-6, 1.0}};
  history[1].w = Eigen::VectorXd{{0.5, 0.25, 1.0}};  // history[2]: no iterate (Ipopt's restoration phase)
  history[1].dual_inf = 123.0;                         // the backend's own figure stays as it was
  measure_history(nlp, 1e-6, history);
  EXPECT_NEAR(history[0].kkt_primal_inf, 3e-6, 1e-15);
  EXPECT_NEAR(history[0].kkt_dual_inf, 8e-6, 1e-12);
  EXPECT_NEAR(history[1].kkt_primal_inf, 0.25, 1e-15);
  EXPECT_NEAR(history[1].kkt_dual_inf, 0.5, 1e-9);
  EXPECT_EQ(history[1].dual_inf, 123.0);
  EXPECT_TRUE(std::isnan(history[2].kkt_primal_inf));
  EXPECT_TRUE(std::isnan(history[2].kkt_dual_inf));
  for (const IterationRecord& h : history) EXPECT_EQ(h.w.size(), 0);  // the iterates are not kept
}

TEST(VerifiedRule, PipelineLengthOfEachApproach) {
  EXPECT_EQ(pipeline_length(0), 3);  // (14), (18), (20)
  EXPECT_EQ(pipeline_length(1), 2);  // (22), (24)
  EXPECT_EQ(pipeline_length(2), 1);  // (26)
  EXPECT_THROW(pipeline_length(3), std::invalid_argument);
  EXPECT_THROW(pipeline_length(-1), std::invalid_argument);
}

}  // namespace test_verified_rule
}  // namespace tb
