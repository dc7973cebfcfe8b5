#include "problem/ocp/ocp.hpp"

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

bool OcpSpec::loaded_at(int i) const {
  const OcpPhase* ph = phase_of(*this, i);
  return ph ? ph->loaded : true;
}

double OcpSpec::delta_at(int i) const {
  const OcpPhase* ph = phase_of(*this, i);
  return ph ? ph->delta : 0.0;
}

double OcpSpec::time_at(int knot) const {
  double t = 0;
  for (int i = 0; i < knot; ++i) t += delta_at(i);
  return t;
}

Mat3 paper_W(const RobotParams& p) {
  Mat3 W = Mat3::Identity();
  W(0, 0) = 1.0 / (p.h1 * p.h2);
  return W;
}

}  // namespace tb
