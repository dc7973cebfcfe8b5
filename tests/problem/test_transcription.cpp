#include "problem/ocp/transcription.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <cstdio>
#include <functional>
#include <utility>

#include "integrators/rk4.hpp"
#include "problem/model/model.hpp"
#include "tests/derivative_check.hpp"
#include "tests/problem/nlp_points.hpp"

namespace tb::test_transcription {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Bounds (28): 0 <= x_b, -pi/4 <= q1 <= 9pi/10, -pi/4 <= q2 <= pi/2, |xd_b| <= 0.9998, |q1d|, |q2d| <= 5,
// |u_w| <= 6, |u1|, |u2| <= 39.
OcpBounds bounds28() {
  OcpBounds b;
  b.x_min << 0.0, -M_PI / 4, -M_PI / 4, -0.9998, -5.0, -5.0;
  b.x_max << kInf, 9 * M_PI / 10, M_PI / 2, 0.9998, 5.0, 5.0;
  b.u_min << -6.0, -39.0, -39.0;
  b.u_max << 6.0, 39.0, 39.0;
  return b;
}

Vec6 paper_x_init() {
  Vec6 x;
  x << 9.3647, 1.4062, M_PI / 2, 0.0, 0.0, 0.0;
  return x;
}

// (26) as in paper-a2: throwing phase (loaded) of Nt intervals, stopping phase (unloaded) of Ns.
OcpSpec paper_a2(int Nt = 40, int Ns = 50, double goal = 12.5) {
  OcpSpec s;
  s.name = "(26)";
  s.robot = paper_robot();
  s.phases = {{"throwing", Nt, 0.025, true}, {"stopping", Ns, 0.025, false}};
  s.W = paper_W(s.robot);
  s.R = Mat3::Identity();
  s.rho = 5.0;
  s.bounds = bounds28();
  s.balance = true;
  s.x_init = paper_x_init();
  s.zero_final_velocity = true;
  s.release_knot = Nt;
  s.x_goal = goal;
  return s;
}

using test_points::near_guess;

VectorXd random_vector(int n, unsigned seed, double scale = 1.0) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-scale, scale);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = U(gen);
  return v;
}

VectorXd eval_c(MultipleShootingNlp& nlp, const VectorXd& w) {
  VectorXd c(nlp.num_constraints());
  nlp.constraints(w, c);
  return c;
}

MatrixXd dense_jacobian(MultipleShootingNlp& nlp, const VectorXd& w) {
  const Sparsity& sp = nlp.jacobian_sparsity();
  VectorXd v(sp.nnz());
  nlp.jacobian_values(w, v);
  MatrixXd J = MatrixXd::Zero(nlp.num_constraints(), nlp.num_variables());
  for (int e = 0; e < sp.nnz(); ++e) J(sp.rows[e], sp.cols[e]) += v(e);
  return J;
}

// Full symmetric Hessian of the Lagrangian from its lower triangle.
MatrixXd dense_hessian(MultipleShootingNlp& nlp, const VectorXd& w, double sigma, const VectorXd& lambda) {
  const Sparsity& sp = nlp.hessian_sparsity();
  VectorXd v(sp.nnz());
  nlp.hessian_values(w, sigma, lambda, v);
  MatrixXd H = MatrixXd::Zero(nlp.num_variables(), nlp.num_variables());
  for (int e = 0; e < sp.nnz(); ++e) {
    H(sp.rows[e], sp.cols[e]) += v(e);
    if (sp.rows[e] != sp.cols[e]) H(sp.cols[e], sp.rows[e]) += v(e);
  }
  return H;
}

// grad L = sigma grad f + J^T lambda, from the NLP's own first derivatives.
VectorXd lagrangian_gradient(MultipleShootingNlp& nlp, const VectorXd& w, double sigma, const VectorXd& lambda) {
  const Sparsity& sp = nlp.jacobian_sparsity();
  VectorXd g(nlp.num_variables()), v(sp.nnz());
  nlp.gradient(w, g);
  g *= sigma;
  nlp.jacobian_values(w, v);
  for (int e = 0; e < sp.nnz(); ++e) g(sp.cols[e]) += lambda(sp.rows[e]) * v(e);
  return g;
}

// Every entry of an exact derivative A of F at w against Richardson-extrapolated differences, relatively
// (tests/derivative_check.hpp); where A is structurally zero (not in `in_pattern`) the differences must vanish.
void expect_matches_fd(const derivative_check::Fn& F, const VectorXd& w, const MatrixXd& A, double tol,
                       const std::function<bool(int, int)>& in_pattern, const std::string& what,
                       const derivative_check::Options& o = {}) {
  const derivative_check::Report r = derivative_check::check_dense(F, w, A, in_pattern, o);
  EXPECT_EQ(r.nonzero_outside, 0) << what << ": structurally zero entries with a nonzero value";
  EXPECT_LT(r.worst, tol) << what << ": " << r.describe();
}

std::set<std::pair<int, int>> pattern_set(const Sparsity& sp, bool symmetric) {
  std::set<std::pair<int, int>> s;
  for (int e = 0; e < sp.nnz(); ++e) {
    s.insert({sp.rows[e], sp.cols[e]});
    if (symmetric) s.insert({sp.cols[e], sp.rows[e]});
  }
  return s;
}

// Checks J against central differences of c, entry by entry.
void check_jacobian(MultipleShootingNlp& nlp, const VectorXd& w, double tol) {
  const MatrixXd J = dense_jacobian(nlp, w);
  const auto pat = pattern_set(nlp.jacobian_sparsity(), false);
  expect_matches_fd([&](const VectorXd& v) { return eval_c(nlp, v); }, w, J, tol,
                    [&](int r, int c) { return pat.count({r, c}) > 0; }, "Jacobian");
}

// Checks the full Lagrangian Hessian against central differences of grad L, entry by entry.
void check_hessian(MultipleShootingNlp& nlp, const VectorXd& w, double sigma, const VectorXd& lambda, double tol) {
  const MatrixXd H = dense_hessian(nlp, w, sigma, lambda);
  const auto pat = pattern_set(nlp.hessian_sparsity(), true);
  expect_matches_fd([&](const VectorXd& v) { return lagrangian_gradient(nlp, v, sigma, lambda); }, w, H, tol,
                    [&](int r, int c) { return pat.count({r, c}) > 0; }, "Lagrangian Hessian");
}

