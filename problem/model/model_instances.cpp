// The one instantiation of the model's entry points for double, AD1, AD2 and Trace (model.hpp declares them extern).
#include "problem/model/model.hpp"

namespace tb {

TB_MODEL_INSTANCES(, double)
TB_MODEL_INSTANCES(, AD1)
TB_MODEL_INSTANCES(, AD2)
TB_MODEL_INSTANCES(, Trace)

namespace {

// Traces f(x, u) of a stage z = (x, u). The recording point is a generic state (any one gives the same
// program: the model takes no branch on a traced value).
template <class F>
Tape record_stage_tape(F f) {
  Vec9 z;
  z << 0.0, 0.3, 0.6, 0.1, -0.2, 0.4, 1.0, 2.0, -1.0;
  return Tape::record(z, [&](const std::vector<Trace>& in) {
    V6<Trace> x;
    V3<Trace> u;
    for (int i = 0; i < 6; ++i) x(i) = in[i];
    for (int i = 0; i < 3; ++i) u(i) = in[6 + i];
    const auto y = f(x, u);
    return std::vector<Trace>(y.data(), y.data() + y.size());
  });
}

}  // namespace

Tape record_state_derivative_tape(const RobotParams& p, bool loaded) {
  return record_stage_tape([&](const V6<Trace>& x, const V3<Trace>& u) { return state_derivative<Trace>(p, x, u, loaded); });
}

Tape record_balance_tape(const RobotParams& p, bool loaded) {
  return record_stage_tape([&](const V6<Trace>& x, const V3<Trace>& u) { return balance_margins<Trace>(p, x, u, loaded); });
}

}  // namespace tb
