// CVODES behind the Integrator interface. One CVODES memory (BDF, Newton, dense linear solver,
// 9 forward sensitivities) is created per integrator and re-initialised on every call, so the
// hot path does not allocate. u is held constant over the interval (zero-order hold, spec section 7).
#include "integrators/cvodes.hpp"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>


namespace tb {

namespace {

// Staggered corrector: the sensitivity iterations run after the state has converged, all at the same
// y, so one AD evaluation of [df/dx, df/du] (cached below) serves every sensitivity iteration of a step.
constexpr int kSensMethod = CV_STAGGERED;

}  // namespace

struct CvodesIntegrator::Impl {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector* yS = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  double atolS[kNz] = {};

  // Per call (user data of the callbacks).
  const ContinuousDynamics* f = nullptr;
  Vec3 u = Vec3::Zero();
  IntegratorStats* stats = nullptr;
  std::exception_ptr error;  // exception thrown by the dynamics, rethrown after CVode returns
  std::string message;       // last error message CVODES reported

  // [df/dx, df/du] at J_at (f's tape, else AD1), reused while CVODES asks at the same state.
  Mat69 J = Mat69::Zero();
  TapeEval tape_eval;
  Vec6 J_at = Vec6::Zero();
  bool J_valid = false;

  // Callbacks return 0 on success, > 0 for a recoverable failure (CVODES retries with a smaller step:
  // a NaN from the model), < 0 to abort (an exception, which must not unwind through C code).
  static int rhs_fn(realtype /*t*/, N_Vector yt, N_Vector ydot, void* user_data) {
    auto* d = static_cast<Impl*>(user_data);
    try {
      const Eigen::Map<const Vec6> yv(N_VGetArrayPointer(yt));
      Eigen::Map<Vec6> out(N_VGetArrayPointer(ydot));
      out = d->f->f(Vec6(yv), d->u);
      d->stats->rhs_evals += 1;
      return out.allFinite() ? 0 : 1;
    } catch (...) {
      d->error = std::current_exception();
      return -1;
    }
  }

  static int jac_fn(realtype /*t*/, N_Vector yt, N_Vector /*fy*/, SUNMatrix Jac, void* user_data, N_Vector,
                    N_Vector, N_Vector) {
    auto* d = static_cast<Impl*>(user_data);
    try {
      if (!d->jacobian_at(Eigen::Map<const Vec6>(N_VGetArrayPointer(yt)))) return 1;
      Eigen::Map<Mat6>(SUNDenseMatrix_Data(Jac)) = d->J.leftCols<kNx>();  // column-major, lda = 6
      return 0;
    } catch (...) {
      d->error = std::current_exception();
      return -1;
    }
  }

  // s_j' = df/dx s_j + df/dz_j for z = (x, u): the x-columns of df/dz vanish (x enters through s_j(0) = e_j).
  static int sens_rhs_fn(int Ns, realtype /*t*/, N_Vector yt, N_Vector /*ydot*/, N_Vector* St, N_Vector* Sdot,
                         void* user_data, N_Vector, N_Vector) {
    auto* d = static_cast<Impl*>(user_data);
    try {
      if (!d->jacobian_at(Eigen::Map<const Vec6>(N_VGetArrayPointer(yt)))) return 1;
      for (int j = 0; j < Ns; ++j) {
        const Eigen::Map<const Vec6> s(N_VGetArrayPointer(St[j]));
        Eigen::Map<Vec6> sd(N_VGetArrayPointer(Sdot[j]));
        sd.noalias() = d->J.leftCols<kNx>() * s;
        if (j >= kNx) sd += d->J.col(j);
      }
      return 0;
    } catch (...) {
      d->error = std::current_exception();
      return -1;
    }
  }

  static void err_fn(int error_code, const char* /*module*/, const char* function, char* msg, void* user_data) {
    if (error_code >= 0) return;  // warnings (e.g. t + h == t) are not failures
    auto* d = static_cast<Impl*>(user_data);
    try {
      d->message = std::string(function ? function : "") + ": " + (msg ? msg : "");
    } catch (...) {
    }
  }

  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (yS) N_VDestroyVectorArray(yS, kNz);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  // Evaluates the exact Jacobian at y unless it is cached; false if it is not finite.
  bool jacobian_at(const Vec6& yv) {
    if (J_valid && yv == J_at) return true;
    Vec9 z;
    z << yv, u;
    if (const Tape* tape = f->tape()) {
      tape_eval.forward(*tape, z.data());
      tape_eval.jacobian(J);
    } else {
      const VecS<AD1, kNz> za = seed_ad1(z);
      const VecS<AD1, kNx> fd = f->f(za.head<kNx>().eval(), za.tail<kNu>().eval());
      for (int i = 0; i < kNx; ++i) J.row(i) = fd(i).derivatives().transpose();
    }
    J_at = yv;
    J_valid = J.allFinite();
    return J_valid;
  }
};

namespace {

std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string s = name ? name : "unknown";
  std::free(name);  // CVodeGetReturnFlagName returns malloc'ed text
  return s;
}

// Set-up calls: a failure here is a broken invariant of this file, reported with the call's name.
void check(int flag, const char* call) {
  if (flag < 0) throw std::runtime_error(std::string("cvodes: ") + call + " failed with flag " + flag_name(flag));
}
void check_ptr(const void* p, const char* call) {
  if (!p) throw std::runtime_error(std::string("cvodes: ") + call + " returned NULL");
}

}  // namespace

