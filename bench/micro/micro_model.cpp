// throwbench-micro: the model (eq. 5 in double, AD1, AD2) and one interval of each integrator.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "integrators/integrator.hpp"
#include "integrators/rk4.hpp"
#include "problem/model/model.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/robot_dynamics.hpp"

namespace {
using namespace tb;

// A state in the middle of a throw (moving base, swinging arm) and a non-trivial input.
Vec6 sample_state() { return (Vec6() << 9.5, 1.2, 0.9, 0.6, -2.0, 1.5).finished(); }
Vec3 sample_input() { return Vec3(3.0, 20.0, -15.0); }

const RobotParams& robot() {
  static const RobotParams p = paper_robot();
  return p;
}

// x_dot = phi(x, u) (eq. 5) in double.
void BM_StateDerivative_double(benchmark::State& st) {
  const Vec6 x = sample_state();
  const Vec3 u = sample_input();
  for (auto _ : st) {
    Vec6 xd = state_derivative<double>(robot(), x, u, true);
    benchmark::DoNotOptimize(xd);
  }
}
BENCHMARK(BM_StateDerivative_double);

// The same with first derivatives in the 9 stage variables (AD1).
void BM_StateDerivative_AD1(benchmark::State& st) {
  Vec9 z;
  z << sample_state(), sample_input();
  for (auto _ : st) {
    const VecS<AD1, kNz> zs = seed_ad1(z);
    const VecS<AD1, kNx> x = zs.head<kNx>();
    const VecS<AD1, kNu> u = zs.tail<kNu>();
    VecS<AD1, kNx> xd = state_derivative<AD1>(robot(), x, u, true);
    benchmark::DoNotOptimize(xd);
  }
}
BENCHMARK(BM_StateDerivative_AD1);

// The same with second derivatives (AD2, second-order forward mode, problem/model/hyperdual.hpp).
void BM_StateDerivative_AD2(benchmark::State& st) {
  Vec9 z;
  z << sample_state(), sample_input();
  for (auto _ : st) {
    const VecS<AD2, kNz> zs = seed_ad2(z);
    const VecS<AD2, kNx> x = zs.head<kNx>();
    const VecS<AD2, kNu> u = zs.tail<kNu>();
    VecS<AD2, kNx> xd = state_derivative<AD2>(robot(), x, u, true);
    benchmark::DoNotOptimize(xd);
  }
}
BENCHMARK(BM_StateDerivative_AD2);

// Balance margins b(x, u) (eqs. 10-11) in double.
void BM_BalanceMargins_double(benchmark::State& st) {
  const Vec6 x = sample_state();
  const Vec3 u = sample_input();
  for (auto _ : st) {
    Vec2 b = balance_margins<double>(robot(), x, u, true);
    benchmark::DoNotOptimize(b);
  }
}
BENCHMARK(BM_BalanceMargins_double);

// The balance margins' Jacobian and multiplier-weighted Hessian: on b's tape, and by AD1 / second-order
// forward AD in the 9 stage variables (the reference's own trick, 7 variables, lives in the transcription).
void BM_Balance_tape_jacobian(benchmark::State& st) {
  const Tape tape = record_balance_tape(robot(), true);
  TapeEval ev;
  Vec9 z;
  z << sample_state(), sample_input();
  Eigen::Matrix<double, 2, 9> J;
  for (auto _ : st) {
    ev.forward(tape, z.data());
    ev.jacobian(J);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_Balance_tape_jacobian);

void BM_Balance_tape_hessian(benchmark::State& st) {
  const Tape tape = record_balance_tape(robot(), true);
  TapeEval ev;
  Vec9 z;
  z << sample_state(), sample_input();
  const Vec2 l(0.7, 1.3);
  Mat9 H;
  for (auto _ : st) {
    H.setZero();
    ev.forward(tape, z.data());
    ev.add_hessian(l.data(), 1.0, H);
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK(BM_Balance_tape_hessian);

void BM_Balance_AD2_hessian(benchmark::State& st) {
  Vec9 z;
  z << sample_state(), sample_input();
  for (auto _ : st) {
    const VecS<AD2, kNz> zs = seed_ad2(z);
    const VecS<AD2, kNx> x = zs.head<kNx>();
    const VecS<AD2, kNu> u = zs.tail<kNu>();
    const V2<AD2> b = balance_margins<AD2>(robot(), x, u, true);
    Mat9 H = 0.7 * hessian_of(b(0)) + 1.3 * hessian_of(b(1));
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK(BM_Balance_AD2_hessian);

// phi's tape: value and Jacobian (forward), and the weighted Hessian (forward over reverse).
void BM_StateDerivative_tape_jacobian(benchmark::State& st) {
  const Tape tape = record_state_derivative_tape(robot(), true);
  TapeEval ev;
  Vec9 z;
  z << sample_state(), sample_input();
  Mat69 J;
  for (auto _ : st) {
    ev.forward(tape, z.data());
    ev.jacobian(J);
    benchmark::DoNotOptimize(J);
  }
  st.counters["nodes"] = tape.num_nodes();
  st.counters["lanes"] = tape.num_lanes();
}
BENCHMARK(BM_StateDerivative_tape_jacobian);

void BM_StateDerivative_tape_hessian(benchmark::State& st) {
  const Tape tape = record_state_derivative_tape(robot(), true);
  TapeEval ev;
  Vec9 z;
  z << sample_state(), sample_input();
  const Vec6 w = Vec6::Constant(0.5);
  Mat9 H;
  for (auto _ : st) {
    H.setZero();
    ev.forward(tape, z.data());
    ev.add_hessian(w.data(), 1.0, H);
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK(BM_StateDerivative_tape_hessian);

// One interval of an integrator (delta = 0.025 s, the paper's): value only, with the 6x9 sensitivity
// [dPhi/dx, dPhi/du], and (where available) the multiplier-contracted second derivative.
// rk4 and rk4_ad: the same step differentiated on the model's tape (the default) and by forward AD (the
// reference), so one run's ratio is the speed-up.
void integrator_step(benchmark::State& st, const char* name, int mode) {
  const RobotDynamics f(robot(), true);
  std::unique_ptr<Integrator> integ;
  try {
    integ = std::string(name) == "rk4_ad" ? std::make_unique<Rk4Integrator>(1, Rk4Derivatives::forward_ad)
                                          : create_integrator(name);
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return;
  }
  if (mode == 2 && !integ->has_second_derivatives()) {
    st.SkipWithError("no second derivatives");
    return;
  }
  const Vec6 x = sample_state();
  const Vec3 u = sample_input();
  const Vec6 mu = Vec6::Constant(0.5);
  Vec6 xn;
  Mat69 jac;
  Mat9 H;
  for (auto _ : st) {
    try {
      if (mode == 2)
        integ->step_hessian(f, x, u, 0.025, mu, H);
      else
        integ->step(f, x, u, 0.025, xn, mode == 1 ? &jac : nullptr);
    } catch (const std::exception& e) {
      st.SkipWithError(e.what());
      break;
    }
    benchmark::DoNotOptimize(xn);
    benchmark::DoNotOptimize(jac);
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK_CAPTURE(integrator_step, rk4_value, "rk4", 0);
BENCHMARK_CAPTURE(integrator_step, rk4_sensitivities, "rk4", 1);
BENCHMARK_CAPTURE(integrator_step, rk4_hessian, "rk4", 2);
BENCHMARK_CAPTURE(integrator_step, rk4_ad_sensitivities, "rk4_ad", 1);
BENCHMARK_CAPTURE(integrator_step, rk4_ad_hessian, "rk4_ad", 2);
BENCHMARK_CAPTURE(integrator_step, cvodes_value, "cvodes", 0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(integrator_step, cvodes_sensitivities, "cvodes", 1)->Unit(benchmark::kMicrosecond);

}  // namespace

