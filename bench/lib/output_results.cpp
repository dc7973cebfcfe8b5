#include "bench/lib/output_results.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bench/lib/csv.hpp"
#include "problem/model/model.hpp"

namespace tb {

const std::vector<std::string>& trajectory_columns() {
  static const std::vector<std::string> c = {"t",      "phase",  "x_b",      "q1",           "q2",   "x_b_dot",
                                             "q1_dot", "q2_dot", "u_w",      "u1",           "u2",   "lambda_z",
                                             "lambda_theta",     "mu_r",     "mu_f",         "zmp"};
  return c;
}

void write_trajectory_csv(std::ostream& os, const RobotParams& robot, const Trajectory& motion, int release_index) {
  os << csv_line(trajectory_columns()) << "\n";
  for (std::size_t i = 0; i < motion.x.size(); ++i) {
    const bool throwing = static_cast<int>(i) < release_index;
    std::vector<std::string> row = {format_number(i < motion.t.size() ? motion.t[i] : std::nan("")),
                                    throwing ? "throwing" : "stopping"};
    for (int j = 0; j < 6; ++j) row.push_back(format_number(motion.x[i](j)));
    if (i < motion.u.size()) {
      const Vec3& u = motion.u[i];
      const GroundDynamics<double> gd = ground_dynamics<double>(robot, motion.x[i], u, throwing);
      const Vec2 b = balance_margins_from_lambda<double>(robot, gd.lambda);
      for (int j = 0; j < 3; ++j) row.push_back(format_number(u(j)));
      for (double v : {gd.lambda(0), gd.lambda(1), b(0), b(1), zmp<double>(gd.lambda)}) row.push_back(format_number(v));
    } else {
      row.resize(trajectory_columns().size());  // no input at the last knot
    }
    os << csv_line(row) << "\n";
  }
}

void write_history_csv(std::ostream& os, const RunRecord& record) {
  std::vector<std::vector<std::string>> rows;
  for (const HistoryRow& h : record.history) rows.push_back(history_fields(h));
  write_csv(os, history_columns(), rows);
}

std::string human_summary(const PipelineResult& r) {
  std::ostringstream os;
  char buf[512];
  std::snprintf(buf, sizeof buf, "scenario %s (approach %d, goal %.4g m): backend %s, integrator %s, hessian %s\n",
                r.scenario.name.c_str(), r.scenario.approach, r.scenario.goal, r.config.backend.c_str(),
                r.config.integrator.c_str(), to_string(r.hessian_used).c_str());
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
  double setup_wall = 0, setup_cpu = 0, check_wall = 0, check_cpu = 0;
  for (const NlpRun& run : r.nlps) {
    setup_wall += run.setup_wall_s, setup_cpu += run.setup_cpu_s;
    check_wall += run.check_wall_s, check_cpu += run.check_cpu_s;
  }
  // The solve's time (runs.csv's wall_s, cpu_s) and, apart, what surrounds it.
  std::snprintf(buf, sizeof buf,
                "status %s, solve %.3f s wall, %.3f s cpu; set-up %.3f s wall (%.3f s cpu), checks: verification "
                "%.3f s, validation %.3f s, execution %.3f s wall\n",
                to_string(r.status).c_str(), r.wall_s, r.cpu_s, setup_wall, setup_cpu, check_wall, r.validate_wall_s,
                r.exec_wall_s);
  os << buf;
  if (!r.refine_levels.empty()) {  // run_pipeline_refined: the substeps tried, the times above summed over them
    os << "refinement: rk4_substeps";
    for (std::size_t i = 0; i < r.refine_levels.size(); ++i) os << (i ? " -> " : " ") << r.refine_levels[i];
    os << "\n";
  }
  os << "verdicts: nlp_solved " << (r.nlp_solved ? "yes" : "NO") << ", plan_consistent "
     << (r.plan_consistent ? "yes" : "NO (" + r.plan_check + ")") << " => " << (r.success() ? "success" : "failure")
     << "; executable " << (!r.execution ? "not run" : r.execution->executable ? "yes" : "NO (" + r.execution->reasons + ")")
     << "\n";
  if (r.execution) os << "execution in MuJoCo: " << one_line_summary(*r.execution) << "\n";
  if (std::isfinite(r.release.x_land)) {
    std::snprintf(buf, sizeof buf,
                  "release at knot %d: p = (%.4f, %.4f) m, v = (%.4f, %.4f) m/s, flight %.4f s, lands at x = %.4f m, "
                  "range %.4f m\n",
                  r.release_index, r.release.p0(0), r.release.p0(1), r.release.v0(0), r.release.v0(1), r.release.t_f,
                  r.release.x_land, r.range);
    os << buf;
  }
  const Validation& v = r.validation;
  if (std::isfinite(v.max_defect)) {
    std::snprintf(buf, sizeof buf,
                  "plan (each interval's CVODES flow from its knot): max defect %.2e (interval %d), min balance margin "
                  "%.4g N m, min lambda_z %.4g N, ZMP in [%.4f, %.4f] m, relative bound violation %.2g, landing error "
                  "of the exact release state %.3g m, final speed %.2g, %zu interval(s) and %zu knot(s) outside the support, "
                  "re-simulation accuracy %.1e (states) %.1e N m %.1e m\n",
                  v.max_defect, v.max_defect_interval, v.min_margin_interval, v.min_lambda_z_interval,
                  v.zmp_min_interval, v.zmp_max_interval, v.max_rel_bound_violation_interval, v.landing_error_exact_m,
                  v.final_speed_exact, v.intervals_outside_support.size(), v.knots_outside_support.size(),
                  v.resim_state_diff, v.resim_margin_diff, v.resim_landing_diff);
    os << buf;
  }
  if (std::isfinite(v.landing_error_m)) {
    std::snprintf(buf, sizeof buf,
                  "open-loop replay from x_0 (decides nothing): landing error %.3g m, min balance margin %.4g N m, "
                  "final speed %.2g, max deviation from the knots %.2g\n",
                  v.landing_error_m, v.min_margin_fine, v.final_speed, v.max_resim_deviation);
    os << buf;
  }
  if (!r.message.empty()) os << "note: " << r.message << "\n";
  return os.str();
}

const std::vector<std::string>& run_folder_files() {
  static const std::vector<std::string> f = {"trajectory.csv",          "summary.json",           "history.csv",
                                             "execution.json",          "execution.csv",          "execution.png",
                                             "execution-open-loop.json", "execution-open-loop.csv",
                                             "execution-open-loop.png"};
  return f;
}

void write_run_files(const std::string& dir, const PipelineResult& r, const RunRecord& record) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create directory (" + ec.message() + ")");
  const fs::path d(dir);
  // Each file whole or not at all, every write checked (write_text_atomic).
  std::ostringstream trajectory, history;
  write_trajectory_csv(trajectory, r.scenario.robot, r.motion, r.release_index);
  write_text_atomic((d / "trajectory.csv").string(), trajectory.str());
  write_text_atomic((d / "summary.json").string(), to_json(record).dump(2) + "\n");
  write_history_csv(history, record);
  write_text_atomic((d / "history.csv").string(), history.str());
}

}  // namespace tb