void check_gradient(MultipleShootingNlp& nlp, const VectorXd& w, double tol) {
  VectorXd g(nlp.num_variables());
  nlp.gradient(w, g);
  // f is quadratic, so central differences are exact up to round-off: a long step keeps that small
  // against f's size (the rho term makes f ~ 4e4 on paper-a2).
  derivative_check::Options o;
  o.steps = {1.0, 0.1};
  expect_matches_fd([&](const VectorXd& v) { return VectorXd::Constant(1, nlp.objective(v)); }, w, g.transpose(), tol,
                    [](int, int) { return true; }, "gradient", o);
}

// ---------------------------------------------------------------------------------------------------------

TEST(Transcription, PaperA2DimensionsAndPatterns) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(paper_a2(), rk4);
  EXPECT_EQ(nlp.num_intervals(), 90);
  EXPECT_EQ(nlp.num_variables(), 816);                  // 9 N + 6
  EXPECT_EQ(nlp.num_constraints(), 90 * 8 + 1 + 3);     // defects + balance, ballistic, qd_N
  EXPECT_EQ(nlp.jacobian_sparsity().nnz(), 90 * 78 + 9);  // 7029
  EXPECT_EQ(nlp.hessian_sparsity().nnz(), 90 * 45 + 21);  // 4071
  EXPECT_TRUE(nlp.has_exact_hessian());
  EXPECT_EQ(nlp.x_index(40), 360);
  EXPECT_EQ(nlp.u_index(40), 366);

  const Sparsity& J = nlp.jacobian_sparsity();
  EXPECT_EQ(pattern_set(J, false).size(), static_cast<size_t>(J.nnz())) << "duplicate Jacobian entries";
  for (int e = 0; e < J.nnz(); ++e) {
    ASSERT_GE(J.rows[e], 0);
    ASSERT_LT(J.rows[e], nlp.num_constraints());
    ASSERT_GE(J.cols[e], 0);
    ASSERT_LT(J.cols[e], nlp.num_variables());
    if (e > 0) {
      ASSERT_TRUE(J.rows[e] > J.rows[e - 1] || (J.rows[e] == J.rows[e - 1] && J.cols[e] > J.cols[e - 1]));
    }
  }
  const Sparsity& H = nlp.hessian_sparsity();
  EXPECT_EQ(pattern_set(H, false).size(), static_cast<size_t>(H.nnz())) << "duplicate Hessian entries";
  for (int e = 0; e < H.nnz(); ++e) {
    ASSERT_GE(H.rows[e], H.cols[e]) << "not the lower triangle";
    ASSERT_LT(H.rows[e], nlp.num_variables());
    ASSERT_GE(H.cols[e], 0);
  }
  // The ballistic row (after the 720 interval rows) reads x_40 only.
  for (int e = 0; e < J.nnz(); ++e)
    if (J.rows[e] == 720) {
      EXPECT_GE(J.cols[e], 360);
      EXPECT_LT(J.cols[e], 366);
    }
}

TEST(Transcription, BoundsFixInitialStateAndBoxTheRest) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(paper_a2(), rk4);
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  VectorXd wl(n), wu(n), gl(m), gu(m);
  nlp.bounds(wl, wu, gl, gu);
  const Vec6 x0 = paper_x_init();
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(wl(j), x0(j));
    EXPECT_EQ(wu(j), x0(j));
  }
  const OcpBounds b = bounds28();
  for (int i : {1, 40, 90}) {
    EXPECT_EQ(wl.segment<6>(nlp.x_index(i)), b.x_min) << "knot " << i;
    EXPECT_EQ(wu.segment<6>(nlp.x_index(i)), b.x_max) << "knot " << i;
  }
  EXPECT_EQ(wu(nlp.x_index(90)), kInf);  // x_b has no upper bound under (28)
  for (int i : {0, 39, 40, 89}) {
    EXPECT_EQ(wl.segment<3>(nlp.u_index(i)), b.u_min) << "interval " << i;
    EXPECT_EQ(wu.segment<3>(nlp.u_index(i)), b.u_max) << "interval " << i;
  }
  for (int i = 0; i < 90; ++i) {
    for (int r = 0; r < 6; ++r) {
      EXPECT_EQ(gl(8 * i + r), 0.0);
      EXPECT_EQ(gu(8 * i + r), 0.0);
    }
    for (int r = 6; r < 8; ++r) {
      EXPECT_EQ(gl(8 * i + r), 0.0);
      EXPECT_EQ(gu(8 * i + r), kInf);
    }
  }
  for (int r = 720; r < 724; ++r) {
    EXPECT_EQ(gl(r), 0.0);
    EXPECT_EQ(gu(r), 0.0);
  }
}

TEST(Transcription, FixedValueOutsideTheBoxWins) {
  OcpSpec s = paper_a2(2, 0);
  s.phases.pop_back();
  s.zero_final_velocity = false;
  s.release_knot.reset();
  (*s.x_init)(3) = 1.5;  // beyond |xd_b| <= 0.9998
  Vec6 xf;
  xf << 9.5, 2.0, 0.1, 0.0, 0.0, 6.0;  // q1 > 9 pi / 10 and q2d > 5
  s.x_final = xf;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(s, rk4);
  VectorXd wl(nlp.num_variables()), wu(nlp.num_variables()), gl(nlp.num_constraints()), gu(nlp.num_constraints());
  nlp.bounds(wl, wu, gl, gu);
  EXPECT_EQ(wl(3), 1.5);
  EXPECT_EQ(wu(3), 1.5);
  EXPECT_EQ(wl.segment<6>(nlp.x_index(2)), xf);
  EXPECT_EQ(wu.segment<6>(nlp.x_index(2)), xf);
  EXPECT_EQ(wu(nlp.x_index(1) + 3), 0.9998);  // the interior knot keeps the box
  VectorXd w0(nlp.num_variables());
  nlp.initial_point(w0);
  EXPECT_EQ(w0.segment<6>(0), *s.x_init);
  EXPECT_EQ(w0.segment<6>(nlp.x_index(2)), xf);
}

