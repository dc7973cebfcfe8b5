// The Riccati factorization of the QP's Newton matrix (backends/sqp/sqp_riccati.hpp) against the same
// matrix solved dense (Eigen's LU) and by the sparse LDL^T (SparseKkt): solutions, products and the
// inertia verdict, on random stage QPs (convex and with negative curvature in the reduced space, with
// fixed variables, free rows and extra rows; N = 1 and N = 720) and on the paper-a2 transcription.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "backends/factory/factory.hpp"
#include "backends/sqp/sqp_kkt.hpp"
#include "backends/sqp/sqp_riccati.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"
#include "tests/backends/dense_newton_matrix.hpp"

namespace tb::test_sqp_riccati {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sqp::Inertia;
using sqp::RiccatiKkt;
using sqp::SparseKkt;

// A random stage QP: N stages of (x_k, u_k) (the last without u), dense blocks, np path rows per stage,
// ne extra rows on a few random columns, x_0 fixed, one free path row.
struct StageQp {
  int n = 0, m = 0;
  StageLayout layout;
  Sparsity h, a;
  std::vector<double> hv, av;
  std::vector<char> fixed, free_row;
  VectorXd dx, dy;
  double s = 0.8;

  StageQp(int N, int nx, int nu, int np, int ne, unsigned seed, double curvature = 1.0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(-1, 1);
    layout.stages.resize(N + 1);
    for (int k = 0; k <= N; ++k) {
      StageLayout::Stage& st = layout.stages[k];
      st.x = n;
      st.nx = nx;
      st.u = n + nx;
      st.nu = k < N ? nu : 0;
      n += st.nx + st.nu;
    }
    for (int k = 0; k <= N; ++k) {
      StageLayout::Stage& st = layout.stages[k];
      if (k < N) {
        st.dyn = m;
        st.ndyn = nx;
        m += nx;
      }
      for (int j = 0; j < np; ++j) st.path.push_back(m++);
    }
    for (int q = 0; q < ne; ++q) layout.extra_rows.push_back(m++);
    // Hessian: per stage a dense lower triangle B B^T + 0.1 I, its u block shifted by `curvature` - 1
    for (int k = 0; k <= N; ++k) {
      const StageLayout::Stage& st = layout.stages[k];
      const int nz = st.nx + st.nu;
      MatrixXd B = MatrixXd::NullaryExpr(nz, nz, [&] { return U(rng); });
      MatrixXd Hk = B * B.transpose() / nz + 0.1 * MatrixXd::Identity(nz, nz);
      for (int a = st.nx; a < nz; ++a) Hk(a, a) += curvature - 1.0;
      auto var = [&](int a) { return a < st.nx ? st.x + a : st.u + a - st.nx; };
      for (int c = 0; c < nz; ++c)
        for (int r = c; r < nz; ++r) h.rows.push_back(var(r)), h.cols.push_back(var(c)), hv.push_back(Hk(r, c));
    }
    h.rows.push_back(layout.stages[0].x + 1), h.cols.push_back(layout.stages[0].x + 1), hv.push_back(0.25);  // a duplicate
    // Jacobian: dynamics x_{k+1} - A x - B u (coefficient of x_{k+1} not 1: a row scaling), path rows dense
    for (int k = 0; k <= N; ++k) {
      const StageLayout::Stage& st = layout.stages[k];
      const int nz = st.nx + st.nu;
      auto var = [&](int a) { return a < st.nx ? st.x + a : st.u + a - st.nx; };
      for (int r = 0; r < st.ndyn; ++r) {
        for (int c = 0; c < nz; ++c) a.rows.push_back(st.dyn + r), a.cols.push_back(var(c)), av.push_back(0.5 * U(rng));
        a.rows.push_back(st.dyn + r), a.cols.push_back(layout.stages[k + 1].x + r), av.push_back(1.5 + 0.5 * U(rng));
      }
      for (int row : st.path)
        for (int c = 0; c < nz; ++c) a.rows.push_back(row), a.cols.push_back(var(c)), av.push_back(U(rng));
    }
    std::uniform_int_distribution<int> col(0, n - 1);
    for (int row : layout.extra_rows)
      for (int t = 0; t < 5; ++t) a.rows.push_back(row), a.cols.push_back(col(rng)), av.push_back(U(rng));
    fixed.assign(n, 0);
    for (int i = 0; i < nx / 2; ++i) fixed[i] = 1;  // part of x_0, as x_init fixes it
    free_row.assign(m, 0);
    if (np > 0) free_row[layout.stages[0].path[0]] = 1;
    dx.resize(n);
    for (int i = 0; i < n; ++i) dx(i) = 1e-3 * (1 + U(rng));
    dy.resize(m);
    std::uniform_real_distribution<double> L(-3, 1);
    for (int j = 0; j < m; ++j) dy(j) = std::pow(10.0, L(rng));  // inequality-like: 1e-3 .. 10
    for (int k = 0; k < N; ++k)  // equality-like dynamics: tiny D
      for (int r = 0; r < nx; ++r) dy(layout.stages[k].dyn + r) = 1e-9 * (1 + U(rng) + 1.0);
    for (int row : layout.extra_rows) dy(row) = 1e-8;
  }

