#include "integrators/rk4.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>


namespace tb {

Rk4Integrator::Rk4Integrator(int substeps, Rk4Derivatives derivatives) : substeps_(substeps), derivatives_(derivatives) {
  if (substeps < 1) throw std::invalid_argument("rk4 substeps: must be >= 1 (got " + std::to_string(substeps) + ")");
  // Each stage's evaluation is kept for the reverse sweep when there are few (the paper's one step: 4);
  // with many substeps one is reused and the reverse sweep evaluates its stage again (memory: a tape
  // evaluation holds ~20 doubles per node for one point, ~180 for a batch of TapeEval::kBatchChunk points:
  // about 0.2 MB for f's tape, 1.8 MB for the kKeptStages).
  eval_.resize(4 * substeps <= kKeptStages ? 4 * substeps : 1);
  Y_.resize(4 * substeps);
  dY_.resize(4 * substeps);
  F_.resize(4 * substeps);
}

namespace {
constexpr const double (&kC)[4] = kRk4C;
constexpr const double (&kB)[4] = kRk4B;

// dY_s/dz of stage s: [X + c_s h K_{s-1}; 0 I] (X = dx_c/dz; s = 0: [X; 0 I]).
void stage_argument_jacobian(int s, double h, const Mat69& X, const Mat69* K_prev, Mat9& dY) {
  dY.bottomRows<3>().setZero();
  dY.bottomRightCorner<3, 3>().setIdentity();
  if (s == 0)
    dY.topRows<6>() = X;
  else
    dY.topRows<6>() = X + (kC[s] * h) * *K_prev;
}

// dk_s/dz = F dY over F's nonzero columns only: the lanes and the linear inputs' constant entries.
void stage_jacobian(const Tape& tape, const Mat69& F, const Mat9& dY, Mat69& K) {
  const int L = tape.num_lanes();
  Eigen::Matrix<double, kNx, Tape::kMaxLanes> FL = Eigen::Matrix<double, kNx, Tape::kMaxLanes>::Zero();
  Eigen::Matrix<double, Tape::kMaxLanes, kNz> YL = Eigen::Matrix<double, Tape::kMaxLanes, kNz>::Zero();
  for (int l = 0; l < L; ++l) {
    FL.col(l) = F.col(tape.lane_input(l));
    YL.row(l) = dY.row(tape.lane_input(l));
  }
  K.noalias() = FL.lazyProduct(YL);  // fixed sizes: coefficient-wise, not Eigen's blocked GEMM
  for (int i = 0; i < kNz; ++i)
    if (tape.input_class(i) == Tape::InputClass::Linear) K.noalias() += F.col(i) * dY.row(i);
}

// H += P^T W P: stage e's Hessian of a^T f in its lanes (W, row-major, stride Tape::kMaxLanes) carried to z,
// P the lane rows of dY_e/dz (rows past the lanes zero); stage 0's argument is z itself, so P selects the lanes.
void add_stage_hessian(const Tape& tape, int e, const double* W, const Mat9& dY, Mat9& H) {
  constexpr int kL = Tape::kMaxLanes;
  if (e == 0) {
    TapeEval::add_lane_hessian(tape, W, 1.0, H);
    return;
  }
  const Eigen::Map<const Eigen::Matrix<double, kL, kL, Eigen::RowMajor>> Wm(W);
  const int L = tape.num_lanes();
  Eigen::Matrix<double, kL, kNz> P, WP;
  for (int r = 0; r < L; ++r) P.row(r) = dY.row(tape.lane_input(r));
  P.bottomRows(kL - L).setZero();
  WP.noalias() = Wm.lazyProduct(P);
  H.noalias() += P.transpose().lazyProduct(WP);
}
}  // namespace

void Rk4Integrator::tape_value(const Tape& tape, const Vec6& x, const Vec3& u, double delta, Vec6& x_next) {
  const double h = delta / substeps_;
  Vec6 xc = x;
  Vec6 k[4];
  TapeEval& ev = eval_[0];
  for (int sub = 0; sub < substeps_; ++sub) {
    for (int s = 0; s < 4; ++s) {
      Vec9 Y;
      Y.tail<3>() = u;
      if (s == 0)
        Y.head<6>() = xc;
      else
        Y.head<6>() = xc + (kC[s] * h) * k[s - 1];
      ev.values(tape, Y.data());
      for (int i = 0; i < kNx; ++i) k[s](i) = ev.value(i);
    }
    for (int s = 0; s < 4; ++s) xc += (kB[s] * h) * k[s];
  }
  x_next = xc;
}

void Rk4Integrator::batch_workspace() {
  constexpr int kChunk = TapeEval::kBatchChunk;
  Zb_.resize(kNz * kChunk);
  for (auto& k : Kb_) k.resize(kNx * kChunk);
  xb_.resize(kChunk);
  Xb_.resize(kChunk);
  for (auto& K : KJb_) K.resize(kChunk);
}

void Rk4Integrator::batch_stage_arguments(int s, double h, int B, const Vec3* u) {
  // Y = (xc + c_s h k_{s-1}, u), as tape_value() and tape_forward() form it
  const double ch = kC[s] * h;
  for (int p = 0; p < B; ++p) {
    for (int i = 0; i < kNx; ++i) Zb_[i * B + p] = s == 0 ? xb_[p](i) : xb_[p](i) + ch * Kb_[s - 1][i * B + p];
    for (int i = 0; i < kNu; ++i) Zb_[(kNx + i) * B + p] = u[p](i);
  }
}

void Rk4Integrator::step_values(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                                Vec6* x_next) {
  if (derivatives_ != Rk4Derivatives::tape || !f.tape()) {
    Integrator::step_values(f, count, x, u, delta, x_next);
    return;
  }
  const Tape& tape = *f.tape();
  constexpr int kChunk = TapeEval::kBatchChunk;
  const double h = delta / substeps_;
  batch_workspace();
  for (int p0 = 0; p0 < count; p0 += kChunk) {
    const int B = std::min(kChunk, count - p0);
    for (int p = 0; p < B; ++p) xb_[p] = x[p0 + p];
    for (int sub = 0; sub < substeps_; ++sub) {
      for (int s = 0; s < 4; ++s) {
        batch_stage_arguments(s, h, B, u + p0);
        eval_[0].values_batch(tape, Zb_.data(), B, Kb_[s].data());
      }
      for (int s = 0; s < 4; ++s) {
        const double bh = kB[s] * h;
        for (int p = 0; p < B; ++p)
          for (int i = 0; i < kNx; ++i) xb_[p](i) += bh * Kb_[s][i * B + p];
      }
    }
    for (int p = 0; p < B; ++p) x_next[p0 + p] = xb_[p];
  }
  stats_.rhs_evals += 4L * substeps_ * count;
}

void Rk4Integrator::batch_forward(const Tape& tape, double h, int B, const Vec3* u, bool keep) {
  constexpr int kChunk = TapeEval::kBatchChunk;
  Mat9 dY;
  Mat69 F;
  for (int p = 0; p < B; ++p) {
    Xb_[p].setZero();
    Xb_[p].leftCols<6>().setIdentity();
  }
  for (int sub = 0; sub < substeps_; ++sub) {
    for (int s = 0; s < 4; ++s) {
      const int e = 4 * sub + s;
      batch_stage_arguments(s, h, B, u);
      TapeEval& ev = eval_[keep && eval_.size() > 1 ? e : 0];
      if (keep && eval_.size() == 1) std::copy_n(Zb_.data(), kNz * B, Zs_.data() + static_cast<std::size_t>(e) * kNz * kChunk);
      ev.forward_batch(tape, Zb_.data(), B);
      for (int p = 0; p < B; ++p) {
        Mat9& dYp = keep ? dYb_[e * kChunk + p] : dY;
        Mat69& Fp = keep ? Fb_[e * kChunk + p] : F;
        for (int i = 0; i < kNx; ++i) Kb_[s][i * B + p] = ev.batch_value(i, p);
        stage_argument_jacobian(s, h, Xb_[p], s > 0 ? &KJb_[s - 1][p] : nullptr, dYp);
        ev.batch_jacobian(p, Fp);
        stage_jacobian(tape, Fp, dYp, KJb_[s][p]);
      }
    }
    for (int s = 0; s < 4; ++s) {
      const double bh = kB[s] * h;
      for (int p = 0; p < B; ++p) {
        for (int i = 0; i < kNx; ++i) xb_[p](i) += bh * Kb_[s][i * B + p];
        Xb_[p] += bh * KJb_[s][p];
      }
    }
  }
}

void Rk4Integrator::step_jacobians(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u,
                                   double delta, Vec6* x_next, Mat69* jac) {
  if (derivatives_ != Rk4Derivatives::tape || !f.tape()) {
    Integrator::step_jacobians(f, count, x, u, delta, x_next, jac);
    return;
  }
  constexpr int kChunk = TapeEval::kBatchChunk;
  batch_workspace();
  for (int p0 = 0; p0 < count; p0 += kChunk) {
    const int B = std::min(kChunk, count - p0);
    for (int p = 0; p < B; ++p) xb_[p] = x[p0 + p];
    batch_forward(*f.tape(), delta / substeps_, B, u + p0, false);
    for (int p = 0; p < B; ++p) {
      x_next[p0 + p] = xb_[p];
      jac[p0 + p] = Xb_[p];
    }
  }
  stats_.sens_evals += count;
}

void Rk4Integrator::step_hessians(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                                  const Vec6* mu, Mat9* H) {
  if (derivatives_ != Rk4Derivatives::tape || !f.tape()) {
    Integrator::step_hessians(f, count, x, u, delta, mu, H);
    return;
  }
  const Tape& tape = *f.tape();
  constexpr int kChunk = TapeEval::kBatchChunk;
  constexpr int kL = Tape::kMaxLanes;
  const int E = 4 * substeps_;
  const double h = delta / substeps_;
  batch_workspace();
  Fb_.resize(static_cast<std::size_t>(E) * kChunk);
  dYb_.resize(static_cast<std::size_t>(E) * kChunk);
  if (eval_.size() == 1) Zs_.resize(static_cast<std::size_t>(E) * kNz * kChunk);
  ab_.resize(kNx * kChunk);
  Wb_.resize(kL * kL * kChunk);
  Vec6 a[4][kChunk], xbar[kChunk], xstart[kChunk];
  for (int p0 = 0; p0 < count; p0 += kChunk) {
    const int B = std::min(kChunk, count - p0);
    for (int p = 0; p < B; ++p) xb_[p] = x[p0 + p];
    batch_forward(tape, h, B, u + p0, true);
    // step_hessian()'s reverse sweep, each stage's lane Hessians for the chunk's B steps at once
    for (int p = 0; p < B; ++p) {
      xbar[p] = mu[p0 + p];
      H[p0 + p].setZero();
    }
    for (int sub = substeps_ - 1; sub >= 0; --sub) {
      for (int p = 0; p < B; ++p) {
        for (int s = 0; s < 4; ++s) a[s][p] = (kB[s] * h) * xbar[p];
        xstart[p] = xbar[p];
      }
      for (int s = 3; s >= 0; --s) {
        const int e = 4 * sub + s;
        for (int p = 0; p < B; ++p) {
          const Vec6 ybar = Fb_[e * kChunk + p].leftCols<6>().transpose() * a[s][p];
          xstart[p] += ybar;
          if (s > 0) a[s - 1][p] += (kC[s] * h) * ybar;
          for (int o = 0; o < kNx; ++o) ab_[o * B + p] = a[s][p](o);
        }
        TapeEval& ev = eval_[eval_.size() > 1 ? e : 0];
        if (eval_.size() == 1) ev.forward_batch(tape, Zs_.data() + static_cast<std::size_t>(e) * kNz * kChunk, B);
        ev.lane_hessian_batch(ab_.data(), Wb_.data());
        for (int p = 0; p < B; ++p) add_stage_hessian(tape, e, Wb_.data() + p * kL * kL, dYb_[e * kChunk + p], H[p0 + p]);
      }
      for (int p = 0; p < B; ++p) xbar[p] = xstart[p];
    }
  }
  stats_.sens_evals += count;
}

void Rk4Integrator::tape_forward(const Tape& tape, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
                                 Mat69* jac) {
  const double h = delta / substeps_;
  Vec6 xc = x;
  Mat69 X = Mat69::Zero();  // d x_c / dz
  X.leftCols<6>().setIdentity();
  Vec6 k[4];
  Mat69 K[4];  // dk_s/dz
  for (int sub = 0; sub < substeps_; ++sub) {
    for (int s = 0; s < 4; ++s) {
      const int e = 4 * sub + s;
      Vec9& Y = Y_[e];
      Mat9& dY = dY_[e];
      Y.tail<3>() = u;
      if (s == 0)
        Y.head<6>() = xc;
      else
        Y.head<6>() = xc + (kC[s] * h) * k[s - 1];
      stage_argument_jacobian(s, h, X, s > 0 ? &K[s - 1] : nullptr, dY);
      TapeEval& ev = eval_[eval_.size() > 1 ? e : 0];
      ev.forward(tape, Y.data());
      for (int i = 0; i < kNx; ++i) k[s](i) = ev.value(i);
      ev.jacobian(F_[e]);
      stage_jacobian(tape, F_[e], dY, K[s]);
    }
    for (int s = 0; s < 4; ++s) {
      xc += (kB[s] * h) * k[s];
      X += (kB[s] * h) * K[s];
    }
  }
  x_next = xc;
  if (jac) *jac = X;
}

void Rk4Integrator::step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
                         Mat69* jac) {
  if (!jac && derivatives_ == Rk4Derivatives::tape && f.tape()) {
    // on the tape too, so that the value equals the one the Jacobian comes with to the bit
    tape_value(*f.tape(), x, u, delta, x_next);
    stats_.rhs_evals += 4 * substeps_;
    return;
  }
  if (!jac) {
    x_next = rk4_flow<double>(f, x, u, delta, substeps_);
    stats_.rhs_evals += 4 * substeps_;
    return;
  }
  if (derivatives_ == Rk4Derivatives::tape && f.tape()) {
    tape_forward(*f.tape(), x, u, delta, x_next, jac);
    stats_.sens_evals += 1;
    return;
  }
  Vec9 z;
  z << x, u;
  const VecS<AD1, kNz> za = seed_ad1(z);
  const VecS<AD1, kNx> xn = rk4_flow<AD1>(f, za.head<kNx>().eval(), za.tail<kNu>().eval(), delta, substeps_);
  for (int i = 0; i < kNx; ++i) {
    x_next(i) = xn(i).value();
    jac->row(i) = xn(i).derivatives().transpose();
  }
  stats_.sens_evals += 1;
}

