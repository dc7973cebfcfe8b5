#include "problem/ocp/transcription.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

#include "problem/common/text.hpp"
#include "problem/model/model.hpp"

namespace tb {

namespace {

using Mat29 = Eigen::Matrix<double, 2, 9>;

// Per-interval results, keyed by the interval's own variables z_i = (x_i, u_i): Phi_i and b_i depend
// on nothing else, so a value is reusable whenever z_i is bitwise unchanged. This lets jacobian_values()
// reuse nothing it cannot, and lets constraints() after jacobian_values() at the same w (and finite
// differences that move one variable) skip the integrator.
// One sub-point s_ij = Phi_i(z; tau_j) of the interval and b(s_ij, u_i): functions of z_i too.
struct SubPointCache {
  bool s_ok = false, jac_ok = false, b_ok = false, bjac_ok = false;
  Vec6 s;
  Mat69 jac;    // ds/dz
  Vec2 b;
  Mat29 bjac;   // db/d(s, u) at (s, u_i): the balance function's own derivative, before the chain rule
};

struct IntervalCache {
  Vec9 z;
  bool phi_ok = false;   // phi holds Phi_i(z)
  bool jac_ok = false;   // jac holds [dPhi/dx, dPhi/du](z)
  bool b_ok = false;     // b holds b(z)
  bool bjac_ok = false;  // bjac holds db/dz(z)
  bool be_ok = false;    // be holds b(Phi_i(z), u_i): the interval-end rows
  bool bejac_ok = false; // bejac holds db/d(s, u) at (Phi_i(z), u_i), before the chain rule
  Vec6 phi;
  Mat69 jac;
  Vec2 b, be;
  Mat29 bjac, bejac;
  std::vector<SubPointCache> sub;  // the interval's sub-points j = 1..P

  // Forgets everything unless z is the cached key.
  void key(const Vec9& znew) {
    if (znew == z) return;
    z = znew;
    phi_ok = jac_ok = b_ok = bjac_ok = be_ok = bejac_ok = false;
    for (SubPointCache& c : sub) c.s_ok = c.jac_ok = c.b_ok = c.bjac_ok = false;
  }
};

// ---- the balance rows at a point s(z) of interval i's flow (a sub-point s_ij, or the end Phi_i) ----
// d b(s(z), u)/dz = db/ds ds/dz + [0 db/du] (chain rule), from b's own derivative at (s, u).
Mat29 flow_balance_jacobian(const Mat29& bjac, const Mat69& sjac) {
  Mat29 D = bjac.leftCols<6>() * sjac;
  D.rightCols<3>() += bjac.rightCols<3>();
  return D;
}

std::string spec_label(const OcpSpec& s) { return "OcpSpec " + (s.name.empty() ? std::string("(unnamed)") : s.name); }

// ---- balance derivatives ----
// b(x, u) does not depend on x_b and xd_b (B, n and lambda are measured from the driving-wheel contact
// and no term involves the base's translation rate, eqs. 3-6) and is affine in u (qdd_r is affine in u,
// eq. 5, and lambda affine in qdd_r, eq. 6). So its derivatives need only the 7 variables
// v = (q1, q2, q1d, q2d, u_w, u1, u2), and its second derivatives only the pairs with at least one of
// the first 4: second-order forward mode in the 7 variables carries 1 + 7 + 28 numbers per operation
// instead of 1 + 9 + 45.
// The finite-difference tests of the transcription check these structural facts against the model.
constexpr int kBv = 7;                                  // outer (first-order) variables
constexpr int kBq = 4;                                  // the variables b is nonlinear in (v_0..v_3)
constexpr int kBalanceVar[kBv] = {1, 2, 4, 5, 6, 7, 8};  // their indices in z = (x, u)
using BalanceAD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, kBv, 1>>;
using BalanceAD2 = HyperDual<kBv>;

// b(z) and db/dz (2x9; zero in the x_b and xd_b columns): the reference, by forward AD.
void balance_jacobian_ad(const RobotParams& p, bool loaded, const Vec9& z, Vec2& b, Mat29& db) {
  V6<BalanceAD1> x;
  V3<BalanceAD1> u;
  VecS<BalanceAD1, kNz> za;
  for (int j = 0; j < kNz; ++j) za(j) = BalanceAD1(z(j));
  for (int a = 0; a < kBv; ++a) za(kBalanceVar[a]) = BalanceAD1(z(kBalanceVar[a]), kBv, a);
  x = za.head<6>();
  u = za.tail<3>();
  const V2<BalanceAD1> ba = balance_margins<BalanceAD1>(p, x, u, loaded);
  db.setZero();
  for (int r = 0; r < 2; ++r) {
    b(r) = ba(r).value();
    for (int a = 0; a < kBv; ++a) db(r, kBalanceVar[a]) = ba(r).derivatives()(a);
  }
}

// Adds l^T b''(z) (9x9) to H: the reference, by second-order forward AD.
void add_balance_hessian_ad(const RobotParams& p, bool loaded, const Vec9& z, const Vec2& l, Mat9& H) {
  VecS<BalanceAD2, kNz> za;
  for (int j = 0; j < kNz; ++j) za(j) = BalanceAD2(z(j));
  for (int a = 0; a < kBv; ++a) za(kBalanceVar[a]) = BalanceAD2::variable(z(kBalanceVar[a]), a);
  const V6<BalanceAD2> x = za.head<6>();
  const V3<BalanceAD2> u = za.tail<3>();
  const V2<BalanceAD2> b = balance_margins<BalanceAD2>(p, x, u, loaded);
  for (int r = 0; r < 2; ++r) {
    if (l(r) == 0.0) continue;
    // the pairs with one of the first kBq variables; the u-u pairs vanish (b is affine in u)
    for (int a = 0; a < kBv; ++a)
      for (int c = 0; c < kBq && c <= a; ++c) {
        const double h = l(r) * b(r).hess(a, c);
        H(kBalanceVar[a], kBalanceVar[c]) += h;
        if (a != c) H(kBalanceVar[c], kBalanceVar[a]) += h;
      }
  }
}

[[noreturn]] void bad_spec(const OcpSpec& s, const std::string& key, const std::string& reason) {
  throw std::invalid_argument(spec_label(s) + ": " + key + ": " + reason);
}

template <int R>
bool all_finite(const Eigen::Matrix<double, R, 1>& v) {
  return v.array().isFinite().all();
}

}  // namespace

struct MultipleShootingNlp::Impl {
  explicit Impl(const OcpSpec& s)
      : loaded(s.robot, true),
        unloaded(s.robot, false),
        balance_loaded(record_balance_tape(s.robot, true)),
        balance_unloaded(record_balance_tape(s.robot, false)) {}