  MatrixXd dense() const {
    return test_dense_newton::dense_newton_matrix(n, m, h, hv, s, a, av, dx, dy, fixed, free_row);
  }

  RiccatiKkt riccati() const {
    RiccatiKkt r;
    std::string why;
    EXPECT_TRUE(r.analyze(n, m, h, a, fixed, free_row, layout, &why)) << why;
    r.set_values(hv.data(), s, av.data());
    return r;
  }
};

VectorXd random_rhs(int size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  VectorXd b(size);
  for (int i = 0; i < size; ++i) b(i) = U(rng);
  return b;
}

// K^{-1} b with iterative refinement (as the QP solves): K's condition number reaches 1e9 with the
// tiny D of equality rows, so unrefined solutions of two factorizations agree only to about 1e-7.
VectorXd refined_solve(sqp::KktSolver& k, const VectorXd& dx, const VectorXd& dy, const VectorXd& b) {
  VectorXd x = b, r;
  k.solve(x);
  for (int it = 0; it < 4; ++it) {
    k.multiply(dx, dy, x, r);
    r = b - r;
    k.solve(r);
    x += r;
  }
  return x;
}

bool right_inertia(const MatrixXd& K, int n, int m) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(K, Eigen::EigenvaluesOnly);
  int pos = 0, neg = 0;
  for (int i = 0; i < K.rows(); ++i) (es.eigenvalues()(i) > 0 ? pos : neg)++;
  return pos == n && neg == m;
}

void expect_dense_agreement(const StageQp& q, unsigned seed) {
  RiccatiKkt r = q.riccati();
  Inertia in;
  ASSERT_TRUE(r.factor(q.dx, q.dy, &in));
  const MatrixXd K = q.dense();
  ASSERT_TRUE(right_inertia(K, q.n, q.m));
  EXPECT_EQ(in.positive, q.n);
  EXPECT_EQ(in.negative, q.m);
  const VectorXd b = random_rhs(q.n + q.m, seed);
  const VectorXd x_dense = K.partialPivLu().solve(b);
  const VectorXd x = refined_solve(r, q.dx, q.dy, b);
  EXPECT_LE((x - x_dense).norm(), 1e-9 * x_dense.norm());
  VectorXd y;
  r.multiply(q.dx, q.dy, x, y);
  EXPECT_LE((y - K * x).norm(), 1e-12 * (K * x).norm() + 1e-12);
}

TEST(SqpRiccati, ConvexStagesMatchTheDenseSolve) {
  expect_dense_agreement(StageQp(6, 4, 2, 2, 0, 1), 11);
  expect_dense_agreement(StageQp(5, 3, 2, 3, 3, 2), 12);  // with extra rows
}

TEST(SqpRiccati, OneStage) {
  expect_dense_agreement(StageQp(1, 3, 2, 1, 1, 3), 13);
  expect_dense_agreement(StageQp(1, 6, 3, 0, 0, 4), 14);
}

