// The robot as a MuJoCo model with real contacts (MJCF built from RobotParams): an independent
// reference for executing a plan, not a second copy of problem/model's dynamics.
#pragma once

#include <string>

#include "problem/model/robot.hpp"

namespace tb {

/// Contact and simulation settings of the MJCF. Defaults: stiff contacts (time constant 2 ms, critical
/// damping, impedance 0.99-0.999), MuJoCo's Euler step of 0.25 ms (the time constant is 8 steps, above
/// MuJoCo's rule of at least 2).
struct MjcfOptions {
  double timestep = 2.5e-4;       ///< [s]
  std::string integrator = "RK4"; ///< MuJoCo's integrator: "RK4" or "Euler" (first order: see docs/decisions.md)
  double solref_timeconst = 2e-3; ///< contact and grip stiffness: solref = (timeconst, dampratio) [s]
  double solref_dampratio = 1.0;
  double solimp_dmin = 0.99, solimp_dmax = 0.999, solimp_width = 1e-3;  ///< solimp (dmin, dmax, width [m])
  double wheel_friction = 1.0;    ///< sliding friction of the driving wheel on the ground
  double caster_radius = 0.02;    ///< [m]; the casters are frictionless (condim 1)
  double wheel_mass = 1e-3;       ///< [kg], the wheel body (its rotor): small against the base's 50 kg
  double wheel_inertia = 1e-4;    ///< [kg m^2] about its axle: adds wheel_inertia / r_w^2 = 0.01 kg to x_b
};

/// MJCF of the spec's robot (sections 2, 6) on a ground plane z = 0, in MuJoCo's x-z plane:
/// - body "base" on joints x_b (slide x), z_b (slide z), theta_y (hinge at the driving-wheel contact point,
///   axis -y so that a positive angle turns +x towards +z as in the spec); its frame origin is the
///   driving-wheel contact point, so with z_b = theta_y = 0 the qpos are the spec's coordinates;
/// - the driving wheel: body "wheel" (sphere of radius r_w, friction) on hinge "wheel" (axis +y: a positive
///   torque rolls the robot towards +x) at (0, r_w); the torque u_w on it reaches the ground through friction.
///   With the wheel's inertia small, the ground's horizontal force is u_w / r_w at the contact point, so
///   u_w enters the x_b equation only, as the spec's S (section 3): the motor's reaction on the chassis and
///   the force at the axle cancel in their moment about the contact point;
/// - the casters: frictionless spheres "caster_rear", "caster_front" fixed to the base at x = p_r, p_f;
/// - link1, link2 on hinges q1, q2 (axis -y), without geoms (no contacts); site "ee" at the end effector;
/// - body "ball" (point mass m_p on slide joints ball_x, ball_z, no geom) held at "ee" by the connect
///   equality "grip" until release (deactivate it: the ball then flies under gravity).
/// Explicit inertials everywhere (inertiafromgeom false); bodies' masses are the spec's, plus wheel_mass.
std::string robot_mjcf(const RobotParams& p, const MjcfOptions& o = {});

}  // namespace tb