  RobotDynamics loaded, unloaded;
  // b(x, u)'s tapes (its lanes are the 7 variables above; x_b and xd_b are dead) and their workspace.
  Tape balance_loaded, balance_unloaded;
  TapeEval balance_eval;
  bool reference_derivatives = false;  // balance rows by forward AD (the tests' and benchmarks' reference)

  // b(x, u), on the tape unless the reference is asked for (so that it equals the value its Jacobian comes with).
  Vec2 balance_value(const RobotParams& p, bool loaded_model, const Vec6& x, const Vec3& u) {
    if (reference_derivatives) return balance_margins<double>(p, x, u, loaded_model);
    Vec9 z;
    z << x, u;
    balance_eval.values(loaded_model ? balance_loaded : balance_unloaded, z.data());
    return Vec2(balance_eval.value(0), balance_eval.value(1));
  }
  // b(z) and db/dz at z with the model `loaded`.
  void balance_jacobian(const RobotParams& p, bool loaded_model, const Vec9& z, Vec2& b, Mat29& db) {
    if (reference_derivatives) return balance_jacobian_ad(p, loaded_model, z, b, db);
    balance_eval.forward(loaded_model ? balance_loaded : balance_unloaded, z.data());
    b << balance_eval.value(0), balance_eval.value(1);
    balance_eval.jacobian(db);
  }
  // The second derivative in z of l^T b(s(z), u) at a point s of the interval's flow is
  // (db/ds^T l)^T s'' + J^T (l^T b'') J with J = d(s, u)/dz = [ds/dz; 0 I]. This adds the second term to H,
  // given Hb = l^T b'' at (s, u); the first is the flow's Hessian with the weights db/ds^T l, which
  // hessian_values() combines with whatever else weighs the same flow (the box rows of a sub-point, the defect
  // of the interval's end).
  static void add_flow_balance_curvature(const Mat69& sjac, const Mat9& Hb, Mat9& H) {
    Mat9 J = Mat9::Zero();
    J.topRows<6>() = sjac;
    J.bottomRightCorner<3, 3>().setIdentity();
    H.noalias() += J.transpose() * Hb * J;
  }

  std::vector<OcpStage> stage;              // interval i: delta, model, balance rows
  std::vector<const RobotDynamics*> model;  // model of interval i (and of the balance check at knot i)
  std::vector<int> row0;                    // first row of interval i: 6 defect rows (+2 balance, +2 end rows,
                                            // + P sub-point blocks)
  std::vector<int> boxed;                   // the velocity components with a finite bound: sub-point box rows
  std::vector<double> t;                    // knot times

  int n = 0, m = 0;
  int row_ballistic = -1;     // -1: no ballistic row
  int row_final_velocity = -1;
  int k = -1;                 // release knot, -1 if none

  Mat3 W2, R2;  // 2 sym(W), 2 sym(R): the cost's Hessian blocks
  double rho2 = 0;

  Sparsity jac, hess;
  StageLayout layout;  // the stage view
  std::vector<IntervalCache> cache;
  Eigen::VectorXd guess;  // start point proposed by initial_point()
  // The constraints' flows and balance rows of the (keyed) intervals whose caches miss them, evaluated in
  // batches (Integrator::step_values, TapeEval::values_batch: the same values as one by one, to the bit), so
  // that a model's tape is interpreted once per batch instead of once per point. A job names its interval,
  // its argument and where the value goes; a batch is a run of jobs with one model (and one delta).
  struct FlowJob {
    int i;
    double delta;
    Vec6* out;
    bool* ok;
    Mat69* jac = nullptr;  // the Jacobian too, where not null
    bool* jac_ok = nullptr;
  };
  struct BalanceJob {
    int i;
    const double* x;  // the point's 6 states: the knot's (z_i's head), Phi_i or a sub-point s_ij (u: u_i)
    Vec2* out;
    bool* ok;
    Mat29* jac = nullptr;  // db/d(s, u) too, where not null
    bool* jac_ok = nullptr;
  };
  std::vector<FlowJob> flow_jobs;
  std::vector<BalanceJob> balance_jobs;
  std::vector<Vec6> batch_x, batch_phi;
  std::vector<Vec3> batch_u;
  std::vector<Mat69> batch_jac;

  // Calls run(a, e) for each run [a, e) of jobs that same(first, job) groups with the run's first job, at most
  // max_len long (0: no limit): the batches of every queue below.
  template <class Job, class Same, class Run>
  static void for_each_run(const std::vector<Job>& jobs, std::size_t max_len, const Same& same, const Run& run) {
    for (std::size_t a = 0; a < jobs.size();) {
      std::size_t e = a + 1;
      while (e < jobs.size() && (max_len == 0 || e - a < max_len) && same(jobs[a], jobs[e])) ++e;
      run(a, e);
      a = e;
    }
  }

  void run_flow_jobs(Integrator& integrator) {
    const auto same = [&](const FlowJob& f, const FlowJob& j) {
      return model[j.i] == model[f.i] && j.delta == f.delta && (j.jac != nullptr) == (f.jac != nullptr);
    };
    for_each_run(flow_jobs, 0, same, [&](std::size_t a, std::size_t e) {
      const FlowJob& j0 = flow_jobs[a];
      const bool with_jac = j0.jac != nullptr;
      const int count = static_cast<int>(e - a);
      batch_x.resize(count);
      batch_u.resize(count);
      batch_phi.resize(count);
      for (int q = 0; q < count; ++q) {
        batch_x[q] = cache[flow_jobs[a + q].i].z.head<6>();
        batch_u[q] = cache[flow_jobs[a + q].i].z.tail<3>();
      }
      if (with_jac) {
        batch_jac.resize(count);
        integrator.step_jacobians(*model[j0.i], count, batch_x.data(), batch_u.data(), j0.delta, batch_phi.data(),
                                  batch_jac.data());
      } else {
        integrator.step_values(*model[j0.i], count, batch_x.data(), batch_u.data(), j0.delta, batch_phi.data());
      }
      for (int q = 0; q < count; ++q) {
        const FlowJob& j = flow_jobs[a + q];
        *j.out = batch_phi[q];
        *j.ok = true;
        if (with_jac) {
          *j.jac = batch_jac[q];
          *j.jac_ok = true;
        }
      }
    });
    flow_jobs.clear();
  }