TEST(SqpRiccati, NegativeCurvatureIsAWrongInertia) {
  // u blocks shifted by -2: the reduced Hessian is indefinite; the dense eigenvalues say so too
  const StageQp q(4, 3, 2, 1, 1, 5, -2.0);
  ASSERT_FALSE(right_inertia(q.dense(), q.n, q.m));
  RiccatiKkt r = q.riccati();
  Inertia in;
  ASSERT_TRUE(r.factor(q.dx, q.dy, &in));
  EXPECT_FALSE(in.positive == q.n && in.negative == q.m);
  // raising dx as the inertia correction does until the dense inertia is right: then Riccati agrees
  VectorXd dx = q.dx;
  StageQp qq = q;
  for (int t = 0; t < 40 && !right_inertia(qq.dense(), q.n, q.m); ++t) qq.dx.array() += 0.25;
  ASSERT_TRUE(right_inertia(qq.dense(), q.n, q.m));
  ASSERT_TRUE(r.factor(qq.dx, qq.dy, &in));
  EXPECT_EQ(in.positive, q.n);
  EXPECT_EQ(in.negative, q.m);
}

TEST(SqpRiccati, InertiaVerdictFollowsTheDenseEigenvalues) {
  // across the curvature where the reduced Hessian turns indefinite, both verdicts agree
  for (double c : {1.0, 0.0, -0.2, -0.5, -1.0, -3.0}) {
    const StageQp q(3, 3, 2, 2, 2, 6, c);
    RiccatiKkt r = q.riccati();
    Inertia in;
    ASSERT_TRUE(r.factor(q.dx, q.dy, &in));
    EXPECT_EQ(in.positive == q.n && in.negative == q.m, right_inertia(q.dense(), q.n, q.m)) << "curvature " << c;
  }
}

// K of x_1 = b u_0 with a tiny D (an equality row: D = 1e-12) and the u_0 curvature -h that only the
// dynamics' P~ b^2 compensates: M_uu = -h + b^2 p / (1 + p D). With h = P~ b^2 -/+ 1e-6 the inertia is
// right / wrong, decided by the dense eigenvalues (the smallest |eigenvalue| is ~1e-6, far above
// eps |K|); the former P~ = D^{-1} - D^{-1} G^{-1} D^{-1} lost eps D^{-1} = 2e-4 to cancellation there.
// (The dual-first LDL, the Cholesky factorization of H + A^T D^{-1} A, loses as much on this K: its
// verdict here is rounding, so it is not asserted.)
TEST(SqpRiccati, TinyDynamicsWeightAtTheInertiaBoundary) {
  StageLayout layout;
  layout.stages.resize(2);
  layout.stages[0].x = 0, layout.stages[0].nx = 1, layout.stages[0].u = 1, layout.stages[0].nu = 1;
  layout.stages[0].dyn = 0, layout.stages[0].ndyn = 1;
  layout.stages[1].x = 2, layout.stages[1].nx = 1, layout.stages[1].u = 3, layout.stages[1].nu = 0;
  const double b = 1.3, p = 0.7, D = 1e-12;
  const double pt = p / (1 + p * D);
  Sparsity h, a;
  h.rows = {0, 1, 2}, h.cols = {0, 1, 2};
  a.rows = {0, 0}, a.cols = {1, 2};
  const std::vector<double> av = {-b, 1.0};
  const VectorXd dx = VectorXd::Zero(3), dy = VectorXd::Constant(1, D);
  for (double margin : {1e-6, -1e-6}) {
    const std::vector<double> hv = {1.0, -(pt * b * b - margin), p};
    MatrixXd K = MatrixXd::Zero(4, 4);
    for (int i = 0; i < 3; ++i) K(i, i) = hv[i];
    K(3, 1) = K(1, 3) = av[0];
    K(3, 2) = K(2, 3) = av[1];
    K(3, 3) = -D;
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(K, Eigen::EigenvaluesOnly);
    const double tol = 4 * 2.2e-16 * es.eigenvalues().cwiseAbs().maxCoeff();
    ASSERT_GT(es.eigenvalues().cwiseAbs().minCoeff(), 1e3 * tol);  // the dense verdict is not rounding
    const bool right = right_inertia(K, 3, 1);
    ASSERT_EQ(right, margin > 0);
    RiccatiKkt r;
    std::string why;
    ASSERT_TRUE(r.analyze(3, 1, h, a, {}, {}, layout, &why)) << why;
    r.set_values(hv.data(), 1.0, av.data());
    Inertia in;
    ASSERT_TRUE(r.factor(dx, dy, &in));
    EXPECT_EQ(in.positive == 3 && in.negative == 1, right) << "margin " << margin;
  }
}