TEST(Transcription, InitialGuessIsTheInitialStateAtRest) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(paper_a2(), rk4);
  VectorXd w0(nlp.num_variables());
  nlp.initial_point(w0);
  for (int i = 0; i <= 90; ++i) {
    EXPECT_EQ(w0.segment<6>(nlp.x_index(i)), paper_x_init()) << "knot " << i;
    if (i < 90) {
      EXPECT_TRUE(w0.segment<3>(nlp.u_index(i)).isZero(0.0));
    }
  }
  // Real values: with the gravity-compensating torques E u = m(q, 0) (eq. 5) the rest is held, so the
  // defect vanishes and lambda_z is the weight: mu_r + mu_f = (p_f - p_r) m g (eq. 11), 58 kg loaded
  // before the release knot, 55 kg unloaded from it on.
  const RobotParams p = paper_robot();
  VectorXd w_hold = w0;
  for (int i : {0, 40}) {
    const bool loaded = i < 40;
    const Vec3 m = ground_dynamics<double>(p, paper_x_init(), Vec3::Zero().eval(), loaded).m;
    w_hold.segment<3>(nlp.u_index(i)) << p.r_w * m(0), m(1), m(2);
  }
  const VectorXd c_hold = eval_c(nlp, w_hold);
  EXPECT_LT(c_hold.segment<6>(0).norm(), 1e-12);
  EXPECT_LT(c_hold.segment<6>(8 * 40).norm(), 1e-12);
  EXPECT_NEAR(c_hold(6) + c_hold(7), 0.5 * 58.0 * 9.81, 1e-9);
  EXPECT_NEAR(c_hold(8 * 40 + 6) + c_hold(8 * 40 + 7), 0.5 * 55.0 * 9.81, 1e-9);
  // With zero torques gravity accelerates the arm: the defects do not vanish.
  const VectorXd c = eval_c(nlp, w0);
  EXPECT_GT(c.segment<6>(0).norm(), 1e-3);
  const Vec2 b0 = balance_margins<double>(p, paper_x_init(), Vec3::Zero().eval(), true);
  EXPECT_NEAR(c(6), b0(0), 1e-12);
  EXPECT_NEAR(c(7), b0(1), 1e-12);
  // Ballistic row: a ball dropped at rest from p_e falls straight down: x_land = x_e.
  const Vec2 pe = ee_position<double>(p, paper_x_init().head<3>().eval());
  EXPECT_NEAR(c(720), pe(0) - 12.5, 1e-12);
  EXPECT_TRUE(c.segment<3>(721).isZero(0.0));
  EXPECT_NEAR(nlp.objective(w0), 90 * 5.0 * 9.3647 * 9.3647, 1e-10);

  VectorXd w1 = near_guess(nlp, 1);
  nlp.set_initial_guess(w1);
  nlp.initial_point(w0);
  EXPECT_EQ(w0, w1);
  EXPECT_THROW(nlp.set_initial_guess(VectorXd::Zero(815)), std::invalid_argument);
}

TEST(Transcription, ObjectiveIsTheSpecCost) {
  Rk4Integrator rk4;
  OcpSpec s = paper_a2();
  s.R = Vec3(1.0, 2.0, 3.0).asDiagonal();
  MultipleShootingNlp nlp(s, rk4);
  const VectorXd w = near_guess(nlp, 2);
  const Mat3 W = paper_W(s.robot);
  double f = 0;
  for (int i = 0; i < 90; ++i) {
    const Vec6 x = w.segment<6>(9 * i);
    const Vec3 u = w.segment<3>(9 * i + 6);
    f += W(0, 0) * x(3) * x(3) + x(4) * x(4) + x(5) * x(5) + 5.0 * x(0) * x(0) + u(0) * u(0) + 2 * u(1) * u(1) +
         3 * u(2) * u(2);
  }
  const Vec6 xN = w.segment<6>(810);
  f += W(0, 0) * xN(3) * xN(3) + xN(4) * xN(4) + xN(5) * xN(5);
  EXPECT_NEAR(nlp.objective(w), f, 1e-10 * f);
  EXPECT_DOUBLE_EQ(W(0, 0), 4.0);  // 1 / (h1 h2)
}

// The NLP's objective is ocp_cost, bit for bit (the pipeline's motion cost uses the same function).
TEST(Transcription, ObjectiveIsOcpCostOfTheUnpackedTrajectory) {
  Rk4Integrator rk4;
  OcpSpec s = paper_a2();
  s.R = Vec3(1.0, 2.0, 3.0).asDiagonal();
  MultipleShootingNlp nlp(s, rk4);
  for (unsigned seed : {3u, 4u}) {
    const VectorXd w = near_guess(nlp, seed);
    EXPECT_EQ(nlp.objective(w), ocp_cost(s, nlp.unpack(w)));
  }
}

// Interval i is stage i of stages(spec): its delta sets the knot times, its balance flag the rows.
TEST(Transcription, IntervalsAreTheStages) {
  Rk4Integrator rk4;
  OcpSpec s = paper_a2(3, 2);
  s.phases[1].delta = 0.05;
  MultipleShootingNlp nlp(s, rk4);
  const std::vector<OcpStage> st = stages(s);
  const Trajectory tr = nlp.unpack(VectorXd::Zero(nlp.num_variables()));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(tr.t[i + 1], tr.t[i] + st[i].delta) << i;
  EXPECT_EQ(nlp.num_constraints(), 5 * 8 + 1 + 3);
  s.balance = false;
  EXPECT_EQ(MultipleShootingNlp(s, rk4).num_constraints(), 5 * 6 + 1 + 3);
}

TEST(Transcription, PaperA2GradientAndJacobianMatchFiniteDifferences) {
  Rk4Integrator rk4;
  OcpSpec s = paper_a2();
  s.R << 1.0, 0.2, 0.0, 0.0, 2.0, 0.1, 0.0, 0.0, 1.5;  // non-symmetric: the cost is u^T R u all the same
  MultipleShootingNlp nlp(s, rk4);
  const VectorXd w = near_guess(nlp, 3);
  check_gradient(nlp, w, 1e-6);
  check_jacobian(nlp, w, 1e-6);  // more points, by grouped columns: test_relative_derivatives.cpp
}