  // The balance rows' values (and, for the jobs that ask, Jacobians) in chunks of one model: the same values and
  // Jacobians as balance_value() and balance_jacobian() one by one, to the bit.
  void run_balance_jobs(const RobotParams& p) {
    constexpr int kChunk = TapeEval::kBatchChunk;
    const auto same = [&](const BalanceJob& f, const BalanceJob& j) {
      return model[j.i]->loaded() == model[f.i]->loaded() && (j.jac != nullptr) == (f.jac != nullptr);
    };
    for_each_run(balance_jobs, kChunk, same, [&](std::size_t a, std::size_t e) {
      const bool lm = model[balance_jobs[a].i]->loaded();
      const bool with_jac = balance_jobs[a].jac != nullptr;
      const int count = static_cast<int>(e - a);
      if (reference_derivatives) {
        for (int q = 0; q < count; ++q) {
          const BalanceJob& j = balance_jobs[a + q];
          Vec9 z;
          z << Eigen::Map<const Vec6>(j.x), cache[j.i].z.tail<3>();
          if (with_jac) balance_jacobian(p, lm, z, *j.out, *j.jac);
          else *j.out = balance_value(p, lm, z.head<6>(), z.tail<3>());
        }
      } else {
        const Tape& tape = lm ? balance_loaded : balance_unloaded;
        double Z[kNz * kChunk] = {}, out[2 * kChunk];  // zeroed: only count columns are read, which GCC cannot tell
        for (int q = 0; q < count; ++q) {
          const BalanceJob& j = balance_jobs[a + q];
          for (int r = 0; r < kNx; ++r) Z[r * count + q] = j.x[r];
          for (int r = 0; r < kNu; ++r) Z[(kNx + r) * count + q] = cache[j.i].z(kNx + r);
        }
        if (with_jac) {
          balance_eval.forward_batch(tape, Z, count);
          for (int q = 0; q < count; ++q) {
            const BalanceJob& j = balance_jobs[a + q];
            *j.out = Vec2(balance_eval.batch_value(0, q), balance_eval.batch_value(1, q));
            balance_eval.batch_jacobian(q, *j.jac);
          }
        } else {
          balance_eval.values_batch(tape, Z, count, out);
          for (int q = 0; q < count; ++q) *balance_jobs[a + q].out = Vec2(out[q], out[count + q]);
        }
      }
      for (int q = 0; q < count; ++q) {
        *balance_jobs[a + q].ok = true;
        if (with_jac) *balance_jobs[a + q].jac_ok = true;
      }
    });
    balance_jobs.clear();
  }

  // The Hessian's parts of interval i that hessian_values() evaluates in batches before it sums them in z_i's
  // block (in the order of the terms there): mu^T Phi_i'' with the defect's and end rows' weights, l^T b'' at the
  // knot and at the end, and per sub-point j its flow's mu^T s_ij'' and l^T b'' at (s_ij, u_i). A flag says the
  // part is there (its weights not all zero).
  struct IntervalHessian {
    Mat9 flow, balance, end_balance;
    bool has_flow = false, has_balance = false, has_end_balance = false;
    std::vector<Mat9> sub_flow, sub_balance;
    std::vector<char> has_sub_flow, has_sub_balance;
  };
  std::vector<IntervalHessian> hess_parts;
  struct FlowHessianJob {
    int i;
    double delta;
    Vec9 z;     // z_i (the cache is keyed only for intervals with end rows or sub-points)
    Vec6 mu;
    Mat9* out;  // mu^T d^2 Phi(z_i; delta) / dz^2
  };
  struct BalanceHessianJob {
    int i;      // the model's interval
    Vec9 z;
    Vec2 l;
    Mat9* out;  // l^T b''(z)
  };
  std::vector<FlowHessianJob> flow_hessian_jobs;
  std::vector<BalanceHessianJob> balance_hessian_jobs;
  std::vector<Vec6> batch_mu;
  std::vector<Mat9> batch_hess;
  std::vector<double> batch_w, batch_W;

  // The flow Hessians in runs of one model and delta (Integrator::step_hessians: to the bit those of step_hessian).
  void run_flow_hessian_jobs(Integrator& integrator) {
    std::stable_sort(flow_hessian_jobs.begin(), flow_hessian_jobs.end(),
                     [&](const FlowHessianJob& a, const FlowHessianJob& b) {
                       if (model[a.i] != model[b.i]) return model[a.i]->loaded() && !model[b.i]->loaded();
                       return a.delta < b.delta;
                     });
    const auto same = [&](const FlowHessianJob& f, const FlowHessianJob& j) {
      return model[j.i] == model[f.i] && j.delta == f.delta;
    };
    for_each_run(flow_hessian_jobs, 0, same, [&](std::size_t a, std::size_t e) {
      const FlowHessianJob& j0 = flow_hessian_jobs[a];
      const int count = static_cast<int>(e - a);
      batch_x.resize(count);
      batch_u.resize(count);
      batch_mu.resize(count);
      batch_hess.resize(count);
      for (int q = 0; q < count; ++q) {
        const FlowHessianJob& j = flow_hessian_jobs[a + q];
        batch_x[q] = j.z.head<6>();
        batch_u[q] = j.z.tail<3>();
        batch_mu[q] = j.mu;
      }
      integrator.step_hessians(*model[j0.i], count, batch_x.data(), batch_u.data(), j0.delta, batch_mu.data(),
                               batch_hess.data());
      for (int q = 0; q < count; ++q) *flow_hessian_jobs[a + q].out = batch_hess[q];
    });
    flow_hessian_jobs.clear();
  }

  // The balance Hessians in chunks of one model (TapeEval::lane_hessian_batch: to the bit those of add_hessian).
  void run_balance_hessian_jobs(const RobotParams& p) {
    constexpr int kChunk = TapeEval::kBatchChunk, kL = Tape::kMaxLanes;
    const auto same = [&](const BalanceHessianJob& f, const BalanceHessianJob& j) {
      return model[j.i]->loaded() == model[f.i]->loaded();
    };
    for_each_run(balance_hessian_jobs, kChunk, same, [&](std::size_t a, std::size_t e) {
      const bool lm = model[balance_hessian_jobs[a].i]->loaded();
      const int count = static_cast<int>(e - a);
      for (int q = 0; q < count; ++q) balance_hessian_jobs[a + q].out->setZero();
      if (reference_derivatives) {
        for (int q = 0; q < count; ++q) {
          const BalanceHessianJob& j = balance_hessian_jobs[a + q];
          add_balance_hessian_ad(p, lm, j.z, j.l, *j.out);
        }
      } else {
        const Tape& tape = lm ? balance_loaded : balance_unloaded;
        double Z[kNz * kChunk];
        batch_w.resize(2 * count);
        batch_W.resize(kL * kL * count);
        for (int q = 0; q < count; ++q) {
          const BalanceHessianJob& j = balance_hessian_jobs[a + q];
          for (int r = 0; r < kNz; ++r) Z[r * count + q] = j.z(r);
          for (int r = 0; r < 2; ++r) batch_w[r * count + q] = j.l(r);
        }
        balance_eval.forward_batch(tape, Z, count);
        balance_eval.lane_hessian_batch(batch_w.data(), batch_W.data());
        for (int q = 0; q < count; ++q)
          TapeEval::add_lane_hessian(tape, batch_W.data() + q * kL * kL, 1.0, *balance_hessian_jobs[a + q].out);
      }
    });
    balance_hessian_jobs.clear();
  }

