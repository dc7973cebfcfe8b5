#include "bench/lib/model_report.hpp"

#include <string>

namespace tb {
namespace {

using json = nlohmann::ordered_json;

template <class Derived>
json to_json(const Eigen::MatrixBase<Derived>& m) {
  json out = json::array();
  if (m.cols() == 1) {
    for (int i = 0; i < m.rows(); ++i) out.push_back(m(i, 0));
    return out;
  }
  for (int i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    out.push_back(row);
  }
  return out;
}

}  // namespace

Vec3 holding_input(const RobotParams& p, const Vec6& x, bool loaded) {
  const Vec5 q = full_q<double>(x.head<3>().eval());
  const Vec5 n_rest = bias_forces<double>(p, q, Vec5::Zero().eval(), loaded);
  return Vec3(0.0, n_rest(3), n_rest(4));
}

json model_report(const RobotParams& p, const Vec6& x, const Vec3& u, bool loaded, std::optional<double> goal) {
  const Vec5 q = full_q<double>(x.head<3>().eval()), qd = full_q<double>(x.tail<3>().eval());
  Mat5 B;
  Vec5 n;
  mass_matrix_and_bias<double>(p, q, qd, loaded, &B, &n);
  const GroundDynamics<double> gd = ground_dynamics<double>(p, x, u, loaded);
  const Vec2 mu = balance_margins_from_lambda<double>(p, gd.lambda);
  const Ballistic<double> bal = ballistic<double>(p, x);

  json out;
  out["robot"] = p.name;
  out["loaded"] = loaded;
  out["x"] = to_json(x);
  out["u"] = to_json(u);
  out["B"] = to_json(B);
  out["n"] = to_json(n);
  out["M"] = to_json(gd.M);
  out["qdd_r"] = to_json(gd.qdd_r);
  out["lambda"] = to_json(gd.lambda);
  out["mu_r"] = mu(0);
  out["mu_f"] = mu(1);
  out["zmp"] = zmp<double>(gd.lambda);
  out["p_e"] = to_json(bal.p0);
  out["v_e"] = to_json(bal.v0);
  json b;
  b["t_f"] = bal.t_f;
  b["x_land"] = bal.x_land;
  if (goal) b["residual"] = bal.x_land - *goal;
  out["ballistic"] = b;
  json params;
  for (const std::string& name : robot_param_names()) params[name] = robot_param(p, name);
  out["params"] = params;
  return out;
}

}  // namespace tb