TEST(Transcription, PaperA2HessianAlongRandomDirections) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(paper_a2(), rk4);
  const VectorXd w = near_guess(nlp, 4);
  VectorXd lambda = random_vector(nlp.num_constraints(), 5, 2.0);
  lambda(720) = 30.0;  // the ballistic multiplier
  const double sigma = 0.37;
  const MatrixXd H = dense_hessian(nlp, w, sigma, lambda);
  for (unsigned k = 0; k < 3; ++k) {
    const VectorXd d = random_vector(nlp.num_variables(), 10 + k);
    const double h = 1e-3;
    const VectorXd D = derivative_check::richardson(
                           [&](const VectorXd& v) { return lagrangian_gradient(nlp, v, sigma, lambda); }, w, h * d) /
                       h;
    const VectorXd Hd = H * d;
    // Each entry relative to itself, down to 1e-6 of the largest (tests/derivative_check.hpp's rule).
    const double floor = 1e-6 * Hd.cwiseAbs().maxCoeff();
    const double err = ((Hd - D).array().abs() / Hd.array().abs().max(floor)).maxCoeff();
    EXPECT_LT(err, 1e-6) << "direction " << k;
    EXPECT_GT(Hd.norm(), 1.0);
  }
  // sigma scales the cost part only: H(sigma) - H(0) = sigma * cost Hessian (diagonal here).
  const MatrixXd Hc = H - dense_hessian(nlp, w, 0.0, lambda);
  EXPECT_NEAR(Hc(0, 0), sigma * 10.0, 1e-9);          // rho x_b^2
  EXPECT_NEAR(Hc(3, 3), sigma * 8.0, 1e-9);           // W_11 = 4
  EXPECT_NEAR(Hc(4, 4), sigma * 2.0, 1e-9);
  EXPECT_NEAR(Hc(6, 6), sigma * 2.0, 1e-9);           // R = I
  EXPECT_NEAR(Hc(810, 810), 0.0, 1e-9);               // no rho term at knot N
  EXPECT_NEAR(Hc(813, 813), sigma * 8.0, 1e-9);
  EXPECT_NEAR(Hc(3, 4), 0.0, 1e-9);
}


// Small horizons, every entry of J and H against finite differences, for the NLP shapes of the pipelines.
struct SmallCase {
  std::string name;
  OcpSpec spec;
};

std::vector<SmallCase> small_cases() {
  std::vector<SmallCase> cases;
  cases.push_back({"(26) 3+3", paper_a2(3, 3, 11.0)});
  {
    OcpSpec s = paper_a2(4, 0, 11.0);  // (22): release at the last knot, ballistic in the 6x6 block of x_N
    s.name = "(22)";
    s.phases.pop_back();
    s.zero_final_velocity = false;
    s.release_knot = 4;
    cases.push_back({"(22) 4", s});
  }
  {
    OcpSpec s = paper_a2(0, 3);  // (24): from a moving x_rel to rest, unloaded
    s.name = "(24)";
    s.phases.erase(s.phases.begin());
    s.release_knot.reset();
    Vec6 x;
    x << 9.6, 0.8, 0.9, 0.9, 3.0, 2.5;
    s.x_init = x;
    cases.push_back({"(24) 3", s});
  }
  {
    OcpSpec s = paper_a2(3, 0);  // (18) without balance: fixed x_N, no events
    s.name = "(18)";
    s.phases.pop_back();
    s.rho = 0;
    s.balance = false;
    s.zero_final_velocity = false;
    s.release_knot.reset();
    Vec6 x;
    x << 9.6, 0.8, 0.9, 0.9, 3.0, 2.5;
    s.x_final = x;
    cases.push_back({"(18) 3", s});
  }
  return cases;
}

// The same NLP shapes with the balance rows also at each interval's end (constraints_at_interval_end).
std::vector<SmallCase> small_cases_with_end_rows() {
  std::vector<SmallCase> cases;
  for (SmallCase sc : small_cases()) {
    if (!sc.spec.balance) continue;
    sc.spec.constraints_at_interval_end = true;
    cases.push_back({sc.name + " with end rows", sc.spec});
  }
  return cases;
}

TEST(Transcription, SmallHorizonsExhaustiveDerivatives) {
  std::vector<SmallCase> cases = small_cases();
  for (const SmallCase& sc : small_cases_with_end_rows()) cases.push_back(sc);
  ASSERT_EQ(cases.size(), 7u);
  for (const SmallCase& sc : cases) {
    SCOPED_TRACE(sc.name);
    Rk4Integrator rk4;
    MultipleShootingNlp nlp(sc.spec, rk4);
    const VectorXd w = near_guess(nlp, 7);
    VectorXd lambda = random_vector(nlp.num_constraints(), 8, 3.0);
    check_gradient(nlp, w, 1e-6);
    check_jacobian(nlp, w, 1e-6);
    check_hessian(nlp, w, 1.7, lambda, 1e-6);
  }
}