CvodesIntegrator::CvodesIntegrator(const IntegratorOptions& options) : options_(options), impl_(new Impl) {
  if (!(options.rtol > 0) || !std::isfinite(options.rtol))
    throw std::invalid_argument("cvodes rtol: must be positive and finite (got " + std::to_string(options.rtol) + ")");
  if (!(options.atol > 0) || !std::isfinite(options.atol))
    throw std::invalid_argument("cvodes atol: must be positive and finite (got " + std::to_string(options.atol) + ")");
  if (options.max_steps < 1)
    throw std::invalid_argument("cvodes max_steps: must be >= 1 (got " + std::to_string(options.max_steps) + ")");

  Impl& d = *impl_;
  d.stats = &stats_;
  check(SUNContext_Create(nullptr, &d.ctx), "SUNContext_Create");
  d.y = N_VNew_Serial(kNx, d.ctx);
  check_ptr(d.y, "N_VNew_Serial");
  N_VConst(0.0, d.y);
  d.mem = CVodeCreate(CV_BDF, d.ctx);
  check_ptr(d.mem, "CVodeCreate");
  check(CVodeInit(d.mem, Impl::rhs_fn, 0.0, d.y), "CVodeInit");
  check(CVodeSetUserData(d.mem, &d), "CVodeSetUserData");
  check(CVodeSetErrHandlerFn(d.mem, Impl::err_fn, &d), "CVodeSetErrHandlerFn");
  check(CVodeSStolerances(d.mem, options.rtol, options.atol), "CVodeSStolerances");
  check(CVodeSetMaxNumSteps(d.mem, options.max_steps), "CVodeSetMaxNumSteps");
  // Newton iterations (CVODES' default nonlinear solver) with a dense direct solve and the AD Jacobian.
  d.A = SUNDenseMatrix(kNx, kNx, d.ctx);
  check_ptr(d.A, "SUNDenseMatrix");
  d.LS = SUNLinSol_Dense(d.y, d.A, d.ctx);
  check_ptr(d.LS, "SUNLinSol_Dense");
  check(CVodeSetLinearSolver(d.mem, d.LS, d.A), "CVodeSetLinearSolver");
  check(CVodeSetJacFn(d.mem, Impl::jac_fn), "CVodeSetJacFn");

  d.yS = N_VCloneVectorArray(kNz, d.y);
  check_ptr(d.yS, "N_VCloneVectorArray");
  for (int j = 0; j < kNz; ++j) N_VConst(0.0, d.yS[j]);
  check(CVodeSensInit(d.mem, kNz, kSensMethod, Impl::sens_rhs_fn, d.yS), "CVodeSensInit");
  for (double& a : d.atolS) a = options.atol;
  check(CVodeSensSStolerances(d.mem, options.rtol, d.atolS), "CVodeSensSStolerances");
  check(CVodeSetSensErrCon(d.mem, SUNTRUE), "CVodeSetSensErrCon");
  check(CVodeSensToggleOff(d.mem), "CVodeSensToggleOff");
}

CvodesIntegrator::~CvodesIntegrator() = default;

void CvodesIntegrator::step(const ContinuousDynamics& f, const Vec6& x, const Vec3& u, double delta, Vec6& x_next,
                            Mat69* jac) {
  if (!(delta > 0) || !std::isfinite(delta))
    throw std::invalid_argument("cvodes: delta must be positive and finite (got " + std::to_string(delta) + ")");
  Impl& d = *impl_;
  d.f = &f;
  d.u = u;
  d.J_valid = false;
  d.error = nullptr;
  d.message.clear();

  Eigen::Map<Vec6>(N_VGetArrayPointer(d.y)) = x;
  check(CVodeReInit(d.mem, 0.0, d.y), "CVodeReInit");
  if (jac) {
    // s_j(0) = dx(0)/dz_j = e_j for the state, 0 for the inputs.
    for (int j = 0; j < kNz; ++j) {
      N_VConst(0.0, d.yS[j]);
      if (j < kNx) N_VGetArrayPointer(d.yS[j])[j] = 1.0;
    }
    check(CVodeSensReInit(d.mem, kSensMethod, d.yS), "CVodeSensReInit");
  } else {
    check(CVodeSensToggleOff(d.mem), "CVodeSensToggleOff");
  }
  check(CVodeSetStopTime(d.mem, delta), "CVodeSetStopTime");

  realtype t = 0.0;
  const int flag = CVode(d.mem, delta, d.y, &t, CV_NORMAL);
  if (d.error) std::rethrow_exception(d.error);
  if (flag < 0) {
    std::ostringstream msg;
    msg << "cvodes: CVode failed with flag " << flag_name(flag) << " (" << flag << ") at t=" << t
        << " of delta=" << delta;
    if (!d.message.empty()) msg << " (" << d.message << ")";
    throw std::runtime_error(msg.str());
  }
  x_next = Eigen::Map<const Vec6>(N_VGetArrayPointer(d.y));
  if (jac) {
    check(CVodeGetSens(d.mem, &t, d.yS), "CVodeGetSens");
    for (int j = 0; j < kNz; ++j) jac->col(j) = Eigen::Map<const Vec6>(N_VGetArrayPointer(d.yS[j]));
    stats_.sens_evals += 1;
  }
}

void CvodesIntegrator::step_hessian(const ContinuousDynamics&, const Vec6&, const Vec3&, double, const Vec6&, Mat9&) {
  throw std::logic_error("cvodes: no second derivatives (use a quasi-Newton Hessian)");
}

}  // namespace tb