void Rk4Integrator::step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta,
                                 const Vec6& mu, Mat9& H) {
  if (derivatives_ == Rk4Derivatives::tape && f.tape()) {
    const Tape& tape = *f.tape();
    Vec6 x_next;
    tape_forward(tape, x, u, delta, x_next, nullptr);
    const double h = delta / substeps_;
    double W[Tape::kMaxLanes * Tape::kMaxLanes];
    H.setZero();
    Vec6 xbar = mu;  // adjoint of the substep's end state
    for (int sub = substeps_ - 1; sub >= 0; --sub) {
      Vec6 a[4];  // adjoints of k_s
      for (int s = 0; s < 4; ++s) a[s] = (kB[s] * h) * xbar;
      Vec6 xstart = xbar;  // adjoint of the substep's start state
      for (int s = 3; s >= 0; --s) {
        const int e = 4 * sub + s;
        const Vec6 ybar = F_[e].leftCols<6>().transpose() * a[s];
        xstart += ybar;
        if (s > 0) a[s - 1] += (kC[s] * h) * ybar;
        TapeEval& ev = eval_[eval_.size() > 1 ? e : 0];
        if (eval_.size() == 1) ev.forward(tape, Y_[e].data());
        ev.lane_hessian(a[s].data(), W);
        add_stage_hessian(tape, e, W, dY_[e], H);
      }
      xbar = xstart;
    }
    stats_.sens_evals += 1;
    return;
  }
  Vec9 z;
  z << x, u;
  const VecS<AD2, kNz> za = seed_ad2(z);
  const VecS<AD2, kNx> xn = rk4_flow<AD2>(f, za.head<kNx>().eval(), za.tail<kNu>().eval(), delta, substeps_);
  AD2 s(0.0);
  for (int i = 0; i < kNx; ++i) s += AD2(mu(i)) * xn(i);
  H = hessian_of(s);
  stats_.sens_evals += 1;
}

}  // namespace tb