TEST(SqpRiccati, LongHorizonMatchesTheSparseLdl) {
  const StageQp q(720, 6, 3, 2, 4, 7);
  RiccatiKkt r = q.riccati();
  SparseKkt l;
  l.analyze(q.n, q.m, q.h, q.a, q.fixed, q.free_row);
  l.set_values(q.hv.data(), q.s, q.av.data());
  Inertia ri, li;
  ASSERT_TRUE(r.factor(q.dx, q.dy, &ri));
  ASSERT_TRUE(l.factor(q.dx, q.dy, &li));
  EXPECT_EQ(li.positive, q.n);
  EXPECT_EQ(ri.positive, q.n);
  EXPECT_EQ(ri.negative, q.m);
  const VectorXd b = random_rhs(q.n + q.m, 15);
  VectorXd xr = b, xl = b;
  r.solve(xr);
  VectorXd yr;
  r.multiply(q.dx, q.dy, xr, yr);
  EXPECT_LE((yr - b).norm(), 1e-6 * b.norm());  // one solve, no refinement (the LDL's: 3e-7 here)
  xr = refined_solve(r, q.dx, q.dy, b);
  xl = refined_solve(l, q.dx, q.dy, b);
  EXPECT_LE((xr - xl).norm(), 1e-9 * xl.norm());
  VectorXd yl;
  r.multiply(q.dx, q.dy, xr, yr);
  l.multiply(q.dx, q.dy, xr, yl);
  EXPECT_LE((yr - yl).norm(), 1e-13 * yl.norm());
}

TEST(SqpRiccati, RefusesWhatTheRecursionDoesNotCover) {
  StageQp q(3, 2, 1, 1, 0, 8);
  RiccatiKkt r;
  std::string why;
  std::vector<char> free_row = q.free_row;
  free_row[q.layout.stages[1].dyn] = 1;  // a free dynamics row
  EXPECT_FALSE(r.analyze(q.n, q.m, q.h, q.a, q.fixed, free_row, q.layout, &why));
  EXPECT_NE(why.find("is free"), std::string::npos) << why;
  StageLayout l = q.layout;
  l.extra_rows.push_back(l.stages[2].path[0]);
  l.stages[2].path.clear();
  EXPECT_TRUE(r.analyze(q.n, q.m, q.h, q.a, q.fixed, q.free_row, l, &why)) << why;
  EXPECT_EQ(r.num_extra_rows(), 0);  // a path row declared extra is condensed in its stage
  l.stages[2].path.push_back(l.extra_rows.back());
  EXPECT_FALSE(r.analyze(q.n, q.m, q.h, q.a, q.fixed, q.free_row, l, &why));  // listed twice
  EXPECT_NE(why.find("listed twice"), std::string::npos) << why;
}

// The Newton matrix of paper-a2's first QP (coarse grid) at the initial point: both factorizations.
TEST(SqpRiccati, PaperA2TranscriptionMatchesTheSparseLdl) {
  Scenario sc = load_scenario("paper-a2");
  sc.delta = 0.125;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(make_ocp_26(sc), rk4);
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  VectorXd w(n), wl(n), wu(n), gl(m), gu(m);
  nlp.initial_point(w);
  nlp.bounds(wl, wu, gl, gu);
  w += 0.01 * random_rhs(n, 21);
  const VectorXd lambda = random_rhs(m, 22);
  VectorXd jv(nlp.jacobian_sparsity().nnz()), hv(nlp.hessian_sparsity().nnz());
  nlp.jacobian_values(w, jv);
  nlp.hessian_values(w, 1.0, lambda, hv);
  std::vector<char> fixed(n, 0), free_row(m, 0);
  for (int i = 0; i < n; ++i) fixed[i] = wl(i) == wu(i);
  VectorXd dx = VectorXd::Constant(n, 1e-2), dy(m);
  for (int j = 0; j < m; ++j) dy(j) = gl(j) == gu(j) ? 1e-9 : 1e-2 * (2 + lambda(j));
  RiccatiKkt r;
  std::string why;
  ASSERT_TRUE(r.analyze(n, m, nlp.hessian_sparsity(), nlp.jacobian_sparsity(), fixed, free_row, *nlp.stage_layout(), &why)) << why;
  EXPECT_EQ(r.num_extra_rows(), 0);
  SparseKkt l;
  l.analyze(n, m, nlp.hessian_sparsity(), nlp.jacobian_sparsity(), fixed, free_row);
  // raise delta until the LDL's inertia is right (as the QP does), then both must agree on it
  int compared = 0;
  for (double delta : {0.0, 1e-4, 1e-2, 1.0, 1e2}) {
    r.set_values(hv.data(), 1.0, jv.data());
    l.set_values(hv.data(), 1.0, jv.data());
    const VectorXd dxd = dx.array() + delta;
    Inertia ri, li;
    ASSERT_TRUE(r.factor(dxd, dy, &ri));
    ASSERT_TRUE(l.factor(dxd, dy, &li));
    const bool lgood = li.positive == n && li.negative == m;
    EXPECT_EQ(ri.positive == n && ri.negative == m, lgood) << "delta " << delta;
    if (!lgood) continue;
    const VectorXd b = random_rhs(n + m, 23);
    const VectorXd xr = refined_solve(r, dxd, dy, b), xl = refined_solve(l, dxd, dy, b);
    EXPECT_LE((xr - xl).norm(), 1e-9 * xl.norm()) << "delta " << delta;
    ++compared;
  }
  EXPECT_GE(compared, 1);  // at the largest delta at least the Newton matrix has the QP's inertia
}