// b(Phi_i(x_i, u_i), u_i) >= 0 with interval i's model: rows, values, bounds and patterns
// (constraints_at_interval_end).
TEST(Transcription, BalanceAtIntervalEnds) {
  OcpSpec s = paper_a2(3, 3, 11.0);
  s.constraints_at_interval_end = true;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(s, rk4);
  // Per interval 6 defect + 2 balance + 2 end rows; the Jacobian grows by 18 entries each, the Hessian not
  // (the end rows' second derivatives lie in knot i's block).
  EXPECT_EQ(nlp.num_constraints(), 6 * 10 + 1 + 3);
  EXPECT_EQ(nlp.num_variables(), 60);
  EXPECT_EQ(nlp.jacobian_sparsity().nnz(), 6 * (78 + 18) + 9);
  EXPECT_EQ(nlp.hessian_sparsity().nnz(), 6 * 45 + 21);
  const VectorXd w = near_guess(nlp, 21);
  const VectorXd c = eval_c(nlp, w);
  // The value from the integrator's own step and the model's balance function, independently of the NLP.
  Rk4Integrator ref;
  const RobotDynamics loaded(s.robot, true), unloaded(s.robot, false);
  for (int i = 0; i < 6; ++i) {
    const Vec6 x = w.segment<6>(nlp.x_index(i)), x1 = w.segment<6>(nlp.x_index(i + 1));
    const Vec3 u = w.segment<3>(nlp.u_index(i));
    const bool is_loaded = i < 3;  // interval 2 ends at the release knot 3, still with the ball
    Vec6 phi;
    ref.step(is_loaded ? loaded : unloaded, x, u, 0.025, phi, nullptr);
    const Vec2 b = balance_margins<double>(s.robot, phi, u, is_loaded);
    EXPECT_LT((c.segment<2>(10 * i + 8) - b).norm(), 1e-12) << "interval " << i;
    EXPECT_GT((b - balance_margins<double>(s.robot, phi, u, !is_loaded)).norm(), 0.1);
    // near the guess the defects do not vanish: the rows are at Phi_i, not at the knot x_{i+1}
    EXPECT_GT((b - balance_margins<double>(s.robot, x1, u, is_loaded)).norm(), 1e-3) << "interval " << i;
    // not the next knot's row (its input and, at release, its model differ)
    if (i < 5) {
      EXPECT_GT((c.segment<2>(10 * (i + 1) + 6) - b).norm(), 1e-3) << "interval " << i;
    }
  }
  VectorXd wl(nlp.num_variables()), wu(nlp.num_variables()), gl(nlp.num_constraints()), gu(nlp.num_constraints());
  nlp.bounds(wl, wu, gl, gu);
  for (int i = 0; i < 6; ++i)
    for (int r = 6; r < 10; ++r) {
      EXPECT_EQ(gl(10 * i + r), 0.0);
      EXPECT_EQ(gu(10 * i + r), kInf);
    }
  // The end rows read (x_i, u_i) only, all 9 of them; the Hessian stays lower and column-sorted (CSC order).
  const Sparsity& J = nlp.jacobian_sparsity();
  int end_entries = 0;
  for (int e = 0; e < J.nnz(); ++e)
    if (J.rows[e] == 10 * 4 + 8) {
      EXPECT_GE(J.cols[e], nlp.x_index(4));
      EXPECT_LT(J.cols[e], nlp.u_index(4) + 3);
      ++end_entries;
    }
  EXPECT_EQ(end_entries, 9);
  const Sparsity& H = nlp.hessian_sparsity();
  EXPECT_EQ(pattern_set(H, false).size(), static_cast<size_t>(H.nnz()));
  for (int e = 0; e < H.nnz(); ++e) {
    ASSERT_GE(H.rows[e], H.cols[e]);
    if (e > 0) {
      ASSERT_TRUE(H.cols[e] > H.cols[e - 1] || (H.cols[e] == H.cols[e - 1] && H.rows[e] > H.rows[e - 1]));
    }
  }
  // Balance off: no end rows whatever the option says.
  s.balance = false;
  EXPECT_EQ(MultipleShootingNlp(s, rk4).num_constraints(), 6 * 6 + 1 + 3);
  EXPECT_FALSE(stages(s)[0].balance_end);
}

// At a point where the defects vanish (x_{i+1} = Phi_i(x_i, u_i), knots by forward simulation) the end rows
// are b(x_{i+1}, u_i): the balance at the next knot under the interval's input, the rows' former definition.
TEST(Transcription, EndRowsAtAFeasiblePointAreTheBalanceAtTheNextKnot) {
  OcpSpec s = paper_a2(3, 3, 11.0);
  s.constraints_at_interval_end = true;
  Rk4Integrator rk4, ref;
  MultipleShootingNlp nlp(s, rk4);
  VectorXd w = near_guess(nlp, 24);
  const RobotDynamics loaded(s.robot, true), unloaded(s.robot, false);
  for (int i = 0; i < 6; ++i) {
    Vec6 phi;
    ref.step(i < 3 ? loaded : unloaded, w.segment<6>(nlp.x_index(i)), w.segment<3>(nlp.u_index(i)), 0.025, phi,
             nullptr);
    w.segment<6>(nlp.x_index(i + 1)) = phi;
  }
  const VectorXd c = eval_c(nlp, w);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LT(c.segment<6>(10 * i).norm(), 1e-14) << "defect " << i;
    const Vec6 x1 = w.segment<6>(nlp.x_index(i + 1));
    const Vec3 u = w.segment<3>(nlp.u_index(i));
    const Vec2 b = balance_margins<double>(s.robot, x1, u, i < 3);
    EXPECT_LT((c.segment<2>(10 * i + 8) - b).norm(), 1e-12 * (1 + b.norm())) << "interval " << i;
    EXPECT_GT(b.norm(), 1.0);  // a real margin, not a vanishing one
  }
  // and the knots moved off the flow move the end rows' value not (they read Phi_i, not x_{i+1})
  VectorXd w2 = w;
  w2.segment<6>(nlp.x_index(3)) += random_vector(6, 25, 0.05);
  const VectorXd c2 = eval_c(nlp, w2);
  EXPECT_EQ(c2.segment<2>(10 * 2 + 8), c.segment<2>(10 * 2 + 8));
}

// With end rows the knot rows keep their values and the NLP keeps its other rows: the option only adds.
TEST(Transcription, EndRowsOnlyAddRows) {
  OcpSpec s = paper_a2(3, 3, 11.0);
  Rk4Integrator rk4a, rk4b;
  MultipleShootingNlp off(s, rk4a);
  s.constraints_at_interval_end = true;
  MultipleShootingNlp on(s, rk4b);
  const VectorXd w = near_guess(off, 22);
  const VectorXd c_off = eval_c(off, w), c_on = eval_c(on, w);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(c_on.segment<8>(10 * i), c_off.segment<8>(8 * i)) << i;
  EXPECT_EQ(c_on.tail<4>(), c_off.tail<4>());
  // A zero multiplier on the end rows gives the Hessian of the NLP without them.
  VectorXd l_off = random_vector(off.num_constraints(), 23, 2.0), l_on = VectorXd::Zero(on.num_constraints());
  for (int i = 0; i < 6; ++i) l_on.segment<8>(10 * i) = l_off.segment<8>(8 * i);
  l_on.tail<4>() = l_off.tail<4>();
  EXPECT_EQ(dense_hessian(on, w, 0.8, l_on), dense_hessian(off, w, 0.8, l_off));
}

