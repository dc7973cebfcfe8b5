// The model's tapes (problem/model/tape.hpp) and what is computed on them, against the kept reference, forward AD
// (AD1, the second-order HyperDual AD2): phi's and the balance margins' Jacobians and weighted Hessians, the RK4
// step's Jacobian and Hessian (Rk4Derivatives::tape against forward_ad), and the NLP's J and Lagrangian Hessian
// (tape against set_reference_derivatives + forward_ad), all to 1e-12 relative; the tape RK4 step also against
// central differences. The batched value sweeps (TapeEval::values_batch, Rk4Integrator::step_values) equal the
// single ones to the bit. And the structure the tape finds: x_b dead, xd_b linear in phi, 7 lanes.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "integrators/rk4.hpp"
#include "problem/model/model.hpp"
#include "problem/ocp/robot_dynamics.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"
#include "tests/derivative_check.hpp"
#include "tests/problem/nlp_points.hpp"
#include "tests/problem/test_model_fixtures.hpp"

namespace tb {
namespace test_tape {

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace dc = derivative_check;

// Largest |A - B| relative to max(|B(i, j)|, 1e-2 * B's largest |entry|): relative on every entry of at least
// 1 % of the largest. A smaller entry is a cancellation residue of terms of the largest's size, with a
// roundoff of ~1e-16 x the largest in any summation order; 1e-12 of the floor still bounds it at 100 x that.
double relative_difference(const MatrixXd& A, const MatrixXd& B) {
  const double scale = std::max(B.cwiseAbs().maxCoeff(), 1e-300);
  double worst = 0;
  for (int i = 0; i < A.rows(); ++i)
    for (int j = 0; j < A.cols(); ++j)
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / std::max(std::abs(B(i, j)), 1e-2 * scale));
  return worst;
}

constexpr double kTol = 1e-12;

// Random stages z = (x, u) within the paper's ranges (angles within a turn, rates of a throw, torques).
// A double's bits: equal bits, not only equal values (+0.0 == -0.0).
std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

std::vector<Vec9> random_stages(unsigned seed, int count) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Vec9> out;
  for (int k = 0; k < count; ++k) {
    Vec9 z;
    z << 10 * U(gen), 3 * U(gen), 3 * U(gen), 2 * U(gen), 6 * U(gen), 6 * U(gen), 30 * U(gen), 200 * U(gen),
        200 * U(gen);
    out.push_back(z);
  }
  return out;
}

std::vector<RobotParams> robots() { return {paper_robot(), test::generic_robot()}; }

TEST(ModelTape, FindsTheModelsStructure) {
  for (const RobotParams& p : robots())
    for (bool loaded : {true, false}) {
      const Tape phi = record_state_derivative_tape(p, loaded);
      EXPECT_EQ(phi.num_inputs(), 9);
      EXPECT_EQ(phi.num_outputs(), 6);
      // phi does not depend on x_b; xd_b enters only as the first component of qd_r (eq. 5).
      EXPECT_EQ(phi.input_class(0), Tape::InputClass::Dead);
      EXPECT_EQ(phi.input_class(3), Tape::InputClass::Linear);
      EXPECT_EQ(phi.num_lanes(), 7);
      for (int i : {1, 2, 4, 5, 6, 7, 8}) EXPECT_EQ(phi.input_class(i), Tape::InputClass::Lane) << i;
      const Tape b = record_balance_tape(p, loaded);
      EXPECT_EQ(b.input_class(0), Tape::InputClass::Dead);
      EXPECT_EQ(b.input_class(3), Tape::InputClass::Dead);
      EXPECT_EQ(b.num_lanes(), 7);
      EXPECT_LT(phi.num_nodes(), 1500);
    }
}