// The whole SQP on paper-a2 (coarse grid) with either linear solver, chosen by the backend option: the
// same interior-point iterates up to rounding, so the same iterations and objective.
TEST(SqpRiccati, SqpSolvesPaperA2AlikeWithEitherLinearSolver) {
  Scenario sc = load_scenario("paper-a2");
  sc.delta = 0.125;
  Rk4Integrator rk4;
  SolveSummary s[2];
  const char* names[2] = {"riccati", "ldl"};
  for (int i = 0; i < 2; ++i) {
    MultipleShootingNlp nlp(make_ocp_26(sc), rk4);
    SolverOptions o;
    o.backend = {{"qp_linear_solver", names[i]}};
    s[i] = create_solver("sqp")->solve(nlp, o);
    ASSERT_EQ(s[i].status, Termination::kSuccess) << names[i] << ": " << s[i].message;
  }
  EXPECT_NE(s[0].message.find("Riccati 19 stages, 0 extra rows"), std::string::npos) << s[0].message;
  EXPECT_NE(s[1].message.find("LDL nnz(K)"), std::string::npos) << s[1].message;
  EXPECT_EQ(s[0].iterations, s[1].iterations);
  EXPECT_NEAR(s[0].objective, s[1].objective, 1e-8 * std::abs(s[1].objective));
  EXPECT_EQ(create_solver("sqp")->check_options({{"qp_linear_solver", "ldl"}}).at("qp_linear_solver"), "ldl");
  EXPECT_THROW((void)create_solver("sqp")->check_options({{"qp_linear_solver", "lu"}}), std::invalid_argument);
}

// With interval-end rows (at Phi_i, path rows of their stage) the SQP takes the Riccati recursion; the same
// NLP with qp_linear_solver = ldl takes the sparse LDL. Both take the same iterations to the same point.
TEST(SqpRiccati, IntervalEndRowsTakeTheRiccatiRecursion) {
  Scenario sc = load_scenario("paper-a2-torque70");
  ASSERT_TRUE(sc.constraints_at_interval_end);
  sc.delta = 0.125;
  Rk4Integrator rk4;
  MultipleShootingNlp nlp(make_ocp_26(sc), rk4);
  ASSERT_NE(nlp.stage_layout(), nullptr);
  SolverOptions o, o_ldl;
  o.backend = {{"qp_linear_solver", "riccati"}};
  o_ldl.backend = {{"qp_linear_solver", "ldl"}};
  const SolveSummary r = create_solver("sqp")->solve(nlp, o);
  const SolveSummary l = create_solver("sqp")->solve(nlp, o_ldl);
  ASSERT_EQ(r.status, Termination::kSuccess) << r.message;
  ASSERT_EQ(l.status, Termination::kSuccess) << l.message;
  EXPECT_NE(r.message.find("Riccati 19 stages, 0 extra rows"), std::string::npos) << r.message;
  EXPECT_NE(l.message.find("LDL nnz(K)"), std::string::npos) << l.message;
  EXPECT_EQ(r.iterations, l.iterations);
  EXPECT_NEAR(r.objective, l.objective, 1e-8 * std::abs(l.objective));
}

}  // namespace
}  // namespace tb::test_sqp_riccati
