// The planar mobile manipulator's kinematics and dynamics (spec sections 2-5, paper eqs. 1-16).
//
// Written once, templated on the scalar S (double, AD1, AD2 from problem/model/ad.hpp, and the tracing scalar
// Trace that records the tape of problem/model/tape.hpp), so values and exact derivatives come from the same code. Free functions over an immutable RobotParams.
//
// Coordinates (spec section 1): q = (x_b, z_b, theta_y, q1, q2), reduced q_r = (x_b, q1, q2),
// state x = (q_r, qd_r), input u = (u_w, u1, u2). Angles turn +x towards +z.
#pragma once

#include <cmath>

#include "problem/model/ad.hpp"
#include "problem/model/robot.hpp"
#include "problem/model/tape.hpp"

namespace tb {

template <class S>
using V2 = Eigen::Matrix<S, 2, 1>;
template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using V5 = Eigen::Matrix<S, 5, 1>;
template <class S>
using V6 = Eigen::Matrix<S, 6, 1>;
template <class S>
using M3 = Eigen::Matrix<S, 3, 3>;
template <class S>
using M5 = Eigen::Matrix<S, 5, 5>;
template <class S>
using M23 = Eigen::Matrix<S, 2, 3>;

namespace detail {

/// One rigid body of the planar chain, seen as a point (its CoM) with mass and inertia.
/// Its CoM is p0 + sum_k L_k e(A_level(k) + alpha_k), e(a) = (cos a, sin a), where
/// A_0 = theta_y, A_1 = theta_y + q1, A_2 = theta_y + q1 + q2 (spec section 2).
struct Term {
  double L;      // length
  double alpha;  // constant angle offset
  int level;     // which absolute angle it rotates with
};

template <class S>
struct BodyKinematics {
  V2<S> p;                        // CoM position
  Eigen::Matrix<S, 2, 5> Jv;      // d p / d q
  V2<S> a_bias;                   // Jv_dot * qd (acceleration with qdd = 0)
};

/// Position, Jacobian and bias acceleration of a point given as a sum of terms.
template <class S, std::size_t K>
BodyKinematics<S> point_kinematics(const std::array<Term, K>& terms, const V5<S>& q, const V5<S>& qd) {
  using std::cos;
  using std::sin;
  BodyKinematics<S> out;
  const S A[3] = {q(2), q(2) + q(3), q(2) + q(3) + q(4)};
  const S W[3] = {qd(2), qd(2) + qd(3), qd(2) + qd(3) + qd(4)};
  out.p << q(0), q(1);
  out.Jv.setZero();
  out.Jv(0, 0) = S(1.0);
  out.Jv(1, 1) = S(1.0);
  out.a_bias.setZero();
  for (const Term& t : terms) {
    const S a = A[t.level] + S(t.alpha);
    const S c = cos(a), s = sin(a);
    const S L(t.L);
    out.p(0) += L * c;
    out.p(1) += L * s;
    // d/dA of L e(a) is L e_perp(a) = L (-sin a, cos a); it enters every angle coordinate up to `level`.
    for (int j = 0; j <= t.level; ++j) {
      out.Jv(0, 2 + j) -= L * s;
      out.Jv(1, 2 + j) += L * c;
    }
    // Centripetal part: d/dt (L W e_perp) with qdd = 0 is -L W^2 e(a).
    const S w2 = W[t.level] * W[t.level];
    out.a_bias(0) -= L * w2 * c;
    out.a_bias(1) -= L * w2 * s;
  }
  return out;
}

}  // namespace detail

/// Bodies of the chain, built from the robot's parameters (spec section 2, DH table 1).
/// Index: 0 base, 1 link 1, 2 link 2, 3 payload (only when loaded).
struct BodyTable {
  std::array<detail::Term, 2> base;
  std::array<detail::Term, 2> link1;
  std::array<detail::Term, 3> link2;
  std::array<detail::Term, 3> ee;
  std::array<detail::Term, 1> shoulder;
  std::array<detail::Term, 2> elbow;
  explicit BodyTable(const RobotParams& p)
      : base{{{p.c_bx, 0.0, 0}, {p.c_bz, M_PI / 2, 0}}},
        link1{{{p.a3, p.psi, 0}, {p.c1, 0.0, 1}}},
        link2{{{p.a3, p.psi, 0}, {p.h1, 0.0, 1}, {p.c2, 0.0, 2}}},
        ee{{{p.a3, p.psi, 0}, {p.h1, 0.0, 1}, {p.h2, 0.0, 2}}},
        shoulder{{{p.a3, p.psi, 0}}},
        elbow{{{p.a3, p.psi, 0}, {p.h1, 0.0, 1}}} {}
};

/// Full generalized coordinates (x_b, 0, 0, q1, q2) of a ground state's reduced coordinates.
template <class S>
V5<S> full_q(const V3<S>& q_r) {
  V5<S> q;
  q << q_r(0), S(0.0), S(0.0), q_r(1), q_r(2);
  return q;
}

/// Inertia matrix B(q) (5x5) and the vector n(q, qd) = C(q, qd) qd + dV/dq (paper eq. 3),
/// from T = 1/2 sum_j (m_j |v_cj|^2 + I_j w_j^2), V = g sum_j m_j z_cj (spec section 3).
/// B = sum_j m_j Jv_j^T Jv_j + I_j Jw_j^T Jw_j; n = sum_j Jv_j^T m_j (a_bias_j + (0, g)),
/// since the angular Jacobians are constant (planar chain).
template <class S>
void mass_matrix_and_bias(const RobotParams& p, const V5<S>& q, const V5<S>& qd, bool loaded, M5<S>* B,
                          V5<S>* n) {
  const BodyTable bt(p);
  if (B) B->setZero();
  if (n) n->setZero();
  auto add_body = [&](const auto& kin, double m, double I, int level) {
    const S ms(m);
    if (B) {
      B->noalias() += ms * kin.Jv.transpose() * kin.Jv;
      if (level >= 0 && I != 0.0) {
        // Angular velocity w = theta_y_dot (+ q1_dot (+ q2_dot)): Jw has ones up to `level`.
        for (int a = 0; a <= level; ++a)
          for (int b = 0; b <= level; ++b) (*B)(2 + a, 2 + b) += S(I);
      }
    }
    if (n) {
      V2<S> f = kin.a_bias;
      f(1) += S(p.g);
      n->noalias() += ms * kin.Jv.transpose() * f;
    }
  };
  add_body(detail::point_kinematics(bt.base, q, qd), p.m_b, p.I_b, 0);
  add_body(detail::point_kinematics(bt.link1, q, qd), p.m1, p.I1, 1);
  add_body(detail::point_kinematics(bt.link2, q, qd), p.m2, p.I2, 2);
  if (loaded) add_body(detail::point_kinematics(bt.ee, q, qd), p.m_p, 0.0, -1);
}

template <class S>
M5<S> mass_matrix(const RobotParams& p, const V5<S>& q, bool loaded) {
  M5<S> B;
  V5<S> qd = V5<S>::Zero();
  mass_matrix_and_bias<S>(p, q, qd, loaded, &B, nullptr);
  return B;
}

template <class S>
V5<S> bias_forces(const RobotParams& p, const V5<S>& q, const V5<S>& qd, bool loaded) {
  V5<S> n;
  mass_matrix_and_bias<S>(p, q, qd, loaded, nullptr, &n);
  return n;
}

/// Potential energy V(q) = g sum_j m_j z_cj and kinetic energy T = 1/2 qd^T B qd.
template <class S>
S potential_energy(const RobotParams& p, const V5<S>& q, bool loaded) {
  const BodyTable bt(p);
  const V5<S> z = V5<S>::Zero();
  S V = S(p.m_b * p.g) * detail::point_kinematics(bt.base, q, z).p(1) +
        S(p.m1 * p.g) * detail::point_kinematics(bt.link1, q, z).p(1) +
        S(p.m2 * p.g) * detail::point_kinematics(bt.link2, q, z).p(1);
  if (loaded) V += S(p.m_p * p.g) * detail::point_kinematics(bt.ee, q, z).p(1);
  return V;
}

template <class S>
S kinetic_energy(const RobotParams& p, const V5<S>& q, const V5<S>& qd, bool loaded) {
  return S(0.5) * qd.dot(mass_matrix<S>(p, q, loaded) * qd);
}

/// Centre of mass of the whole robot (world frame).
template <class S>
V2<S> center_of_mass(const RobotParams& p, const V5<S>& q, bool loaded) {
  const BodyTable bt(p);
  const V5<S> z = V5<S>::Zero();
  V2<S> c = S(p.m_b) * detail::point_kinematics(bt.base, q, z).p +
            S(p.m1) * detail::point_kinematics(bt.link1, q, z).p +
            S(p.m2) * detail::point_kinematics(bt.link2, q, z).p;
  if (loaded) c += S(p.m_p) * detail::point_kinematics(bt.ee, q, z).p;
  return c / S(p.total_mass(loaded));
}

/// End-effector position p_e = sigma(q_r) (paper eq. 15, spec section 2), on the ground.
template <class S>
V2<S> ee_position(const RobotParams& p, const V3<S>& q_r) {
  const BodyTable bt(p);
  const V5<S> q = full_q<S>(q_r);
  return detail::point_kinematics(bt.ee, q, V5<S>::Zero().eval()).p;
}

/// End-effector Jacobian J = d sigma / d q_r (2x3, paper eq. 15).
template <class S>
M23<S> ee_jacobian(const RobotParams& p, const V3<S>& q_r) {
  const BodyTable bt(p);
  const V5<S> q = full_q<S>(q_r);
  const auto kin = detail::point_kinematics(bt.ee, q, V5<S>::Zero().eval());
  M23<S> J;
  J.col(0) = kin.Jv.col(0);
  J.col(1) = kin.Jv.col(3);
  J.col(2) = kin.Jv.col(4);
  return J;
}

/// End-effector velocity pd_e = J(q_r) qd_r (paper eq. 15).
template <class S>
V2<S> ee_velocity(const RobotParams& p, const V6<S>& x) {
  const V3<S> q_r = x.template head<3>();
  const V3<S> qd_r = x.template tail<3>();
  return ee_jacobian<S>(p, q_r) * qd_r;
}

/// Everything the ground dynamics gives at one (x, u).
template <class S>
struct GroundDynamics {
  M3<S> M;        ///< reduced inertia M = Q_r B Q_r^T (eq. 5)
  V3<S> m;        ///< reduced bias m = Q_r n (eq. 5)
  V3<S> qdd_r;    ///< reduced accelerations (eq. 5)
  V2<S> lambda;   ///< contact reaction (lambda_z [N], lambda_theta [N m]) (eq. 6)
};

/// Solves M y = b for a symmetric positive definite 3x3 M by an explicit Cholesky
/// factorization (plain arithmetic, so it works for every scalar type).
template <class S>
V3<S> spd_solve3(const M3<S>& M, const V3<S>& b) {
  using std::sqrt;
  const S l00 = sqrt(M(0, 0));
  const S l10 = M(1, 0) / l00;
  const S l20 = M(2, 0) / l00;
  const S l11 = sqrt(M(1, 1) - l10 * l10);
  const S l21 = (M(2, 1) - l20 * l10) / l11;
  const S l22 = sqrt(M(2, 2) - l20 * l20 - l21 * l21);
  const S y0 = b(0) / l00;
  const S y1 = (b(1) - l10 * y0) / l11;
  const S y2 = (b(2) - l20 * y0 - l21 * y1) / l22;
  V3<S> x;
  x(2) = y2 / l22;
  x(1) = (y1 - l21 * x(2)) / l11;
  x(0) = (y0 - l10 * x(1) - l20 * x(2)) / l00;
  return x;
}

/// Reduced forward dynamics (eq. 5) and contact reaction (eq. 6) on the ground, where
/// z_b = theta_y = 0 and their rates are 0: qdd_r = M^{-1}(E u - m), lambda = Q_f B Q_r^T qdd_r + Q_f n,
/// E = Q_r S = diag(1/r_w, 1, 1).
template <class S>
GroundDynamics<S> ground_dynamics(const RobotParams& p, const V6<S>& x, const V3<S>& u, bool loaded) {
  static constexpr int r[3] = {0, 3, 4};  // Q_r selects x_b, q1, q2
  static constexpr int f[2] = {1, 2};     // Q_f selects z_b, theta_y
  const V5<S> q = full_q<S>(x.template head<3>().eval());
  const V5<S> qd = full_q<S>(x.template tail<3>().eval());
  M5<S> B;
  V5<S> n;
  mass_matrix_and_bias<S>(p, q, qd, loaded, &B, &n);
  GroundDynamics<S> out;
  for (int i = 0; i < 3; ++i) {
    out.m(i) = n(r[i]);
    for (int j = 0; j < 3; ++j) out.M(i, j) = B(r[i], r[j]);
  }
  V3<S> Eu;
  Eu << u(0) / S(p.r_w), u(1), u(2);
  out.qdd_r = spd_solve3<S>(out.M, (Eu - out.m).eval());
  for (int i = 0; i < 2; ++i) {
    out.lambda(i) = n(f[i]);
    for (int j = 0; j < 3; ++j) out.lambda(i) += B(f[i], r[j]) * out.qdd_r(j);
  }
  return out;
}

/// State derivative x_dot = phi(x, u) = (qd_r, qdd_r) (eq. 5).
template <class S>
V6<S> state_derivative(const RobotParams& p, const V6<S>& x, const V3<S>& u, bool loaded) {
  V6<S> xd;
  xd.template head<3>() = x.template tail<3>();
  xd.template tail<3>() = ground_dynamics<S>(p, x, u, loaded).qdd_r;
  return xd;
}

/// Balance margins b(x, u) = (mu_r, mu_f), both required >= 0 (eqs. 10-11, spec section 4):
/// mu_r = lambda_theta - p_r lambda_z, mu_f = p_f lambda_z - lambda_theta.
template <class S>
V2<S> balance_margins_from_lambda(const RobotParams& p, const V2<S>& lambda) {
  V2<S> b;
  b(0) = lambda(1) - S(p.p_r) * lambda(0);
  b(1) = S(p.p_f) * lambda(0) - lambda(1);
  return b;
}

template <class S>
V2<S> balance_margins(const RobotParams& p, const V6<S>& x, const V3<S>& u, bool loaded) {
  return balance_margins_from_lambda<S>(p, ground_dynamics<S>(p, x, u, loaded).lambda);
}

/// ZMP relative to the driving-wheel contact, x_zmp = lambda_theta / lambda_z (eq. 13).
template <class S>
S zmp(const V2<S>& lambda) {
  return lambda(1) / lambda(0);
}

/// Ballistic flight of the ball released at state x (paper eqs. 1-2, 16; spec section 5).
template <class S>
struct Ballistic {
  V2<S> p0;      ///< release position (x0, z0) = p_e
  V2<S> v0;      ///< release velocity (xd0, zd0) = J qd_r
  S t_f;         ///< flight time to z = 0
  S x_land;      ///< landing x
};

template <class S>
Ballistic<S> ballistic(const RobotParams& p, const V6<S>& x) {
  using std::sqrt;
  Ballistic<S> b;
  b.p0 = ee_position<S>(p, x.template head<3>().eval());
  b.v0 = ee_velocity<S>(p, x);
  const S g(p.g);
  const S a = b.v0(1) / g;
  b.t_f = a + sqrt(a * a + S(2.0) * b.p0(1) / g);
  b.x_land = b.p0(0) + b.v0(0) * b.t_f;
  return b;
}

/// Ballistic residual g(x) = x_land - x_goal (eq. 2, 16).
template <class S>
S ballistic_residual(const RobotParams& p, const V6<S>& x, double x_goal) {
  return ballistic<S>(p, x).x_land - S(x_goal);
}

/// The tapes (problem/model/tape.hpp) of the model's functions of a stage z = (x, u) (9 inputs), recorded from
/// the templates above with the tracing scalar: x_dot = phi(x, u) (eq. 5, 6 outputs) and the balance margins
/// b(x, u) (eqs. 10-11, 2 outputs).
Tape record_state_derivative_tape(const RobotParams& p, bool loaded);
Tape record_balance_tape(const RobotParams& p, bool loaded);

// The model's entry points for the four scalars are instantiated once, in model_instances.cpp: every
// other file that calls them (the transcription, the integrators' users, the tests) links these instead of
// compiling its own copy of the AD2 dynamics, which is most of the build's compile time.
#define TB_MODEL_INSTANCES(EXTERN, S)                                                                  \
  EXTERN template GroundDynamics<S> ground_dynamics<S>(const RobotParams&, const V6<S>&, const V3<S>&, bool); \
  EXTERN template V6<S> state_derivative<S>(const RobotParams&, const V6<S>&, const V3<S>&, bool);       \
  EXTERN template V2<S> balance_margins<S>(const RobotParams&, const V6<S>&, const V3<S>&, bool);        \
  EXTERN template Ballistic<S> ballistic<S>(const RobotParams&, const V6<S>&);                            \
  EXTERN template S ballistic_residual<S>(const RobotParams&, const V6<S>&, double);                      \
  EXTERN template void mass_matrix_and_bias<S>(const RobotParams&, const V5<S>&, const V5<S>&, bool, M5<S>*, V5<S>*);
TB_MODEL_INSTANCES(extern, double)
TB_MODEL_INSTANCES(extern, AD1)
TB_MODEL_INSTANCES(extern, AD2)
TB_MODEL_INSTANCES(extern, Trace)

}  // namespace tb