TEST(Transcription, KinematicThrowingStateWithoutIntervals) {
  // (14): w = x_0, min qd^T W qd s.t. state bounds with x_b <= 10 - d_b / 2 and g(x) = 0.
  OcpSpec s;
  s.name = "(14)";
  s.robot = paper_robot();
  s.W = paper_W(s.robot);
  s.bounds = bounds28();
  s.bounds.x_max(0) = 10.0 - s.robot.d_b / 2;
  s.release_knot = 0;
  s.x_goal = 11.9;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(s, rk4);
  ASSERT_EQ(nlp.num_intervals(), 0);
  EXPECT_EQ(nlp.num_variables(), 6);
  EXPECT_EQ(nlp.num_constraints(), 1);
  EXPECT_EQ(nlp.jacobian_sparsity().nnz(), 6);
  EXPECT_EQ(nlp.hessian_sparsity().nnz(), 21);

  VectorXd wl(6), wu(6), gl(1), gu(1), w0(6);
  nlp.bounds(wl, wu, gl, gu);
  EXPECT_EQ(wl, s.bounds.x_min);
  EXPECT_EQ(wu, s.bounds.x_max);
  EXPECT_EQ(gl(0), 0.0);
  EXPECT_EQ(gu(0), 0.0);
  nlp.initial_point(w0);  // midpoint of the finite bounds, at rest
  EXPECT_NEAR(w0(0), 4.85, 1e-12);
  EXPECT_NEAR(w0(1), (9 * M_PI / 10 - M_PI / 4) / 2, 1e-12);
  EXPECT_NEAR(w0(2), M_PI / 8, 1e-12);
  EXPECT_TRUE(w0.tail<3>().isZero(0.0));

  Vec6 w;
  w << 9.4, 0.7, 0.4, 0.8, -3.0, -2.0;
  EXPECT_NEAR(nlp.objective(w), 4 * 0.64 + 9.0 + 4.0, 1e-12);
  const VectorXd c = eval_c(nlp, w);
  const Ballistic<double> bl = ballistic<double>(s.robot, w);
  EXPECT_NEAR(c(0), bl.x_land - 11.9, 1e-12);
  EXPECT_GT(bl.x_land - bl.p0(0), 1.0);  // a real forward throw
  check_gradient(nlp, w, 1e-6);
  check_jacobian(nlp, w, 1e-6);
  check_hessian(nlp, w, 0.6, VectorXd::Constant(1, -2.5), 1e-6);
}

TEST(Transcription, ModelSwitchesAtTheReleaseKnot) {
  const OcpSpec s = paper_a2(3, 3, 11.0);
  Rk4Integrator rk4, ref;
  MultipleShootingNlp nlp(s, rk4);
  const VectorXd w = near_guess(nlp, 9);
  const VectorXd c = eval_c(nlp, w);
  const RobotDynamics loaded(s.robot, true), unloaded(s.robot, false);
  for (int i = 0; i < 6; ++i) {
    const Vec6 x = w.segment<6>(nlp.x_index(i)), x1 = w.segment<6>(nlp.x_index(i + 1));
    const Vec3 u = w.segment<3>(nlp.u_index(i));
    const bool is_loaded = i < 3;
    Vec6 phi_l, phi_u;
    ref.step(loaded, x, u, 0.025, phi_l, nullptr);
    ref.step(unloaded, x, u, 0.025, phi_u, nullptr);
    const Vec6 expect = x1 - (is_loaded ? phi_l : phi_u);
    EXPECT_LT((c.segment<6>(8 * i) - expect).norm(), 1e-12) << "interval " << i;
    EXPECT_GT((phi_l - phi_u).norm(), 1e-4) << "the two models must differ for the test to mean anything";
    const Vec2 b = balance_margins<double>(s.robot, x, u, is_loaded);
    const Vec2 b_other = balance_margins<double>(s.robot, x, u, !is_loaded);
    EXPECT_LT((c.segment<2>(8 * i + 6) - b).norm(), 1e-12) << "knot " << i;
    EXPECT_GT((b - b_other).norm(), 0.1);
  }
  EXPECT_NEAR(c(48), ballistic_residual<double>(s.robot, w.segment<6>(nlp.x_index(3)).eval(), 11.0), 1e-12);
  EXPECT_EQ(c.segment<3>(49), w.segment<3>(nlp.x_index(6) + 3));
}

TEST(Transcription, CachedValuesEqualFreshOnes) {
  const OcpSpec s = paper_a2(3, 3, 11.0);
  Rk4Integrator rk4a, rk4b;
  MultipleShootingNlp a(s, rk4a);
  const VectorXd w1 = near_guess(a, 11);
  VectorXd w2 = w1;
  w2.segment<9>(a.x_index(2)) += random_vector(9, 12, 0.05);  // interval 2 (and the defect row of 1) changes
  // a sees w1 then w2 in mixed order; b sees only w2.
  eval_c(a, w1);
  dense_jacobian(a, w1);
  const VectorXd c_a = eval_c(a, w2);
  const MatrixXd J_a = dense_jacobian(a, w2);
  const VectorXd c_a2 = eval_c(a, w2);
  MultipleShootingNlp b(s, rk4b);
  const MatrixXd J_b = dense_jacobian(b, w2);
  const VectorXd c_b = eval_c(b, w2);
  EXPECT_EQ(c_a, c_b);
  EXPECT_EQ(c_a2, c_b);
  EXPECT_EQ(J_a, J_b);
  EXPECT_NE(c_a, eval_c(a, w1));
  // Back at w2 only interval 2 (moved since) is integrated again, and constraints() after
  // jacobian_values() at the same point integrates nothing.
  rk4a.reset_stats();
  dense_jacobian(a, w2);
  EXPECT_EQ(rk4a.stats().sens_evals, 1);
  eval_c(a, w2);
  EXPECT_EQ(rk4a.stats().rhs_evals, 0);
  a.invalidate_cache();
  eval_c(a, w2);
  EXPECT_EQ(rk4a.stats().rhs_evals, 6 * 4);
}