TEST(ModelTape, PhiAndBalanceDerivativesEqualForwardAd) {
  TapeEval ev;
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (const RobotParams& p : robots())
    for (bool loaded : {true, false}) {
      const Tape phi = record_state_derivative_tape(p, loaded), bal = record_balance_tape(p, loaded);
      for (const Vec9& z : random_stages(loaded ? 1 : 2, 6)) {
        const VecS<AD2, kNz> za = seed_ad2(z);
        const VecS<AD2, kNx> x = za.head<kNx>();
        const VecS<AD2, kNu> u = za.tail<kNu>();
        const VecS<AD2, kNx> f = state_derivative<AD2>(p, x, u, loaded);
        const V2<AD2> b = balance_margins<AD2>(p, x, u, loaded);
        Vec6 w;
        for (int i = 0; i < 6; ++i) w(i) = U(gen);
        const Vec2 l(U(gen), U(gen));
        MatrixXd Jr(6, 9), Hr = MatrixXd::Zero(9, 9), Jb(2, 9), Hb = MatrixXd::Zero(9, 9);
        for (int i = 0; i < 6; ++i) {
          Jr.row(i) = gradient_of(f(i)).transpose();
          Hr += w(i) * hessian_of(f(i));
        }
        for (int i = 0; i < 2; ++i) {
          Jb.row(i) = gradient_of(b(i)).transpose();
          Hb += l(i) * hessian_of(b(i));
        }
        Mat69 J;
        Mat9 H = Mat9::Zero();
        ev.forward(phi, z.data());
        for (int i = 0; i < 6; ++i) EXPECT_NEAR(ev.value(i), f(i).v, 1e-12 * (1 + std::abs(f(i).v)));
        ev.jacobian(J);
        ev.add_hessian(w.data(), 1.0, H);
        EXPECT_LT(relative_difference(J, Jr), kTol);
        EXPECT_LT(relative_difference(H, Hr), kTol);
        Eigen::Matrix<double, 2, 9> Jt;
        Mat9 Ht = Mat9::Zero();
        ev.forward(bal, z.data());
        ev.jacobian(Jt);
        ev.add_hessian(l.data(), 1.0, Ht);
        EXPECT_LT(relative_difference(Jt, Jb), kTol);
        EXPECT_LT(relative_difference(Ht, Hb), kTol);
        // u enters phi and b affinely (eqs. 5-6): the u-u blocks vanish exactly.
        EXPECT_EQ((H.bottomRightCorner<3, 3>().cwiseAbs().maxCoeff()), 0.0);
        EXPECT_EQ((Ht.bottomRightCorner<3, 3>().cwiseAbs().maxCoeff()), 0.0);
      }
    }
}

// The batched sweeps take the same operations per point as the single ones: equal to the bit, at batch sizes
// below, at and above the batches' chunk of 16 points.
TEST(ModelTape, BatchedSweepsEqualSingleSweepsToTheBit) {
  EXPECT_THROW(TapeEval().forward_batch(record_balance_tape(paper_robot(), true), nullptr, TapeEval::kBatchChunk + 1),
               std::invalid_argument);
  TapeEval ev, evb;
  for (const RobotParams& p : robots())
    for (bool loaded : {true, false})
      for (const Tape& tape : {record_state_derivative_tape(p, loaded), record_balance_tape(p, loaded)})
        for (int count : {1, 7, 40}) {
          const std::vector<Vec9> zs = random_stages(100 + count, count);
          std::vector<double> Z(kNz * count), out(tape.num_outputs() * count);
          for (int q = 0; q < count; ++q)
            for (int i = 0; i < kNz; ++i) Z[i * count + q] = zs[q](i);
          evb.values_batch(tape, Z.data(), count, out.data());
          for (int q = 0; q < count; ++q) {
            ev.values(tape, zs[q].data());
            for (int o = 0; o < tape.num_outputs(); ++o) EXPECT_EQ(out[o * count + q], ev.value(o)) << q << " " << o;
          }
          // values and Jacobians of forward_batch (at most kBatchChunk points) against forward()
          const int fc = std::min(count, TapeEval::kBatchChunk);
          std::vector<double> Zf(kNz * fc);
          for (int q = 0; q < fc; ++q)
            for (int i = 0; i < kNz; ++i) Zf[i * fc + q] = zs[q](i);
          evb.forward_batch(tape, Zf.data(), fc);
          // lane Hessians of forward_batch's points against lane_hessian(): random weights, with point 0's all
          // zero and every third point's first weight zero (the terms lane_hessian() skips)
          constexpr int kL = Tape::kMaxLanes;
          std::mt19937 gen(300 + count);
          std::uniform_real_distribution<double> U(-2.0, 2.0);
          const int no = tape.num_outputs();
          std::vector<double> wts(no * fc), Wb(kL * kL * fc);
          for (int q = 0; q < fc; ++q)
            for (int o = 0; o < no; ++o) wts[o * fc + q] = q == 0 || (o == 0 && q % 3 == 1) ? 0.0 : U(gen);
          evb.lane_hessian_batch(wts.data(), Wb.data());
          for (int q = 0; q < fc; ++q) {
            ev.forward(tape, zs[q].data());
            MatrixXd Jb(tape.num_outputs(), kNz), Js(tape.num_outputs(), kNz);
            evb.batch_jacobian(q, Jb);
            ev.jacobian(Js);
            for (int o = 0; o < tape.num_outputs(); ++o) {
              EXPECT_EQ(evb.batch_value(o, q), ev.value(o)) << q << " " << o;
              for (int c = 0; c < kNz; ++c) EXPECT_EQ(Jb(o, c), Js(o, c)) << q << " " << o << " " << c;
            }
            std::vector<double> wq(no), Ws(kL * kL);
            for (int o = 0; o < no; ++o) wq[o] = wts[o * fc + q];
            ev.lane_hessian(wq.data(), Ws.data());
            double largest = 0;
            for (int l = 0; l < kL * kL; ++l) {
              EXPECT_EQ(bits(Wb[q * kL * kL + l]), bits(Ws[l])) << "point " << q << " entry " << l;
              largest = std::max(largest, std::abs(Ws[l]));
            }
            if (q > 0) {  // a real Hessian, not zeros on both sides
              EXPECT_GT(largest, 0.0) << "point " << q;
            }
          }
        }
}