  // Queues the flows Phi_i and the sub-points s_ij (ordered by j, so that the intervals of one delta share
  // tau_ij) whose caches miss their values or, with_jacobians, their Jacobians (then with their values).
  void queue_flows(bool with_jacobians) {
    flow_jobs.clear();  // an earlier call's, left queued where an evaluation threw
    const int N = static_cast<int>(cache.size());
    int P = 0;
    for (int i = 0; i < N; ++i) {
      IntervalCache& ic = cache[i];
      if (with_jacobians ? !ic.jac_ok : !ic.phi_ok)
        flow_jobs.push_back({i, stage[i].delta, &ic.phi, &ic.phi_ok, with_jacobians ? &ic.jac : nullptr,
                             with_jacobians ? &ic.jac_ok : nullptr});
      P = std::max(P, stage[i].subpoints);
    }
    for (int j = 1; j <= P; ++j)
      for (int i = 0; i < N; ++i) {
        if (j > stage[i].subpoints) continue;
        SubPointCache& sc = cache[i].sub[j - 1];
        if (with_jacobians ? !sc.jac_ok : !sc.s_ok)
          flow_jobs.push_back({i, tau(i, j), &sc.s, &sc.s_ok, with_jacobians ? &sc.jac : nullptr,
                               with_jacobians ? &sc.jac_ok : nullptr});
      }
  }

  // Queues the balance rows at the knots, the interval ends (at Phi_i) and the sub-points (at s_ij) whose caches
  // miss their values or, with_jacobians, their Jacobians (then with their values); the flows must be in the caches.
  void queue_balance(bool with_jacobians) {
    balance_jobs.clear();  // as in queue_flows()
    // x: the point's 6 states in the cache (the job keeps the pointer)
    const auto queue = [&](int i, const double* x, Vec2& b, bool& b_ok, Mat29& jac, bool& jac_ok) {
      if (with_jacobians ? !jac_ok : !b_ok)
        balance_jobs.push_back({i, x, &b, &b_ok, with_jacobians ? &jac : nullptr, with_jacobians ? &jac_ok : nullptr});
    };
    for (int i = 0; i < static_cast<int>(cache.size()); ++i) {
      IntervalCache& ic = cache[i];
      if (stage[i].balance) queue(i, ic.z.data(), ic.b, ic.b_ok, ic.bjac, ic.bjac_ok);
      if (stage[i].balance_end) queue(i, ic.phi.data(), ic.be, ic.be_ok, ic.bejac, ic.bejac_ok);
      if (stage[i].balance)
        for (SubPointCache& sc : ic.sub) queue(i, sc.s.data(), sc.b, sc.b_ok, sc.bjac, sc.bjac_ok);
    }
  }

  // The flows' and sub-points' Jacobians (with their values) that jacobian_values() reads from the caches, then
  // the balance rows' at the knots, the interval ends and the sub-points.
  void fill_jacobian_caches(Integrator& integrator, const RobotParams& p) {
    queue_flows(true);
    run_flow_jobs(integrator);
    queue_balance(true);
    run_balance_jobs(p);
  }

  // Everything constraints() reads from the caches: the flows and sub-points, then the balance rows at the
  // knots, the interval ends and the sub-points.
  void fill_value_caches(Integrator& integrator, const RobotParams& p) {
    queue_flows(false);
    run_flow_jobs(integrator);
    queue_balance(false);
    run_balance_jobs(p);
  }

