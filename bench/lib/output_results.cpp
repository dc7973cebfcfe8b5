#include "bench/lib/output_results.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "problem/model/model.hpp"

namespace tb::cli {

namespace {

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

// JSON has no NaN or infinity: both become null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

void put_line(std::ostream& os, const std::vector<std::string>& fields) {
  for (std::size_t i = 0; i < fields.size(); ++i) os << (i ? "," : "") << fields[i];
  os << "\n";
}

std::ofstream open_out(const std::filesystem::path& p) {
  std::ofstream f(p);
  if (!f) throw std::runtime_error(p.string() + ": cannot open for writing");
  return f;
}

}  // namespace

const std::vector<std::string>& trajectory_columns() {
  static const std::vector<std::string> c = {"t",      "phase",  "x_b",      "q1",           "q2",   "x_b_dot",
                                             "q1_dot", "q2_dot", "u_w",      "u1",           "u2",   "lambda_z",
                                             "lambda_theta",     "mu_r",     "mu_f",         "zmp"};
  return c;
}

void write_trajectory_csv(std::ostream& os, const RobotParams& robot, const Trajectory& motion, int release_index) {
  put_line(os, trajectory_columns());
  for (std::size_t i = 0; i < motion.x.size(); ++i) {
    const bool throwing = static_cast<int>(i) < release_index;
    std::vector<std::string> row = {fmt(i < motion.t.size() ? motion.t[i] : std::nan("")),
                                    throwing ? "throwing" : "stopping"};
    for (int j = 0; j < 6; ++j) row.push_back(fmt(motion.x[i](j)));
    if (i < motion.u.size()) {
      const Vec3& u = motion.u[i];
      const GroundDynamics<double> gd = ground_dynamics<double>(robot, motion.x[i], u, throwing);
      const Vec2 b = balance_margins_from_lambda<double>(robot, gd.lambda);
      for (int j = 0; j < 3; ++j) row.push_back(fmt(u(j)));
      for (double v : {gd.lambda(0), gd.lambda(1), b(0), b(1), zmp<double>(gd.lambda)}) row.push_back(fmt(v));
    } else {
      row.resize(trajectory_columns().size());  // no input at the last knot
    }
    put_line(os, row);
  }
}

const std::vector<std::string>& history_columns() {
  static const std::vector<std::string> c = {"nlp", "iter", "objective", "primal_inf", "dual_inf", "step"};
  return c;
}

std::vector<std::vector<std::string>> history_rows(const PipelineResult& r) {
  std::vector<std::vector<std::string>> rows;
  for (const NlpRun& run : r.nlps)
    for (const IterationRecord& h : run.summary.history)
      rows.push_back({run.nlp, std::to_string(h.iter), fmt(h.objective), fmt(h.primal_inf), fmt(h.dual_inf),
                      fmt(h.step)});
  return rows;
}

void write_history_csv(std::ostream& os, const PipelineResult& r) {
  put_line(os, history_columns());
  for (const auto& row : history_rows(r)) {
    // The NLP names hold parentheses but no comma: no quoting needed.
    put_line(os, row);
  }
}

nlohmann::json nlp_json(const NlpRun& run) {
  const SolveSummary& s = run.summary;
  nlohmann::json j;
  j["nlp"] = run.nlp;
  j["num_variables"] = run.num_variables;
  j["num_constraints"] = run.num_constraints;
  j["status"] = to_string(s.status);
  j["native_status"] = s.native_status;
  j["message"] = s.message;
  j["solver_says_success"] = s.solver_says_success();
  j["success"] = run.success;
  j["iterations"] = s.iterations;
  j["objective"] = num(s.objective);
  j["primal_inf"] = num(s.primal_inf);
  j["dual_inf"] = num(s.dual_inf);
  j["wall_s"] = num(s.wall_s);
  j["cpu_s"] = num(s.cpu_s);
  j["t_eval_s"] = num(s.t_eval_s);
  j["t_linalg_s"] = num(s.t_linalg_s);
  j["f_evals"] = s.evals.f;
  j["grad_evals"] = s.evals.grad;
  j["con_evals"] = s.evals.con;
  j["jac_evals"] = s.evals.jac;
  j["hess_evals"] = s.evals.hess;
  j["rhs_evals"] = run.integrator_stats.rhs_evals;
  j["sens_evals"] = run.integrator_stats.sens_evals;
  j["verified"] = {{"primal_inf", num(run.verified.primal_inf)},
                   {"bound_violation", num(run.verified.bound_violation)},
                   {"dual_inf", num(run.verified.dual_inf)},
                   {"complementarity", num(run.verified.complementarity)},
                   {"message", run.verified.message}};
  return j;
}

nlohmann::json validation_json(const Validation& v) {
  return {{"landing_error_m", num(v.landing_error_m)},
          {"min_margin_knots", num(v.min_margin_knots)},
          {"min_margin_fine", num(v.min_margin_fine)},
          {"zmp_min_knots", num(v.zmp_min_knots)},
          {"zmp_max_knots", num(v.zmp_max_knots)},
          {"zmp_min_fine", num(v.zmp_min_fine)},
          {"zmp_max_fine", num(v.zmp_max_fine)},
          {"max_bound_violation", num(v.max_bound_violation)},
          {"final_speed", num(v.final_speed)},
          {"max_resim_deviation", num(v.max_resim_deviation)},
          {"knots_outside_support", v.knots_outside_support}};
}

nlohmann::json summary_json(const PipelineResult& r) {
  nlohmann::json j;
  j["scenario"] = r.scenario.name;
  j["source"] = r.scenario.source;
  j["approach"] = r.scenario.approach;
  j["goal"] = num(r.scenario.goal);
  j["backend"] = r.config.backend;
  j["integrator"] = r.config.integrator;
  j["hessian"] = to_string(r.config.solver.hessian);
  j["tol"] = r.config.solver.tol;
  j["max_iter"] = r.config.solver.max_iter;
  j["time_limit_s"] = r.config.solver.time_limit_s;
  j["status"] = to_string(r.status);
  j["success"] = r.success;  // verified (pipeline.hpp), not the solvers' word
  bool says = !r.nlps.empty();
  double objective = 0, wall = 0, cpu = 0, t_eval = 0, t_linalg = 0, primal = 0, dual = 0;
  long iters = 0, f = 0, grad = 0, con = 0, jac = 0, hess = 0, rhs = 0, sens = 0;
  nlohmann::json nlps = nlohmann::json::array();
  for (const NlpRun& run : r.nlps) {
    const SolveSummary& s = run.summary;
    says = says && s.solver_says_success();
    objective += s.objective;
    iters += s.iterations;
    wall += s.wall_s;
    cpu += s.cpu_s;
    t_eval += s.t_eval_s;
    t_linalg += s.t_linalg_s;
    primal = std::max(primal, s.primal_inf);
    dual = std::isnan(s.dual_inf) || std::isnan(dual) ? std::nan("") : std::max(dual, s.dual_inf);
    f += s.evals.f;
    grad += s.evals.grad;
    con += s.evals.con;
    jac += s.evals.jac;
    hess += s.evals.hess;
    rhs += run.integrator_stats.rhs_evals;
    sens += run.integrator_stats.sens_evals;
    nlps.push_back(nlp_json(run));
  }
  j["solver_says_success"] = says;
  j["nlps"] = nlps;
  j["objective"] = num(objective);
  j["iterations"] = iters;
  j["primal_inf"] = num(primal);
  j["dual_inf"] = num(dual);
  j["wall_s"] = num(wall);
  j["cpu_s"] = num(cpu);
  j["t_eval_s"] = num(t_eval);
  j["t_linalg_s"] = num(t_linalg);
  j["f_evals"] = f;
  j["grad_evals"] = grad;
  j["con_evals"] = con;
  j["jac_evals"] = jac;
  j["hess_evals"] = hess;
  j["rhs_evals"] = rhs;
  j["sens_evals"] = sens;
  j["motion_cost"] = num(r.motion_cost);
  j["release_index"] = r.release_index;
  const std::size_t k = static_cast<std::size_t>(r.release_index);
  j["release_time"] = k < r.motion.t.size() ? num(r.motion.t[k]) : nlohmann::json(nullptr);
  j["release_position"] = {num(r.release.p0(0)), num(r.release.p0(1))};
  j["release_velocity"] = {num(r.release.v0(0)), num(r.release.v0(1))};
  j["flight_time"] = num(r.release.t_f);
  j["landing_x"] = num(r.release.x_land);
  j["range"] = num(r.range);
  j["validation"] = validation_json(r.validation);
  j["message"] = r.message;
  return j;
}

std::string human_summary(const PipelineResult& r) {
  std::ostringstream os;
  char buf[512];
  std::snprintf(buf, sizeof buf, "scenario %s (approach %d, goal %.4g m): backend %s, integrator %s, hessian %s\n",
                r.scenario.name.c_str(), r.scenario.approach, r.scenario.goal, r.config.backend.c_str(),
                r.config.integrator.c_str(), to_string(r.config.solver.hessian).c_str());
  os << buf;
  for (const NlpRun& run : r.nlps) {
    const SolveSummary& s = run.summary;
    std::snprintf(buf, sizeof buf,
                  "  %-5s %-17s %4d iterations  f = %-14.8g primal_inf %.1e  dual_inf %.1e  (verified %.1e / %.1e: %s)  "
                  "%.3f s\n",
                  run.nlp.c_str(), to_string(s.status).c_str(), s.iterations, s.objective, s.primal_inf, s.dual_inf,
                  run.verified.primal_inf, run.verified.dual_inf, run.success ? "solved" : "NOT solved", s.wall_s);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "status %s (verified: %s), %.3f s wall, %.3f s cpu\n", to_string(r.status).c_str(),
                r.success ? "success" : "failure", r.wall_s, r.cpu_s);
  os << buf;
  if (std::isfinite(r.release.x_land)) {
    std::snprintf(buf, sizeof buf,
                  "release at knot %d: p = (%.4f, %.4f) m, v = (%.4f, %.4f) m/s, flight %.4f s, lands at x = %.4f m, "
                  "range %.4f m\n",
                  r.release_index, r.release.p0(0), r.release.p0(1), r.release.v0(0), r.release.v0(1), r.release.t_f,
                  r.release.x_land, r.range);
    os << buf;
  }
  const Validation& v = r.validation;
  if (std::isfinite(v.landing_error_m)) {
    std::snprintf(buf, sizeof buf,
                  "validation (CVODES re-simulation): landing error %.3g m, min balance margin %.4g N m (knots) / %.4g "
                  "N m (fine), ZMP in [%.4f, %.4f] m (knots), bound violation %.2g, final speed %.2g, %zu knot(s) "
                  "outside the support\n",
                  v.landing_error_m, v.min_margin_knots, v.min_margin_fine, v.zmp_min_knots, v.zmp_max_knots,
                  v.max_bound_violation, v.final_speed, v.knots_outside_support.size());
    os << buf;
  }
  if (!r.message.empty()) os << "note: " << r.message << "\n";
  return os.str();
}

void write_run_files(const std::string& dir, const PipelineResult& r) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create directory (" + ec.message() + ")");
  const fs::path d(dir);
  {
    std::ofstream f = open_out(d / "trajectory.csv");
    write_trajectory_csv(f, r.scenario.robot, r.motion, r.release_index);
  }
  {
    std::ofstream f = open_out(d / "summary.json");
    f << summary_json(r).dump(2) << "\n";
  }
  {
    std::ofstream f = open_out(d / "history.csv");
    write_history_csv(f, r);
  }
}

}  // namespace tb::cli