TEST(ModelTape, Rk4BatchedStepsEqualStepToTheBit) {
  const RobotParams p = paper_robot();
  for (bool loaded : {true, false}) {
    const RobotDynamics f(p, loaded);
    for (int M : {1, 2, 3})  // 2: the largest M whose stages' sweeps are all kept; 3: swept again
      for (Rk4Derivatives how : {Rk4Derivatives::tape, Rk4Derivatives::forward_ad})
        for (int count : {1, 16, 37}) {
          Rk4Integrator batched(M, how), single(M, how);
          const std::vector<Vec9> zs = random_stages(200 + count, count);
          std::vector<Vec6> x(count), xn(count);
          std::vector<Vec3> u(count);
          for (int q = 0; q < count; ++q) x[q] = zs[q].head<6>(), u[q] = zs[q].tail<3>();
          batched.step_values(f, count, x.data(), u.data(), 0.025, xn.data());
          std::vector<Vec6> xj(count);
          std::vector<Mat69> J(count);
          batched.step_jacobians(f, count, x.data(), u.data(), 0.025, xj.data(), J.data());
          for (int q = 0; q < count; ++q) {
            Vec6 one, onej;
            Mat69 Jone;
            single.step(f, x[q], u[q], 0.025, one, nullptr);
            single.step(f, x[q], u[q], 0.025, onej, &Jone);
            for (int i = 0; i < kNx; ++i) {
              EXPECT_EQ(xn[q](i), one(i)) << "M " << M << " step " << q << " row " << i;
              EXPECT_EQ(xj[q](i), onej(i)) << "M " << M << " step " << q << " row " << i;
              for (int c = 0; c < kNz; ++c) EXPECT_EQ(J[q](i, c), Jone(i, c)) << "M " << M << " step " << q;
            }
          }
          // the weighted Hessians, step 1's weights zero
          std::vector<Vec6> mu(count);
          std::vector<Mat9> Hb(count);
          std::mt19937 gen(400 + count);
          std::uniform_real_distribution<double> U(-2.0, 2.0);
          for (int q = 0; q < count; ++q)
            for (int i = 0; i < kNx; ++i) mu[q](i) = q == 1 ? 0.0 : U(gen);
          batched.step_hessians(f, count, x.data(), u.data(), 0.025, mu.data(), Hb.data());
          for (int q = 0; q < count; ++q) {
            Mat9 Hs;
            single.step_hessian(f, x[q], u[q], 0.025, mu[q], Hs);
            for (int r = 0; r < kNz; ++r)
              for (int c = 0; c < kNz; ++c) EXPECT_EQ(bits(Hb[q](r, c)), bits(Hs(r, c))) << "M " << M << " step " << q;
            if (q != 1) {
              EXPECT_GT(Hs.cwiseAbs().maxCoeff(), 0.0) << "M " << M << " step " << q;
            }
          }
          EXPECT_EQ(batched.stats().rhs_evals, single.stats().rhs_evals);
          EXPECT_EQ(batched.stats().sens_evals, single.stats().sens_evals);
        }
  }
}

