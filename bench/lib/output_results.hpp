// Writers of one run's files, shared by `solve` and `suite`: the trajectory CSV, the run record's
// summary.json and the iteration history (all CSV through csv.hpp).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/run_record.hpp"

namespace tb {

/// trajectory.csv's columns: t, phase, x_b, q1, q2, x_b_dot, q1_dot, q2_dot, u_w, u1, u2, lambda_z,
/// lambda_theta, mu_r, mu_f, zmp.
const std::vector<std::string>& trajectory_columns();

/// One row per knot of `motion` (planned states). `phase` is "throwing" for knots i < release_index
/// and "stopping" from the release knot on: the knot's input, contact reaction (lambda_z [N],
/// lambda_theta [N m], eq. 6), balance margins (mu_r, mu_f [N m], eqs. 10-11) and ZMP ([m], relative to the
/// driving-wheel contact, eq. 13) use that phase's model (loaded / unloaded, spec section 7). The last
/// knot has no input: its u and input-dependent columns are empty. Numbers as format_number (csv.hpp).
void write_trajectory_csv(std::ostream& os, const RobotParams& robot, const Trajectory& motion, int release_index);

/// history.csv: history_columns() (run_record.hpp) and one row per iteration of every NLP of the run.
void write_history_csv(std::ostream& os, const RunRecord& record);

/// A few lines for people: status per NLP, release, landing and validation figures.
std::string human_summary(const PipelineResult& r);

/// The files of a run folder that solve and `throwbench execute` write (trajectory.csv, summary.json,
/// history.csv, execution[-open-loop].{json,csv,png}): what `solve --force` replaces.
const std::vector<std::string>& run_folder_files();

/// Creates `dir` and writes trajectory.csv (from r's motion), summary.json (to_json(record)) and history.csv
/// (the record's history) into it; `record` is make_run_record(r). Throws std::runtime_error naming the file
/// that could not be written.
void write_run_files(const std::string& dir, const PipelineResult& r, const RunRecord& record);

}  // namespace tb