  int row_defect(int i) const { return row0[i]; }
  int row_balance(int i) const { return row0[i] + 6; }
  int row_balance_end(int i) const { return row0[i] + (stage[i].balance ? 8 : 6); }
  // Sub-point j = 1..P of interval i: |boxed| box rows, then 2 balance rows if balance is on.
  int subpoint_rows(int i) const { return static_cast<int>(boxed.size()) + (stage[i].balance ? 2 : 0); }
  int row_subpoint(int i, int j) const {
    return row0[i] + 6 + (stage[i].balance ? 2 : 0) + (stage[i].balance_end ? 2 : 0) + (j - 1) * subpoint_rows(i);
  }
  double tau(int i, int j) const { return stage[i].delta * j / (stage[i].subpoints + 1); }
};

MultipleShootingNlp::MultipleShootingNlp(OcpSpec spec, Integrator& integrator)
    : spec_(std::move(spec)), integrator_(integrator), N_(spec_.num_intervals()) {
  const OcpSpec& s = spec_;
  // ---- input checks: one line naming the key ----
  bool unloaded_before = false;
  for (const auto& ph : s.phases) {
    if (ph.intervals < 0) bad_spec(s, "phases." + ph.name + ".intervals", "must be >= 0 (got " + std::to_string(ph.intervals) + ")");
    if (ph.intervals > 0 && !(ph.delta > 0 && std::isfinite(ph.delta)))
      bad_spec(s, "phases." + ph.name + ".delta", "must be finite and > 0 (got " + format_number(ph.delta) + ")");
    // The payload is released once (spec section 7): loaded phases first, so that loaded iff i < k.
    if (ph.intervals > 0 && ph.loaded && unloaded_before)
      bad_spec(s, "phases." + ph.name + ".loaded",
               "a loaded phase after an unloaded one (the payload is released once)");
    unloaded_before = unloaded_before || (ph.intervals > 0 && !ph.loaded);
  }
  if (s.release_knot && (*s.release_knot < 0 || *s.release_knot > N_))
    bad_spec(s, "release_knot", "must lie in [0, " + std::to_string(N_) + "] (got " + std::to_string(*s.release_knot) + ")");
  if (s.release_knot && !std::isfinite(s.x_goal)) bad_spec(s, "x_goal", "must be finite");
  if (s.x_init && !all_finite(*s.x_init)) bad_spec(s, "x_init", "must be finite");
  if (s.x_final && !all_finite(*s.x_final)) bad_spec(s, "x_final", "must be finite");
  if (N_ == 0 && s.x_init && s.x_final) bad_spec(s, "x_final", "with no interval x_init and x_final fix the same knot");
  if (s.x_final && s.zero_final_velocity)
    bad_spec(s, "zero_final_velocity", "redundant with a fixed x_final (its rows would have an empty Jacobian)");
  for (int j = 0; j < kNx; ++j)
    if (std::isnan(s.bounds.x_min(j)) || std::isnan(s.bounds.x_max(j)) || s.bounds.x_min(j) > s.bounds.x_max(j))
      bad_spec(s, "bounds.x[" + std::to_string(j) + "]", "need x_min <= x_max");
  for (int j = 0; j < kNu; ++j)
    if (std::isnan(s.bounds.u_min(j)) || std::isnan(s.bounds.u_max(j)) || s.bounds.u_min(j) > s.bounds.u_max(j))
      bad_spec(s, "bounds.u[" + std::to_string(j) + "]", "need u_min <= u_max");
  if (!s.W.allFinite()) bad_spec(s, "W", "must be finite");
  if (!s.R.allFinite()) bad_spec(s, "R", "must be finite");
  if (!std::isfinite(s.rho)) bad_spec(s, "rho", "must be finite");
  if (s.constraints_at_subpoints < 0 || s.constraints_at_subpoints > 64)
    bad_spec(s, "constraints_at_subpoints", "must lie in [0, 64] (got " + std::to_string(s.constraints_at_subpoints) + ")");

  impl_ = std::make_shared<Impl>(s);
  Impl& d = *impl_;
  d.n = 9 * N_ + 6;
  d.stage = stages(s);
  d.model.resize(N_);
  d.row0.resize(N_);
  d.t.resize(N_ + 1);
  d.t[0] = 0;
  for (int j = 3; j < kNx; ++j)  // the velocities (OcpSpec::constraints_at_subpoints says why not the positions)
    if (std::isfinite(s.bounds.x_min(j)) || std::isfinite(s.bounds.x_max(j))) d.boxed.push_back(j);
  for (int i = 0; i < N_; ++i) {
    d.model[i] = d.stage[i].loaded ? &d.loaded : &d.unloaded;
    d.row0[i] = d.m;
    d.m += 6 + (d.stage[i].balance ? 2 : 0) + (d.stage[i].balance_end ? 2 : 0) + d.stage[i].subpoints * d.subpoint_rows(i);
    d.t[i + 1] = d.t[i] + d.stage[i].delta;
  }
  if (s.release_knot) {
    d.k = *s.release_knot;
    d.row_ballistic = d.m;
    d.m += 1;
  }
  if (s.zero_final_velocity) {
    d.row_final_velocity = d.m;
    d.m += 3;
  }
  d.W2 = s.W + s.W.transpose();
  d.R2 = s.R + s.R.transpose();
  d.rho2 = 2 * s.rho;

  d.cache.resize(N_);
  for (int i = 0; i < N_; ++i) d.cache[i].sub.resize(d.stage[i].subpoints);
  d.hess_parts.resize(N_);
  for (int i = 0; i < N_; ++i) {
    Impl::IntervalHessian& hp = d.hess_parts[i];
    hp.sub_flow.resize(d.stage[i].subpoints);
    hp.sub_balance.resize(d.stage[i].subpoints);
    hp.has_sub_flow.resize(d.stage[i].subpoints);
    hp.has_sub_balance.resize(d.stage[i].subpoints);
  }
  invalidate_cache();  // NaN keys: never equal, so empty

  // ---- Jacobian pattern, row by row with ascending columns (CSR-friendly) ----
  auto& J = d.jac;
  int nnz_intervals = 0;
  for (int i = 0; i < N_; ++i)
    nnz_intervals += 6 * 10 + (d.stage[i].balance ? 18 : 0) + (d.stage[i].balance_end ? 18 : 0) +
                     9 * d.stage[i].subpoints * d.subpoint_rows(i);
  J.rows.reserve(nnz_intervals + 9);
  J.cols.reserve(nnz_intervals + 9);
  auto add_j = [&J](int r, int c) {
    J.rows.push_back(r);
    J.cols.push_back(c);
  };
  for (int i = 0; i < N_; ++i) {
    for (int r = 0; r < 6; ++r) {  // x_{i+1} - Phi_i(x_i, u_i): dense 6x9 block, then identity
      for (int c = 0; c < 9; ++c) add_j(d.row_defect(i) + r, x_index(i) + c);
      add_j(d.row_defect(i) + r, x_index(i + 1) + r);
    }
    if (d.stage[i].balance)
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 9; ++c) add_j(d.row_balance(i) + r, x_index(i) + c);
    if (d.stage[i].balance_end)  // b(Phi_i(x_i, u_i), u_i): dense in (x_i, u_i)
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 9; ++c) add_j(d.row_balance_end(i) + r, x_index(i) + c);
    for (int j = 1; j <= d.stage[i].subpoints; ++j)  // s_ij and b(s_ij, u_i): dense in (x_i, u_i)
      for (int r = 0; r < d.subpoint_rows(i); ++r)
        for (int c = 0; c < 9; ++c) add_j(d.row_subpoint(i, j) + r, x_index(i) + c);
  }
  if (d.row_ballistic >= 0)
    for (int c = 0; c < 6; ++c) add_j(d.row_ballistic, x_index(d.k) + c);
  if (d.row_final_velocity >= 0)
    for (int r = 0; r < 3; ++r) add_j(d.row_final_velocity + r, x_index(N_) + 3 + r);

  // ---- Hessian pattern: block diagonal (x_{i+1} enters the defects linearly, every other row depends
  // on one knot's variables), lower triangle of a dense 9x9 block per knot i < N and a 6x6 block at
  // knot N, column by column ----
  auto& H = d.hess;
  H.rows.reserve(45 * N_ + 21);
  H.cols.reserve(45 * N_ + 21);
  for (int i = 0; i <= N_; ++i) {
    const int b = i < N_ ? 9 : 6;
    for (int c = 0; c < b; ++c)
      for (int r = c; r < b; ++r) {
        H.rows.push_back(x_index(i) + r);
        H.cols.push_back(x_index(i) + c);
      }
  }

  // ---- stage view over the same rows: interval i's defects, then its own rows as path rows ----
  d.layout.stages.resize(N_ + 1);
  for (int i = 0; i <= N_; ++i) {
    StageLayout::Stage& st = d.layout.stages[i];
    st.x = x_index(i);
    st.nx = 6;
    if (i == N_) {
      st.u = d.n;
      continue;
    }
    st.u = u_index(i);
    st.nu = 3;
    st.dyn = d.row_defect(i);
    st.ndyn = 6;
    // the balance, end and sub-point rows, contiguous after the defects: all functions of (x_i, u_i)
    const int own = (d.stage[i].balance ? 2 : 0) + (d.stage[i].balance_end ? 2 : 0) +
                    d.stage[i].subpoints * d.subpoint_rows(i);
    for (int r = 0; r < own; ++r) st.path.push_back(d.row_defect(i) + 6 + r);
  }
  // the event rows depend on one knot each: path rows of its stage (a bordered extra row would leave the
  // stage recursion blind to the curvature they remove, backends/sqp/sqp_riccati.hpp)
  if (d.row_ballistic >= 0) d.layout.stages[d.k].path.push_back(d.row_ballistic);
  if (d.row_final_velocity >= 0)
    for (int r = 0; r < 3; ++r) d.layout.stages[N_].path.push_back(d.row_final_velocity + r);

  // ---- default start point: x_init (else x_final, else the box midpoint) held at rest, u = 0, clipped
  // into the variable bounds (which also puts the fixed knots at their values) ----
  Vec6 x_rest;
  if (s.x_init) {
    x_rest = *s.x_init;
  } else if (s.x_final) {
    x_rest = *s.x_final;
  } else {
    for (int j = 0; j < kNx; ++j) {
      const double lo = s.bounds.x_min(j), hi = s.bounds.x_max(j);
      const bool fl = std::isfinite(lo), fh = std::isfinite(hi);
      x_rest(j) = fl && fh ? 0.5 * (lo + hi) : fl ? lo : fh ? hi : 0.0;
    }
  }
  x_rest.tail<3>().setZero();
  d.guess.resize(d.n);
  for (int i = 0; i <= N_; ++i) {
    d.guess.segment<6>(x_index(i)) = x_rest;
    if (i < N_) d.guess.segment<3>(u_index(i)).setZero();
  }
  Eigen::VectorXd wl(d.n), wu(d.n), gl(d.m), gu(d.m);
  bounds(wl, wu, gl, gu);
  d.guess = d.guess.cwiseMax(wl).cwiseMin(wu);
}

