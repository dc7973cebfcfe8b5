#include "bench/execute/mjcf.hpp"

#include <cmath>
#include <cstdio>

namespace tb {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string inertial(double cx, double cz, double m, double I) {
  return "<inertial pos=\"" + num(cx) + " 0 " + num(cz) + "\" mass=\"" + num(m) + "\" diaginertia=\"" + num(I) + " " +
         num(I) + " " + num(I) + "\"/>\n";
}

}  // namespace

std::string robot_mjcf(const RobotParams& p, const MjcfOptions& o) {
  const std::string solref = "solref=\"" + num(o.solref_timeconst) + " " + num(o.solref_dampratio) + "\"";
  const std::string solimp = "solimp=\"" + num(o.solimp_dmin) + " " + num(o.solimp_dmax) + " " + num(o.solimp_width) + "\"";
  const std::string soft = solref + " " + solimp;
  const double sx = p.a3 * std::cos(p.psi), sz = p.a3 * std::sin(p.psi);  // shoulder in the base frame
  const double rc = o.caster_radius;
  std::string x;
  x += "<mujoco model=\"throwbench-contacts\">\n";
  x += "<compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  x += "<option timestep=\"" + num(o.timestep) + "\" integrator=\"" + o.integrator + "\" gravity=\"0 0 " + num(-p.g) + "\"/>\n";
  x += "<default><joint armature=\"0\" damping=\"0\" stiffness=\"0\" frictionloss=\"0\" limited=\"false\"/></default>\n";
  x += "<worldbody>\n";
  x += "<geom name=\"ground\" type=\"plane\" size=\"0 0 1\" condim=\"1\" friction=\"" + num(o.wheel_friction) +
       " 0 0\" " + soft + "/>\n";
  x += "<body name=\"base\" pos=\"0 0 0\">\n";
  x += "<joint name=\"x_b\" type=\"slide\" axis=\"1 0 0\"/>\n";
  x += "<joint name=\"z_b\" type=\"slide\" axis=\"0 0 1\"/>\n";
  x += "<joint name=\"theta_y\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0\"/>\n";
  x += inertial(p.c_bx, p.c_bz, p.m_b, p.I_b);
  for (const auto& [name, cx] : {std::pair<const char*, double>{"caster_rear", p.p_r}, {"caster_front", p.p_f}})
    x += std::string("<geom name=\"") + name + "\" type=\"sphere\" size=\"" + num(rc) + "\" pos=\"" + num(cx) + " 0 " +
         num(rc) + "\" condim=\"1\" " + soft + "/>\n";
  x += "<body name=\"wheel\" pos=\"0 0 " + num(p.r_w) + "\">\n";
  x += "<joint name=\"wheel\" type=\"hinge\" axis=\"0 1 0\" pos=\"0 0 0\"/>\n";
  x += inertial(0, 0, o.wheel_mass, o.wheel_inertia);
  x += "<geom name=\"wheel\" type=\"sphere\" size=\"" + num(p.r_w) + "\" condim=\"3\" friction=\"" +
       num(o.wheel_friction) + " 0 0\" " + soft + "/>\n";
  x += "</body>\n";
  x += "<body name=\"link1\" pos=\"" + num(sx) + " 0 " + num(sz) + "\">\n";
  x += "<joint name=\"q1\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0\"/>\n";
  x += inertial(p.c1, 0.0, p.m1, p.I1);
  x += "<body name=\"link2\" pos=\"" + num(p.h1) + " 0 0\">\n";
  x += "<joint name=\"q2\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0\"/>\n";
  x += inertial(p.c2, 0.0, p.m2, p.I2);
  x += "<site name=\"ee\" pos=\"" + num(p.h2) + " 0 0\"/>\n";
  x += "</body>\n</body>\n</body>\n";
  // The ball's body frame sits at the end effector of qpos0 (all joints 0), where "grip" is compiled.
  x += "<body name=\"ball\" pos=\"" + num(sx + p.h1 + p.h2) + " 0 " + num(sz) + "\">\n";
  x += "<joint name=\"ball_x\" type=\"slide\" axis=\"1 0 0\"/>\n";
  x += "<joint name=\"ball_z\" type=\"slide\" axis=\"0 0 1\"/>\n";
  x += inertial(0, 0, p.m_p, 1e-6);
  x += "</body>\n";
  x += "</worldbody>\n";
  x += "<equality><connect name=\"grip\" body1=\"ball\" body2=\"link2\" anchor=\"0 0 0\" " + soft + "/></equality>\n";
  x += "</mujoco>\n";
  return x;
}

}  // namespace tb