TEST(Transcription, PackUnpackRoundTrip) {
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(paper_a2(), rk4);
  const VectorXd w = near_guess(nlp, 13);
  const Trajectory tr = nlp.unpack(w);
  ASSERT_EQ(tr.t.size(), 91u);
  ASSERT_EQ(tr.x.size(), 91u);
  ASSERT_EQ(tr.u.size(), 90u);
  EXPECT_DOUBLE_EQ(tr.t[0], 0.0);
  EXPECT_NEAR(tr.t[40], 1.0, 1e-12);   // T_t
  EXPECT_NEAR(tr.t[90], 2.25, 1e-12);  // T_t + T_s
  EXPECT_EQ(tr.x[40], w.segment<6>(360));
  EXPECT_EQ(tr.u[89], w.segment<3>(807));
  EXPECT_EQ(nlp.pack(tr), w);
  Trajectory bad = tr;
  bad.u.pop_back();
  EXPECT_THROW(nlp.pack(bad), std::invalid_argument);
  EXPECT_THROW(nlp.unpack(VectorXd::Zero(10)), std::invalid_argument);
}

std::string spec_error(const OcpSpec& s) {
  Rk4Integrator rk4;
  try {
    MultipleShootingNlp nlp(s, rk4);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Transcription, RejectsInconsistentSpecs) {
  OcpSpec s = paper_a2(3, 3);
  EXPECT_EQ(spec_error(s), "");
  s.release_knot = 7;
  EXPECT_EQ(spec_error(s), "OcpSpec (26): release_knot: must lie in [0, 6] (got 7)");
  s = paper_a2(3, 3);
  s.bounds.x_min(1) = 3.0;
  EXPECT_EQ(spec_error(s), "OcpSpec (26): bounds.x[1]: need x_min <= x_max");
  s = paper_a2(3, 3);
  s.phases[1].delta = 0;
  EXPECT_EQ(spec_error(s), "OcpSpec (26): phases.stopping.delta: must be finite and > 0 (got 0)");
  s = paper_a2(3, 3);
  std::swap(s.phases[0], s.phases[1]);
  EXPECT_EQ(spec_error(s),
            "OcpSpec (26): phases.throwing.loaded: a loaded phase after an unloaded one (the payload is released once)");
  s = paper_a2(3, 3);
  s.x_final = Vec6::Zero();
  EXPECT_EQ(spec_error(s),
            "OcpSpec (26): zero_final_velocity: redundant with a fixed x_final (its rows would have an empty Jacobian)");
}

// An integrator without second derivatives (as CVODES): exact Hessians are refused, the pattern stays.
class FirstOrderOnly final : public Integrator {
 public:
  std::string name() const override { return "first-order"; }
  bool has_second_derivatives() const override { return false; }
  void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
            Mat69* jac) override {
    inner_.step(f, x, u, delta, x_next, jac);
  }
  void step_hessian(const ContinuousDynamics&, const Vec6&, const Vec3&, double, const Vec6&, Mat9&) override {
    throw std::logic_error("first-order: no second derivatives");
  }

 private:
  Rk4Integrator inner_;
};

// An RK4 that, when told to, scribbles on x_next and then fails (as a failed CVODES step may).
class FailingRk4 final : public Integrator {
 public:
  bool fail = false;
  std::string name() const override { return "failing-rk4"; }
  bool has_second_derivatives() const override { return true; }
  void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
            Mat69* jac) override {
    if (fail) {
      x_next.setConstant(1e300);
      throw std::runtime_error("failing-rk4: integration failed");
    }
    inner_.step(f, x, u, delta, x_next, jac);
  }
  void step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, const Vec6& mu,
                    Mat9& H) override {
    if (fail) throw std::runtime_error("failing-rk4: integration failed");
    inner_.step_hessian(f, x, u, delta, mu, H);
  }

 private:
  Rk4Integrator inner_;
};

TEST(Transcription, FailedIntegrationLeavesNoStaleCache) {
  FailingRk4 integ;
  MultipleShootingNlp nlp(paper_a2(3, 3), integ);
  const VectorXd w = near_guess(nlp, 15);
  const VectorXd c = eval_c(nlp, w);
  integ.fail = true;
  VectorXd v(nlp.jacobian_sparsity().nnz());
  EXPECT_THROW(nlp.jacobian_values(w, v), std::runtime_error);
  integ.fail = false;
  EXPECT_EQ(eval_c(nlp, w), c);
}