std::string MultipleShootingNlp::name() const {
  return spec_.name.empty() ? std::string("multiple-shooting") : "multiple-shooting " + spec_.name;
}

int MultipleShootingNlp::num_variables() const { return impl_->n; }
int MultipleShootingNlp::num_constraints() const { return impl_->m; }

void MultipleShootingNlp::bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const {
  const Impl& d = *impl_;
  assert(w_l.size() == d.n && w_u.size() == d.n && g_l.size() == d.m && g_u.size() == d.m);
  const OcpBounds& b = spec_.bounds;
  for (int i = 0; i <= N_; ++i) {
    w_l.segment<6>(x_index(i)) = b.x_min;
    w_u.segment<6>(x_index(i)) = b.x_max;
    if (i < N_) {
      w_l.segment<3>(u_index(i)) = b.u_min;
      w_u.segment<3>(u_index(i)) = b.u_max;
    }
  }
  // A fixed knot is the equal bound pair at its value, even where that value leaves the box: the
  // boundary condition is the problem's definition, the box only a path constraint.
  if (spec_.x_final) {
    w_l.segment<6>(x_index(N_)) = *spec_.x_final;
    w_u.segment<6>(x_index(N_)) = *spec_.x_final;
  }
  if (spec_.x_init) {
    w_l.segment<6>(x_index(0)) = *spec_.x_init;
    w_u.segment<6>(x_index(0)) = *spec_.x_init;
  }
  g_l.setZero();
  g_u.setZero();
  for (int i = 0; i < N_; ++i) {
    if (d.stage[i].balance) g_u.segment<2>(d.row_balance(i)).setConstant(kInf);  // b >= 0 (eq. 11)
    if (d.stage[i].balance_end) g_u.segment<2>(d.row_balance_end(i)).setConstant(kInf);
    for (int j = 1; j <= d.stage[i].subpoints; ++j) {
      const int r0 = d.row_subpoint(i, j);
      for (std::size_t a = 0; a < d.boxed.size(); ++a) {  // x_min <= s_ij <= x_max, component by component
        g_l(r0 + static_cast<int>(a)) = b.x_min(d.boxed[a]);
        g_u(r0 + static_cast<int>(a)) = b.x_max(d.boxed[a]);
      }
      if (d.stage[i].balance) g_u.segment<2>(r0 + static_cast<int>(d.boxed.size())).setConstant(kInf);
    }
  }
}

void MultipleShootingNlp::initial_point(VecRef w0) const {
  assert(w0.size() == impl_->n);
  w0 = impl_->guess;
}

void MultipleShootingNlp::set_initial_guess(const Eigen::VectorXd& w0) {
  if (w0.size() != impl_->n)
    throw std::invalid_argument("MultipleShootingNlp::set_initial_guess: w0 has " + std::to_string(w0.size()) +
                                " entries, the NLP " + std::to_string(impl_->n));
  impl_->guess = w0;
}

const Sparsity& MultipleShootingNlp::jacobian_sparsity() const { return impl_->jac; }
const Sparsity& MultipleShootingNlp::hessian_sparsity() const { return impl_->hess; }
bool MultipleShootingNlp::has_exact_hessian() const { return integrator_.has_second_derivatives(); }
const StageLayout* MultipleShootingNlp::stage_layout() const { return &impl_->layout; }

void MultipleShootingNlp::set_reference_derivatives(bool on) {
  impl_->reference_derivatives = on;
  invalidate_cache();
}

void MultipleShootingNlp::invalidate_cache() {
  for (auto& c : impl_->cache) c.z.setConstant(std::numeric_limits<double>::quiet_NaN());
}

// The cost of spec section 7 (stage_cost, terminal_cost), read off w.
double MultipleShootingNlp::objective(CVecRef w) {
  assert(w.size() == impl_->n);
  double f = 0;
  for (int i = 0; i < N_; ++i) f += stage_cost(spec_, w.segment<6>(x_index(i)), w.segment<3>(u_index(i)));
  return f + terminal_cost(spec_, w.segment<6>(x_index(N_)));
}

void MultipleShootingNlp::gradient(CVecRef w, VecRef grad) {
  const Impl& d = *impl_;
  assert(w.size() == d.n && grad.size() == d.n);
  for (int i = 0; i < N_; ++i) {
    const int xi = x_index(i);
    grad(xi) = d.rho2 * w(xi);
    grad.segment<2>(xi + 1).setZero();
    grad.segment<3>(xi + 3).noalias() = d.W2 * w.segment<3>(xi + 3);
    grad.segment<3>(u_index(i)).noalias() = d.R2 * w.segment<3>(u_index(i));
  }
  const int xN = x_index(N_);
  grad.segment<3>(xN).setZero();
  grad.segment<3>(xN + 3).noalias() = d.W2 * w.segment<3>(xN + 3);
}

void MultipleShootingNlp::constraints(CVecRef w, VecRef c) {
  Impl& d = *impl_;
  assert(w.size() == d.n && c.size() == d.m);
  const RobotParams& p = spec_.robot;
  for (int i = 0; i < N_; ++i) d.cache[i].key(w.segment<9>(x_index(i)));
  d.fill_value_caches(integrator_, p);  // every value below is now in the caches
  for (int i = 0; i < N_; ++i) {
    const IntervalCache& ic = d.cache[i];
    c.segment<6>(d.row_defect(i)) = w.segment<6>(x_index(i + 1)) - ic.phi;  // (26b, c)
    if (d.stage[i].balance) c.segment<2>(d.row_balance(i)) = ic.b;          // (26i, j)
    if (d.stage[i].balance_end) c.segment<2>(d.row_balance_end(i)) = ic.be;  // (26i, j) at Phi_i(x_i, u_i) under u_i
    for (int j = 1; j <= d.stage[i].subpoints; ++j) {
      const SubPointCache& sc = ic.sub[j - 1];
      const int r0 = d.row_subpoint(i, j);
      for (std::size_t a = 0; a < d.boxed.size(); ++a) c(r0 + static_cast<int>(a)) = sc.s(d.boxed[a]);
      if (d.stage[i].balance) c.segment<2>(r0 + static_cast<int>(d.boxed.size())) = sc.b;  // (26i, j) at s_ij
    }
  }
  if (d.row_ballistic >= 0) {
    const Vec6 xk = w.segment<6>(x_index(d.k));
    c(d.row_ballistic) = ballistic_residual<double>(p, xk, spec_.x_goal);  // (26d)
  }
  if (d.row_final_velocity >= 0) c.segment<3>(d.row_final_velocity) = w.segment<3>(x_index(N_) + 3);  // (26f)
}

