// A run's expected cost, in seconds of one core on the development machine: what balances the shards of
// `suite --shard K/N` and weights the suite's ETA (one function for both). A rough model, measured, not
// exact: only the ratios between runs matter to a partition, and the ETA is rescaled by the runs done.
#pragma once

#include <vector>

#include "bench/lib/suite_matrix.hpp"

namespace tb::suite {

/// The size of a run's problem, from the one scenario load that checks it (ScenarioInfo, suite_runner.hpp).
struct RunSize {
  int approach = 2;
  int intervals = 0;         ///< N_t + N_s of the run's own discretization (0: unknown, the paper's 90)
  int rk4_substeps = 1;
  int subpoints = 0;         ///< constraints_at_subpoints
  double timeout_s = 0;      ///< the solvers' limit of the run (timeout_s; a warm run twice it), 0: none
};

/// Expected seconds of one core for the run: a backend's time at the paper's size (paper-a2, 90 intervals,
/// 816 variables) scaled by the size to the backend's power (dense SLSQP ~ n^3, the sparse ones ~ n^1.2),
/// times the integrator (CVODES with sensitivities), the Hessian mode (quasi-Newton: more iterations),
/// the approach's NLPs, RK4 substeps and sub-point rows, a warm run's extra (untimed) source solve and the
/// tolerance, at most the run's time limit; plus the process's fixed part (set-up, validation, execution).
/// SLSQP at n = 816 is ~100 SQP runs.
double expected_cost(const RunSpec& run, const RunSize& size);

/// The shard (0..n-1) of each run: a deterministic partition balanced by cost. Longest first (ties by
/// the run's position), each to the shard with the least cost so far (ties: the lowest index): the same
/// answer on every machine, whatever order the shards start or resume in. n >= 1.
std::vector<int> partition_by_cost(const std::vector<double>& costs, int n);

}  // namespace tb::suite
