#include "problem/ocp/ocp.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace tb {

int OcpSpec::num_intervals() const {
  int n = 0;
  for (const auto& ph : phases) n += ph.intervals;
  return n;
}

namespace {
const OcpPhase* phase_of(const OcpSpec& s, int i) {
  int start = 0;
  for (const auto& ph : s.phases) {
    if (i < start + ph.intervals) return &ph;
    start += ph.intervals;
  }
  return s.phases.empty() ? nullptr : &s.phases.back();
}
}  // namespace

int OcpSpec::payload_knot() const {
  int k = 0;
  for (const auto& ph : phases) {
    if (!ph.loaded) break;
    k += ph.intervals;
  }
  return k;
}

bool OcpSpec::loaded_at(int i) const { return loaded_before_release(i, payload_knot()); }

double OcpSpec::delta_at(int i) const {
  const OcpPhase* ph = phase_of(*this, i);
  return ph ? ph->delta : 0.0;
}

double OcpSpec::time_at(int knot) const {
  double t = 0;
  for (int i = 0; i < knot; ++i) t += delta_at(i);
  return t;
}

std::vector<OcpStage> stages(const OcpSpec& spec) {
  const int k = spec.payload_knot();
  std::vector<OcpStage> st;
  st.reserve(static_cast<std::size_t>(std::max(0, spec.num_intervals())));
  for (const auto& ph : spec.phases)
    for (int j = 0; j < ph.intervals; ++j) {
      const int i = static_cast<int>(st.size());
      st.push_back({ph.delta, loaded_before_release(i, k), spec.balance,
                    spec.balance && spec.constraints_at_interval_end, spec.constraints_at_subpoints});
    }
  return st;
}

std::vector<OcpStage> stages(const Trajectory& traj, int release_knot) {
  if (traj.t.size() != traj.u.size() + 1)
    throw std::invalid_argument("stages: trajectory has " + std::to_string(traj.t.size()) + " times for " +
                                std::to_string(traj.u.size()) + " inputs (needs one more time than inputs)");
  std::vector<OcpStage> st(traj.u.size());
  for (std::size_t i = 0; i < st.size(); ++i)
    st[i] = {traj.t[i + 1] - traj.t[i], loaded_before_release(static_cast<int>(i), release_knot), true, false, 0};
  return st;
}

double stage_cost(const OcpSpec& spec, const Vec6& x, const Vec3& u) {
  const Vec3 qd = x.tail<3>();
  return qd.dot(spec.W * qd) + spec.rho * x(0) * x(0) + u.dot(spec.R * u);
}

double terminal_cost(const OcpSpec& spec, const Vec6& x_N) {
  const Vec3 qd = x_N.tail<3>();
  return qd.dot(spec.W * qd);
}

double ocp_cost(const OcpSpec& spec, const Trajectory& traj) {
  if (traj.x.size() != traj.u.size() + 1)
    throw std::invalid_argument("ocp_cost: trajectory has " + std::to_string(traj.x.size()) + " states for " +
                                std::to_string(traj.u.size()) + " inputs (needs one more state than inputs)");
  double f = 0;
  for (std::size_t i = 0; i < traj.u.size(); ++i) f += stage_cost(spec, traj.x[i], traj.u[i]);
  return f + terminal_cost(spec, traj.x.back());
}

Mat3 paper_W(const RobotParams& p) {
  Mat3 W = Mat3::Identity();
  W(0, 0) = 1.0 / (p.h1 * p.h2);
  return W;
}

}  // namespace tb