TEST(Transcription, HessianAfterAFailedEvaluationEqualsAFreshNlps) {
  // hessian_values() queues the intervals' parts and then evaluates them: a call that throws on the way must
  // leave nothing that the next call adds into its blocks (the knots' balance parts are queued before the
  // flows' Hessians, which fail here). One phase of 4 intervals: a stale balance job and the new one of the
  // same knot would share a batch.
  FailingRk4 failing;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(paper_a2(4, 0), failing), fresh(paper_a2(4, 0), rk4);
  const VectorXd w1 = near_guess(nlp, 4), w2 = near_guess(nlp, 7);
  const VectorXd lambda = random_vector(nlp.num_constraints(), 5, 2.0);
  VectorXd v(nlp.hessian_sparsity().nnz()), vf(v.size());
  failing.fail = true;
  EXPECT_THROW(nlp.hessian_values(w1, 0.5, lambda, v), std::runtime_error);
  failing.fail = false;
  nlp.hessian_values(w2, 0.5, lambda, v);
  fresh.hessian_values(w2, 0.5, lambda, vf);
  EXPECT_EQ((v - vf).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(vf.cwiseAbs().maxCoeff(), 1.0);
}

TEST(Transcription, NoExactHessianWithoutSecondDerivatives) {
  FirstOrderOnly integ;
  MultipleShootingNlp nlp(paper_a2(3, 3), integ);
  EXPECT_FALSE(nlp.has_exact_hessian());
  EXPECT_EQ(nlp.hessian_sparsity().nnz(), 6 * 45 + 21);
  const VectorXd w = near_guess(nlp, 14);
  VectorXd v(nlp.hessian_sparsity().nnz());
  EXPECT_THROW(nlp.hessian_values(w, 1.0, VectorXd::Ones(nlp.num_constraints()), v), std::logic_error);
  check_jacobian(nlp, w, 1e-6);
}

// ---- the state box and balance at sub-points inside each interval (constraints_at_subpoints) ----

// Every entry of J and H against finite differences with P sub-points, with and without balance and end
// rows: the sub-point rows are compositions s_ij(z_i) and b(s_ij(z_i), u_i), each derivative by the chain rule.
TEST(TranscriptionSubpoints, ExhaustiveDerivatives) {
  std::vector<SmallCase> cases;
  for (SmallCase sc : small_cases()) {
    if (sc.name != "(26) 3+3" && sc.name != "(18) 3") continue;
    sc.spec.constraints_at_subpoints = 2;
    cases.push_back({sc.name + " with 2 sub-points", sc.spec});
  }
  OcpSpec both = paper_a2(2, 2, 11.0);
  both.constraints_at_subpoints = 1;
  both.constraints_at_interval_end = true;
  cases.push_back({"(26) 2+2 with 1 sub-point and end rows", both});
  ASSERT_EQ(cases.size(), 3u);
  for (const SmallCase& sc : cases) {
    SCOPED_TRACE(sc.name);
    Rk4Integrator rk4(2);
    MultipleShootingNlp nlp(sc.spec, rk4);
    const VectorXd w = near_guess(nlp, 31);
    const VectorXd lambda = random_vector(nlp.num_constraints(), 32, 3.0);
    check_jacobian(nlp, w, 1e-6);
    check_hessian(nlp, w, 1.3, lambda, 1e-6);
  }
}

// Rows, values, bounds and patterns: s_ij is the integrator's flow of interval i over j delta / (P + 1)
// from (x_i, u_i), boxed on the velocity components with a finite bound (all 3 here; no position rows).
TEST(TranscriptionSubpoints, RowsAreTheFlowAtTheSubpoints) {
  OcpSpec s = paper_a2(3, 3, 11.0);
  s.constraints_at_subpoints = 2;
  Rk4Integrator rk4(2);
  MultipleShootingNlp nlp(s, rk4);
  // Per interval 6 defect + 2 balance rows, then 2 sub-points of 3 box + 2 balance rows.
  const int per = 8 + 2 * 5;
  EXPECT_EQ(nlp.num_constraints(), 6 * per + 1 + 3);
  EXPECT_EQ(nlp.jacobian_sparsity().nnz(), 6 * (78 + 2 * 5 * 9) + 9);
  EXPECT_EQ(nlp.hessian_sparsity().nnz(), 6 * 45 + 21);  // no new entry: all in knot i's block
  const VectorXd w = near_guess(nlp, 33);
  const VectorXd c = eval_c(nlp, w);
  VectorXd wl(nlp.num_variables()), wu(nlp.num_variables()), gl(nlp.num_constraints()), gu(nlp.num_constraints());
  nlp.bounds(wl, wu, gl, gu);
  Rk4Integrator ref(2);
  for (int i = 0; i < 6; ++i)
    for (int j = 1; j <= 2; ++j) {
      const Vec6 x = w.segment<6>(nlp.x_index(i));
      const Vec3 u = w.segment<3>(nlp.u_index(i));
      const bool is_loaded = i < 3;
      Vec6 sij;
      ref.step(is_loaded ? RobotDynamics(s.robot, true) : RobotDynamics(s.robot, false), x, u, 0.025 * j / 3, sij,
               nullptr);
      const int r0 = per * i + 8 + 5 * (j - 1);
      EXPECT_LT((c.segment<3>(r0) - sij.tail<3>()).norm(), 1e-14) << i << " " << j;
      EXPECT_LT((c.segment<2>(r0 + 3) - balance_margins<double>(s.robot, sij, u, is_loaded)).norm(), 1e-12);
      EXPECT_GT((sij - x).norm(), 1e-3);  // a point inside the interval, not the knot
      EXPECT_EQ(Vec3(gl.segment<3>(r0)), s.bounds.x_min.tail<3>());
      EXPECT_EQ(Vec3(gu.segment<3>(r0)), s.bounds.x_max.tail<3>());
      EXPECT_EQ(gl.segment<2>(r0 + 3), Vec2::Zero());
      EXPECT_EQ(gu.segment<2>(r0 + 3), Vec2::Constant(kInf));
    }
  // Balance off: the box rows only; an unbounded velocity gets no row.
  s.balance = false;
  s.bounds.x_min(3) = -kInf;
  s.bounds.x_max(3) = kInf;
  EXPECT_EQ(MultipleShootingNlp(s, rk4).num_constraints(), 6 * (6 + 2 * 2) + 1 + 3);
  s.constraints_at_subpoints = -1;
  try {
    MultipleShootingNlp bad(s, rk4);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "OcpSpec (26): constraints_at_subpoints: must lie in [0, 64] (got -1)");
  }
}

// The sub-point rows only add rows: with zero multipliers on them the NLP's values and Hessian are those
// of the NLP without them.
TEST(TranscriptionSubpoints, OnlyAddRows) {
  OcpSpec s = paper_a2(3, 3, 11.0);
  Rk4Integrator rk4a, rk4b;
  MultipleShootingNlp off(s, rk4a);
  s.constraints_at_subpoints = 1;
  MultipleShootingNlp on(s, rk4b);
  const VectorXd w = near_guess(off, 34);
  const VectorXd c_off = eval_c(off, w), c_on = eval_c(on, w);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(c_on.segment<8>(13 * i), c_off.segment<8>(8 * i)) << i;
  EXPECT_EQ(c_on.tail<4>(), c_off.tail<4>());
  VectorXd l_off = random_vector(off.num_constraints(), 35, 2.0), l_on = VectorXd::Zero(on.num_constraints());
  for (int i = 0; i < 6; ++i) l_on.segment<8>(13 * i) = l_off.segment<8>(8 * i);
  l_on.tail<4>() = l_off.tail<4>();
  EXPECT_EQ(dense_hessian(on, w, 0.8, l_on), dense_hessian(off, w, 0.8, l_off));
}

}  // namespace
}  // namespace tb::test_transcription
