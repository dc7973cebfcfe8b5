// Classic fourth-order Runge-Kutta with M substeps per interval (the paper's phi_{d-t}: one step).
// Derivatives are exact, two ways (Rk4Derivatives): by the chain rule through the stages on f's recorded tape
// (the default), or, the reference kept for the tests and the micro benchmarks, by evaluating the same
// templated flow with AD scalars.
#pragma once

#include <memory>
#include <vector>

#include "integrators/integrator.hpp"

namespace tb {

/// The classic RK4 tableau, written once for the templated flow and the tape path: stage s's argument is
/// y_s = x + c_s h k_{s-1}, the step x + h sum_s b_s k_s.
inline constexpr double kRk4C[4] = {0.0, 0.5, 0.5, 1.0};
inline constexpr double kRk4B[4] = {1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0};

/// RK4 flow of x_dot = f(x, u) over delta with `substeps` equal steps, zero-order-hold u.
template <class S>
VecS<S, kNx> rk4_flow(const ContinuousDynamics& f, VecS<S, kNx> x, const VecS<S, kNu>& u, double delta,
                      int substeps) {
  const double h = delta / substeps;
  for (int sub = 0; sub < substeps; ++sub) {
    VecS<S, kNx> k[4];
    k[0] = f.f(x, u);
    for (int s = 1; s < 4; ++s) k[s] = f.f((x + S(kRk4C[s] * h) * k[s - 1]).eval(), u);
    for (int s = 0; s < 4; ++s) x += S(kRk4B[s] * h) * k[s];
  }
  return x;
}

/// How Rk4Integrator differentiates a step.
enum class Rk4Derivatives {
  /// Reverse over the 4 M stages, with f's value, Jacobian and weighted Hessian from its tape
  /// (ContinuousDynamics::tape(); forward_ad where f has none): with Y_s = (y_s, u) the argument of stage s,
  /// k_s = f(Y_s) and a_s the adjoint of k_s in mu^T Phi, the step's Hessian is
  /// sum_s (dY_s/dz)^T [d^2 (a_s^T f) / dY^2](Y_s) (dY_s/dz), since every other operation of RK4 is linear.
  tape,
  /// rk4_flow evaluated with AD1 (Jacobian) and AD2 (Hessian: second-order forward mode in all 9 variables).
  forward_ad,
};

class Rk4Integrator final : public Integrator {
 public:
  explicit Rk4Integrator(int substeps = 1, Rk4Derivatives derivatives = Rk4Derivatives::tape);
  std::string name() const override { return "rk4"; }
  bool has_second_derivatives() const override { return true; }
  void step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
            Mat69* jac) override;
  void step_hessian(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, const Vec6& mu,
                    Mat9& H) override;
  /// On f's tape: each stage of all the steps in one pass of the tape (TapeEval::values_batch), the same
  /// operations per step as step(), so the same values to the bit.
  void step_values(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                   Vec6* x_next) override;
  /// On f's tape: each stage's values and tangents of a chunk of steps in one pass (TapeEval::forward_batch),
  /// the chain through the stages per step as in step(): the same values and Jacobians to the bit.
  void step_jacobians(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                      Vec6* x_next, Mat69* jac) override;
  /// On f's tape: step_jacobians()'s forward pass, keeping each stage's sweep, then the reverse over the stages
  /// with each stage's weighted Hessian of a chunk of steps in one pass (TapeEval::lane_hessian_batch): the
  /// operations per step of step_hessian(), so the same Hessians to the bit.
  void step_hessians(const ContinuousDynamics& f, int count, const Vec6* x, const Vec3* u, double delta,
                     const Vec6* mu, Mat9* H) override;
  int substeps() const { return substeps_; }
  Rk4Derivatives derivatives() const { return derivatives_; }

 private:
  int substeps_;
  Rk4Derivatives derivatives_;
  // Per stage of the last tape step: the tape's evaluation (kept for up to kKeptStages stages; also the batch
  // sweeps of step_hessians()' chunk), the stage's argument Y_s, dY_s/dz (9x9) and df/dY (6x9).
  static constexpr int kKeptStages = 8;
  std::vector<TapeEval> eval_;
  std::vector<Vec9> Y_;
  std::vector<Mat9> dY_;
  std::vector<Mat69> F_;
  // step_values(): the stages' arguments and values of a chunk of steps, input- / output-major
  std::vector<double> Zb_, Kb_[4];
  std::vector<Vec6> xb_;
  std::vector<Mat69> Xb_, KJb_[4];  // step_jacobians(): d x_c / dz and dk_s / dz per step of a chunk
  // step_hessians(): per stage e of a chunk's steps, df/dY and dY_e/dz (index e * kBatchChunk + p), the stage
  // arguments (where the stage's sweep is not kept, to sweep it again), the weights and the lane Hessians
  std::vector<Mat69> Fb_;
  std::vector<Mat9> dYb_;
  std::vector<double> Zs_, ab_, Wb_;
  void batch_workspace();  // the batch arrays sized for a chunk of TapeEval::kBatchChunk steps
  // Zb_ = the stage-s arguments (x_c + c_s h k_{s-1}, u) of the chunk's B steps (u: the chunk's inputs)
  void batch_stage_arguments(int s, double h, int B, const Vec3* u);
  // The forward pass of a chunk of B steps from xb_ (their starts; u: their inputs), as tape_forward() for one
  // step: xb_ and Xb_ end as the steps' values and Jacobians. keep: each stage's sweep stays in eval_[e] (or its
  // arguments in Zs_ where eval_ keeps one), its df/dY and dY/dz in Fb_ and dYb_, for step_hessians().
  void batch_forward(const Tape& tape, double h, int B, const Vec3* u, bool keep);
  // The step's value on the tape (the same operations as tape_forward's).
  void tape_value(const Tape& tape, const Vec6& x, const Vec3& u, double delta, Vec6& x_next);
  // The forward sweep of the tape method: x_next and, if jac, dPhi/dz.
  void tape_forward(const Tape& tape, const Vec6& x, const Vec3& u, double delta, Vec6& x_next, Mat69* jac);
};

}  // namespace tb