TEST(ModelTape, Rk4StepEqualsForwardAdAndCentralDifferences) {
  const RobotParams p = paper_robot();
  std::mt19937 gen(9);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (bool loaded : {true, false}) {
    const RobotDynamics f(p, loaded);
    for (int M : {1, 3}) {
      Rk4Integrator fast(M), ref(M, Rk4Derivatives::forward_ad);
      for (const Vec9& z : random_stages(M + (loaded ? 10 : 20), 3)) {
        const Vec6 x = z.head<6>();
        const Vec3 u = z.tail<3>();
        Vec6 mu;
        for (int i = 0; i < 6; ++i) mu(i) = U(gen);
        Vec6 xa, xb;
        Mat69 Ja, Jb;
        Mat9 Ha, Hb;
        fast.step(f, x, u, 0.025, xa, &Ja);
        ref.step(f, x, u, 0.025, xb, &Jb);
        fast.step_hessian(f, x, u, 0.025, mu, Ha);
        ref.step_hessian(f, x, u, 0.025, mu, Hb);
        EXPECT_LT(relative_difference(xa, xb), kTol);
        EXPECT_LT(relative_difference(Ja, Jb), kTol);
        EXPECT_LT(relative_difference(Ha, Hb), kTol) << "M " << M << "\n" << Ha << "\n\n" << Hb;
      }
    }
    // The tape step's own derivatives against Richardson central differences of the double step.
    Rk4Integrator fast(2);
    const Vec9 z = random_stages(31, 1)[0];
    const Vec6 mu(0.3, -0.7, 1.1, 0.4, -0.9, 0.6);
    auto phi = [&](const VectorXd& v) {
      Vec6 xn;
      fast.step(f, v.head<6>(), v.tail<3>(), 0.025, xn, nullptr);
      return VectorXd(xn);
    };
    auto grad = [&](const VectorXd& v) {
      Vec6 xn;
      Mat69 J;
      fast.step(f, v.head<6>(), v.tail<3>(), 0.025, xn, &J);
      return VectorXd(J.transpose() * mu);
    };
    Vec6 xn;
    Mat69 J;
    Mat9 H;
    fast.step(f, z.head<6>(), z.tail<3>(), 0.025, xn, &J);
    fast.step_hessian(f, z.head<6>(), z.tail<3>(), 0.025, mu, H);
    auto all = [](int, int) { return true; };
    const dc::Report rj = dc::check_dense(phi, z, J, all);
    EXPECT_LT(rj.worst, 1e-6) << rj.describe();
    const dc::Report rh = dc::check_dense(grad, z, H, all);
    EXPECT_LT(rh.worst, 1e-6) << rh.describe();
  }
}

// The whole NLP (26) on a coarse grid (delta = 0.25 s, with balance, end and sub-point rows where the
// scenario has them: paper-a2 the knot rows only, aggressive-c1-s2 also the interval-end rows at Phi_i and 7
// sub-points, 2 RK4 substeps), near its guess: tape against the reference.
TEST(ModelTape, NlpJacobianAndHessianEqualTheReference) {
  for (const char* name : {"paper-a2", "aggressive-c1-s2"}) {
    SCOPED_TRACE(name);
    Scenario s = load_scenario(name);
    s.delta = 0.25;
    EXPECT_EQ(s.constraints_at_interval_end, std::string(name) == "aggressive-c1-s2");
    const int substeps = s.integrator_options.rk4_substeps;
    Rk4Integrator fast(substeps), ref(substeps, Rk4Derivatives::forward_ad);
    MultipleShootingNlp a(make_ocp_26(s), fast), b(make_ocp_26(s), ref);
    b.set_reference_derivatives(true);
    const int m = a.num_constraints();
    for (unsigned seed : {4u, 8u}) {
      const VectorXd w = test_points::near_guess(a, seed);
      VectorXd ca(m), cb(m), ja(a.jacobian_sparsity().nnz()), jb(ja.size()), ha(a.hessian_sparsity().nnz()),
          hb(ha.size());
      a.constraints(w, ca);
      b.constraints(w, cb);
      a.jacobian_values(w, ja);
      b.jacobian_values(w, jb);
      std::mt19937 gen(seed);
      std::uniform_real_distribution<double> U(-2.0, 2.0);
      VectorXd lambda(m);
      for (int i = 0; i < m; ++i) lambda(i) = U(gen);
      a.hessian_values(w, 0.8, lambda, ha);
      b.hessian_values(w, 0.8, lambda, hb);
      EXPECT_LT(relative_difference(ca, cb), kTol);
      // entry by entry, each relative to the largest entry of its block row is what relative_difference does
      // for a whole vector; the Jacobian's rows are of very different sizes, so judge each entry by itself
      double worst_j = 0, worst_h = 0;
      for (int e = 0; e < ja.size(); ++e)
        worst_j = std::max(worst_j, std::abs(ja(e) - jb(e)) / std::max(std::abs(jb(e)), 1e-9));
      for (int e = 0; e < ha.size(); ++e)
        worst_h = std::max(worst_h, std::abs(ha(e) - hb(e)) / std::max(std::abs(hb(e)), 1e-9));
      EXPECT_LT(worst_j, 1e-10);
      EXPECT_LT(worst_h, 1e-10);
      EXPECT_LT(relative_difference(ja, jb), kTol);
      EXPECT_LT(relative_difference(ha, hb), kTol);
      std::printf("%s seed %u: J worst entry-relative %.2e, H %.2e\n", name, seed, worst_j, worst_h);
    }
  }
}

TEST(ModelTape, TracedOperationOutsideARecordingThrows) {
  const Trace a(1.0, 0);  // pretends to be a node
  EXPECT_THROW(a * a, std::logic_error);
  // constants fold without a tape
  EXPECT_EQ((Trace(2.0) * Trace(3.0)).v, 6.0);
}

}  // namespace test_tape
}  // namespace tb
