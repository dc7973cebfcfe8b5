// The robot model's quantities at one state and input, as `throwbench model` prints them.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

#include "problem/model/model.hpp"
#include "problem/model/robot.hpp"

namespace tb {

/// u_w = 0 and the arm torques that cancel gravity at x's configuration (the arm held at rest).
Vec3 holding_input(const RobotParams& p, const Vec6& x, bool loaded);

/// One JSON object on the ground (z_b = theta_y = 0) at state x and input u: robot, loaded, x, u, B, n (eq. 3),
/// M, qdd_r (eq. 5), lambda (eq. 6), mu_r, mu_f (eq. 10), zmp (eq. 13), p_e, v_e (eq. 15), ballistic
/// {t_f, x_land[, residual]} (eqs. 1-2, 16; residual = x_land - goal when a goal is given) and params.
/// Values undefined at x (e.g. t_f with the end effector below the ground) are NaN, which prints as null.
nlohmann::ordered_json model_report(const RobotParams& p, const Vec6& x, const Vec3& u, bool loaded,
                                    std::optional<double> goal);

}  // namespace tb
