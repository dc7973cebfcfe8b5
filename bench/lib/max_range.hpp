// The paper's experiment of the largest reachable goal (section 5): the goal increased in fixed steps,
// each goal solved cold and warm-started from the previous goal's verified solution, every solve in an
// isolated child (isolation.hpp), one CSV row per goal and start from the solve's run record.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "bench/lib/pipeline.hpp"
#include "bench/lib/run_record.hpp"
#include "problem/ocp/scenario.hpp"

namespace tb {

/// The max-range CSV's columns: scenario, approach, backend, integrator, first_goal_m (the search's first
/// goal, --start), goal, warm_start (cold or warm), status,
/// success (nlp_solved && plan_consistent), iterations, wall_s, objective, landing_error_m, release_vx,
/// release_vz, flight_time, range, nlp_solved, plan_consistent, cpu_s (the solves' process CPU seconds),
/// qp_iterations (the SQP's inner QP iterations over every iteration, history.csv's; 0 for the other backends):
/// with iterations, the cost of each cold and warm solve.
const std::vector<std::string>& max_range_columns();

/// One solve of one goal, as the search hands it to on_solve (for progress lines).
struct GoalSolve {
  double goal = 0;
  std::string start;  ///< "cold" or "warm"
  RunRecord record;   ///< record.success(): reached (nlp_solved and plan_consistent)
};

struct MaxRangeParams {
  Scenario scenario;
  RunConfig config;            ///< backend, integrator, solver options; cold start (the goal is the search's)
  double start = 0, stop = 0;  ///< first and last goal tried [m]
  double step = 0.1;           ///< goal increment [m]
  bool warm = true;            ///< also solve each goal from the previous goal's solution
  double timeout_s = 300;      ///< hard wall-clock limit of one solve [s]
  std::string out_csv;         ///< the CSV (replaced; its folder created)
  std::function<void(const GoalSolve&)> on_solve;  ///< called after each solve, when set
};

struct MaxRangeResult {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  double max_cold = kNone, max_warm = kNone;  ///< largest goal reached cold / warm (NaN: none)
  bool any_reached = false;
  /// The warm-start saving over the goals reached both ways: total times, and the median per-goal ratio
  /// cold / warm (NaN when there is none).
  int both = 0;
  double total_cold_s = 0, total_warm_s = 0, median_ratio = kNone;
  double saving() const { return total_warm_s > 0 ? total_cold_s / total_warm_s : kNone; }
  /// Why the search ended, at goal `end_goal`: kStop, every goal up to --stop tried (the last one reached or
  /// not: a reached last goal means the largest reachable goal may lie beyond it); kNotReached, the first goal
  /// after a reached one that was reached neither cold nor warm; kTimeout, a cold solve timed out before any
  /// goal was reached.
  enum class End { kStop, kNotReached, kTimeout };
  End end = End::kStop;
  double end_goal = kNone;
  bool end_goal_reached = false;  ///< kStop only: the last goal tried was reached (cold or warm)
  int interrupted = 0;  ///< the signal (SIGINT, SIGTERM, SIGHUP) that stopped the search, 0 when none
};

/// Runs the search. The search begins at the first goal reached (lower goals are tried cold and recorded; a
/// timeout there ends it) and stops at the first goal after it that is reached neither cold nor warm; a goal is
/// reached when its run is a success (nlp_solved and plan_consistent). The warm solve of goal g starts from
/// the latest nlp_solved solution (warm if solved, else cold), primal and multipliers. Throws std::runtime_error when the CSV cannot be written.
/// SIGINT, SIGTERM or SIGHUP stop it (InterruptGuard): the solve in progress is ended and not recorded.
/// The children's scratch folder (throwbench-max-range-<pid> in the temporary directory) is removed.
MaxRangeResult search_max_range(const MaxRangeParams& params);

/// One line on where the search ended: whether the largest goal reached is the largest reachable one or only
/// where --stop told the search to end.
std::string search_end_text(const MaxRangeResult& result);

}  // namespace tb