void MultipleShootingNlp::jacobian_values(CVecRef w, VecRef values) {
  Impl& d = *impl_;
  assert(w.size() == d.n && values.size() == d.jac.nnz());
  const RobotParams& p = spec_.robot;
  int e = 0;
  for (int i = 0; i < N_; ++i) d.cache[i].key(w.segment<9>(x_index(i)));
  d.fill_jacobian_caches(integrator_, p);
  for (int i = 0; i < N_; ++i) {
    IntervalCache& ic = d.cache[i];
    flow_derivatives(i);  // a cache hit: filled above
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 9; ++c) values(e++) = -ic.jac(r, c);
      values(e++) = 1.0;
    }
    if (d.stage[i].balance) {
      if (!ic.bjac_ok) {
        d.balance_jacobian(p, d.model[i]->loaded(), ic.z, ic.b, ic.bjac);
        ic.b_ok = ic.bjac_ok = true;
      }
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 9; ++c) values(e++) = ic.bjac(r, c);
    }
    if (d.stage[i].balance_end) {
      end_derivatives(i);
      const Mat29 D = flow_balance_jacobian(ic.bejac, ic.jac);
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 9; ++c) values(e++) = D(r, c);
    }
    for (int j = 1; j <= d.stage[i].subpoints; ++j) {
      subpoint_derivatives(i, j);
      const SubPointCache& sc = ic.sub[j - 1];
      for (int a : d.boxed)
        for (int c = 0; c < 9; ++c) values(e++) = sc.jac(a, c);
      if (d.stage[i].balance) {
        const Mat29 D = flow_balance_jacobian(sc.bjac, sc.jac);
        for (int r = 0; r < 2; ++r)
          for (int c = 0; c < 9; ++c) values(e++) = D(r, c);
      }
    }
  }
  if (d.row_ballistic >= 0) {
    Vec9 z = Vec9::Zero();
    z.head<6>() = w.segment<6>(x_index(d.k));
    const VecS<AD1, kNz> za = seed_ad1(z);
    const AD1 g = ballistic_residual<AD1>(p, za.head<6>().eval(), spec_.x_goal);
    for (int c = 0; c < 6; ++c) values(e++) = g.derivatives()(c);
  }
  if (d.row_final_velocity >= 0)
    for (int r = 0; r < 3; ++r) values(e++) = 1.0;
  assert(e == d.jac.nnz());
}

void MultipleShootingNlp::hessian_values(CVecRef w, double sigma, CVecRef lambda, VecRef values) {
  Impl& d = *impl_;
  assert(w.size() == d.n && lambda.size() == d.m && values.size() == d.hess.nnz());
  if (!integrator_.has_second_derivatives())
    throw std::logic_error("MultipleShootingNlp::hessian_values: integrator '" + integrator_.name() +
                           "' gives no second derivatives (use a quasi-Newton Hessian)");
  const RobotParams& p = spec_.robot;
  // jobs an earlier call left queued when an evaluation threw: they must not add into this call's blocks
  d.flow_hessian_jobs.clear();
  d.balance_hessian_jobs.clear();

  // Ballistic term lambda_g g''(x_k) (6x6), added to knot k's block below.
  Mat6 Hg = Mat6::Zero();
  const double lg = d.row_ballistic >= 0 ? lambda(d.row_ballistic) : 0.0;
  if (lg != 0.0) {
    Vec9 z = Vec9::Zero();
    z.head<6>() = w.segment<6>(x_index(d.k));
    const VecS<AD2, kNz> za = seed_ad2(z);
    const AD2 g = ballistic_residual<AD2>(p, za.head<6>().eval(), spec_.x_goal);
    Hg = lg * hessian_of(g).topLeftCorner<6, 6>();
  }

  // The second derivatives of the flows and balance rows, queued per interval and evaluated in batches, then
  // summed into each z_i's block in a fixed order.
  for (int i = 0; i < N_; ++i) {
    Impl::IntervalHessian& hp = d.hess_parts[i];
    const Vec9 z = w.segment<9>(x_index(i));
    const bool end_rows = d.stage[i].balance_end;
    if (d.stage[i].subpoints > 0 || end_rows) d.cache[i].key(z);
    // Defect x_{i+1} - Phi_i: its second derivative is -Phi_i'' (x_{i+1} enters linearly). The end rows
    // l_e^T b(Phi_i(z), u_i) weigh the same flow with db/ds^T l_e (add_flow_balance_curvature): one
    // flow Hessian with the combined weights mu - db/ds^T l_e serves both.
    Vec6 mu = lambda.segment<6>(d.row_defect(i));
    const Vec2 le = end_rows ? Vec2(lambda.segment<2>(d.row_balance_end(i))) : Vec2::Zero();
    hp.has_end_balance = !le.isZero(0.0);
    if (hp.has_end_balance) {
      end_derivatives(i);
      const IntervalCache& ic = d.cache[i];
      mu.noalias() -= ic.bejac.leftCols<6>().transpose() * le;
      Vec9 zs;
      zs << ic.phi, z.tail<3>();
      d.balance_hessian_jobs.push_back({i, zs, le, &hp.end_balance});
    }
    hp.has_flow = !mu.isZero(0.0);
    if (hp.has_flow) d.flow_hessian_jobs.push_back({i, d.stage[i].delta, z, mu, &hp.flow});
    const Vec2 lb = d.stage[i].balance ? Vec2(lambda.segment<2>(d.row_balance(i))) : Vec2::Zero();
    hp.has_balance = !lb.isZero(0.0);
    if (hp.has_balance) d.balance_hessian_jobs.push_back({i, z, lb, &hp.balance});
    for (int j = 1; j <= d.stage[i].subpoints; ++j) queue_subpoint_hessian(i, j, lambda);
  }
  d.run_flow_hessian_jobs(integrator_);
  d.run_balance_hessian_jobs(p);

  int e = 0;
  Mat9 H;
  for (int i = 0; i < N_; ++i) {
    const Impl::IntervalHessian& hp = d.hess_parts[i];
    H.setZero();
    H(0, 0) = sigma * d.rho2;
    H.block<3, 3>(3, 3) = sigma * d.W2;
    H.block<3, 3>(6, 6) = sigma * d.R2;
    if (hp.has_end_balance) Impl::add_flow_balance_curvature(d.cache[i].jac, hp.end_balance, H);
    if (hp.has_flow) H -= hp.flow;
    if (hp.has_balance) H += hp.balance;
    for (int j = 0; j < d.stage[i].subpoints; ++j) {
      if (hp.has_sub_flow[j]) H += hp.sub_flow[j];
      if (hp.has_sub_balance[j]) Impl::add_flow_balance_curvature(d.cache[i].sub[j].jac, hp.sub_balance[j], H);
    }
    if (i == d.k) H.topLeftCorner<6, 6>() += Hg;
    for (int c = 0; c < 9; ++c)
      for (int r = c; r < 9; ++r) values(e++) = H(r, c);
  }
  Mat6 HN = Mat6::Zero();
  HN.block<3, 3>(3, 3) = sigma * d.W2;
  if (d.k == N_) HN += Hg;
  for (int c = 0; c < 6; ++c)
    for (int r = c; r < 6; ++r) values(e++) = HN(r, c);
  assert(e == d.hess.nnz());
}

