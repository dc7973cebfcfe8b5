// Writers of one run's results, shared by `solve`, `suite` and `max-range`: the trajectory CSV,
// the summary JSON (whose field names the suite's runs.csv reuses) and the iteration history.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "bench/lib/pipeline.hpp"

namespace tb::cli {

/// trajectory.csv's columns: t, phase, x_b, q1, q2, x_b_dot, q1_dot, q2_dot, u_w, u1, u2, lambda_z,
/// lambda_theta, mu_r, mu_f, zmp.
const std::vector<std::string>& trajectory_columns();

/// One row per knot of `motion` (planned states). `phase` is "throwing" for knots i < release_index
/// and "stopping" from the release knot on: the knot's input, contact reaction (lambda_z [N],
/// lambda_theta [N m], eq. 6), balance margins (mu_r, mu_f [N m], eqs. 10-11) and ZMP ([m], relative to the
/// driving-wheel contact, eq. 13) use that phase's model (loaded / unloaded, spec section 7). The last
/// knot has no input: its u and input-dependent columns are empty. Numbers as %.12g.
void write_trajectory_csv(std::ostream& os, const RobotParams& robot, const Trajectory& motion, int release_index);

/// history.csv's columns: nlp, iter, objective, primal_inf, dual_inf, step.
const std::vector<std::string>& history_columns();
/// The history rows of every NLP of a run (fields as text, in history_columns() order), so that the
/// suite can prefix its run_id.
std::vector<std::vector<std::string>> history_rows(const PipelineResult& r);
void write_history_csv(std::ostream& os, const PipelineResult& r);

/// One NLP's figures. Keys: nlp, num_variables, num_constraints, status, native_status, message,
/// solver_says_success, iterations, objective, primal_inf, dual_inf, wall_s, cpu_s, t_eval_s, t_linalg_s,
/// f_evals, grad_evals, con_evals, jac_evals, hess_evals, rhs_evals, sens_evals, and
/// verified {primal_inf, bound_violation, dual_inf, complementarity, message} (measure_kkt with
/// least-squares multipliers).
nlohmann::json nlp_json(const NlpRun& run);
/// Keys: landing_error_m, min_margin_knots, min_margin_fine, zmp_min_knots, zmp_max_knots, zmp_min_fine,
/// zmp_max_fine, max_bound_violation, final_speed, max_resim_deviation, knots_outside_support (array).
nlohmann::json validation_json(const Validation& v);

/// summary.json: scenario, source, approach, goal, backend, integrator, hessian (the mode used), tol,
/// max_iter, time_limit_s, status (overall: first failure or success), success, solver_says_success,
/// nlps (nlp_json each, so a status per NLP), and over all NLPs the sums objective, iterations, wall_s,
/// cpu_s, t_eval_s, t_linalg_s, f_evals, grad_evals, con_evals, jac_evals, hess_evals, rhs_evals,
/// sens_evals; the maxima primal_inf, dual_inf; motion_cost; release_index, release_time, release_position
/// [x, z], release_velocity [vx, vz], flight_time, landing_x, range; validation (validation_json); message.
/// NaN is written as null.
nlohmann::json summary_json(const PipelineResult& r);

/// A few lines for people: status per NLP, release, landing and validation figures.
std::string human_summary(const PipelineResult& r);

/// Creates `dir` and writes trajectory.csv, summary.json and history.csv into it. Throws
/// std::runtime_error naming the file that could not be written.
void write_run_files(const std::string& dir, const PipelineResult& r);

}  // namespace tb::cli