// s_ij, ds_ij/dz_i and (with balance) db/d(s, u) at (s_ij, u_i), for the cached z_i (key() called).
void MultipleShootingNlp::subpoint_derivatives(int i, int j) {
  Impl& d = *impl_;
  IntervalCache& ic = d.cache[i];
  SubPointCache& sc = ic.sub[j - 1];
  if (!sc.jac_ok) {
    sc.s_ok = false;  // step() may leave s half written if it throws
    integrator_.step(*d.model[i], ic.z.head<6>(), ic.z.tail<3>(), d.tau(i, j), sc.s, &sc.jac);
    sc.s_ok = sc.jac_ok = true;
  }
  if (d.stage[i].balance && !sc.bjac_ok) {
    Vec9 zs;
    zs << sc.s, ic.z.tail<3>();
    d.balance_jacobian(spec_.robot, d.model[i]->loaded(), zs, sc.b, sc.bjac);
    sc.b_ok = sc.bjac_ok = true;
  }
}

// Queues the second derivative of the sub-point rows' l^T [s_ij(z)_boxed; b(s_ij(z), u_i)] in z_i: with
// mu = l_box (scattered on the boxed components) + db/ds^T l_b, it is mu^T s'' (the flow's Hessian over tau_j)
// + J^T (l_b^T b'') J, where J = d(s, u)/dz = [ds/dz; 0 I] (hessian_values() adds the chain).
void MultipleShootingNlp::queue_subpoint_hessian(int i, int j, CVecRef lambda) {
  Impl& d = *impl_;
  Impl::IntervalHessian& hp = d.hess_parts[i];
  hp.has_sub_flow[j - 1] = hp.has_sub_balance[j - 1] = 0;
  const int r0 = d.row_subpoint(i, j);
  const int nb = static_cast<int>(d.boxed.size());
  const bool bal = d.stage[i].balance;
  const Vec2 lb = bal ? Vec2(lambda.segment<2>(r0 + nb)) : Vec2::Zero();
  Vec6 mu = Vec6::Zero();
  for (int a = 0; a < nb; ++a) mu(d.boxed[a]) += lambda(r0 + a);
  if (mu.isZero(0.0) && lb.isZero(0.0)) return;
  subpoint_derivatives(i, j);  // the caller has keyed interval i's cache at w
  const SubPointCache& sc = d.cache[i].sub[j - 1];
  const Vec9& z = d.cache[i].z;
  if (bal) mu += sc.bjac.leftCols<6>().transpose() * lb;
  if (!mu.isZero(0.0)) {
    hp.has_sub_flow[j - 1] = 1;
    d.flow_hessian_jobs.push_back({i, d.tau(i, j), z, mu, &hp.sub_flow[j - 1]});
  }
  if (!lb.isZero(0.0)) {
    hp.has_sub_balance[j - 1] = 1;
    Vec9 zs;
    zs << sc.s, z.tail<3>();
    d.balance_hessian_jobs.push_back({i, zs, lb, &hp.sub_balance[j - 1]});
  }
}

// Phi_i and dPhi_i/dz_i for the cached z_i (key() called): the defect's integration, which the end rows share.
void MultipleShootingNlp::flow_derivatives(int i) {
  Impl& d = *impl_;
  IntervalCache& ic = d.cache[i];
  if (ic.jac_ok) return;
  ic.phi_ok = false;  // step() may leave phi half written if it throws
  integrator_.step(*d.model[i], ic.z.head<6>(), ic.z.tail<3>(), d.stage[i].delta, ic.phi, &ic.jac);
  ic.phi_ok = ic.jac_ok = true;
}

// Phi_i, dPhi_i/dz_i and db/d(s, u) at (Phi_i, u_i) for the end rows, for the cached z_i (key() called):
// the defect's own integration, no other.
void MultipleShootingNlp::end_derivatives(int i) {
  Impl& d = *impl_;
  IntervalCache& ic = d.cache[i];
  flow_derivatives(i);
  if (!ic.bejac_ok) {
    Vec9 zs;
    zs << ic.phi, ic.z.tail<3>();
    d.balance_jacobian(spec_.robot, d.model[i]->loaded(), zs, ic.be, ic.bejac);
    ic.be_ok = ic.bejac_ok = true;
  }
}

Trajectory MultipleShootingNlp::unpack(const Eigen::VectorXd& w) const {
  if (w.size() != impl_->n)
    throw std::invalid_argument("MultipleShootingNlp::unpack: w has " + std::to_string(w.size()) +
                                " entries, the NLP " + std::to_string(impl_->n));
  Trajectory tr;
  tr.t = impl_->t;
  tr.x.resize(N_ + 1);
  tr.u.resize(N_);
  for (int i = 0; i <= N_; ++i) {
    tr.x[i] = w.segment<6>(x_index(i));
    if (i < N_) tr.u[i] = w.segment<3>(u_index(i));
  }
  return tr;
}

Eigen::VectorXd MultipleShootingNlp::pack(const Trajectory& traj) const {
  if (static_cast<int>(traj.x.size()) != N_ + 1 || static_cast<int>(traj.u.size()) != N_)
    throw std::invalid_argument("MultipleShootingNlp::pack: trajectory has " + std::to_string(traj.x.size()) +
                                " states and " + std::to_string(traj.u.size()) + " inputs, the NLP needs " +
                                std::to_string(N_ + 1) + " and " + std::to_string(N_));
  Eigen::VectorXd w(impl_->n);
  for (int i = 0; i <= N_; ++i) {
    w.segment<6>(x_index(i)) = traj.x[i];
    if (i < N_) w.segment<3>(u_index(i)) = traj.u[i];
  }
  return w;
}

}  // namespace tb
