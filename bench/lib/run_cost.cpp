#include "bench/lib/run_cost.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace tb::suite {

double expected_cost(const RunSpec& run, const RunSize& size) {
  // CPU seconds of the solves measured on the quick matrix (docs/decisions.md "Shards"): paper-a2 (90
  // intervals, n = 816), RK4, exact Hessian, tol 1e-6: ipopt 0.14 s, sqp 0.09 s; slsqp at 45 intervals
  // (n = 411) 7.7 s, which its dense QPs make ~ n^3: about 60 s at 90 intervals.
  double base = 0.15, power = 1.2;
  if (run.backend == "sqp") base = 0.1;
  else if (run.backend == "slsqp") base = 60.0, power = 3.0;
  const double intervals = size.intervals > 0 ? size.intervals : 90.0;
  double cost = base * std::pow(intervals / 90.0, power);
  if (run.integrator == "cvodes") cost *= 20.0;          // sensitivities per interval instead of the tape
  if (run.hessian == "quasi-newton" && run.backend != "slsqp") cost *= 3.0;  // more, cheaper iterations
  if (size.approach == 0) cost *= 2.0;                   // (14) -> (18) -> (20)
  else if (size.approach == 1) cost *= 1.5;              // (22) -> (24)
  cost *= 0.5 + 0.5 * std::max(1, size.rk4_substeps);    // evaluations scale, the solver's own work does not
  cost *= 1.0 + 0.5 * std::max(0, size.subpoints);       // more rows per interval
  if (run.warm_start) cost *= 1.5;                       // the source solved cold first, then a short warm solve
  cost *= std::max(1e-3, -std::log10(run.tol.tol) / 6.0);  // tighter tolerance: a few more iterations
  // A run stops at its time limit (a time_limit row); a warm run's source solve has a limit of its own.
  if (size.timeout_s > 0) cost = std::min(cost, (run.warm_start ? 2.0 : 1.0) * size.timeout_s);
  // The run's process besides its solves: set-up, the plan's validation, the MuJoCo execution (~0.5 s).
  return cost + 0.5;
}

std::vector<int> partition_by_cost(const std::vector<double>& costs, int n) {
  if (n < 1) throw std::invalid_argument("partition_by_cost: n must be >= 1");
  std::vector<size_t> order(costs.size());
  std::iota(order.begin(), order.end(), size_t{0});
  // Whole milliseconds: integer sums are exact, so a libm that rounds a last digit differently on another
  // node cannot tip a comparison.
  std::vector<long long> ms(costs.size());
  for (size_t i = 0; i < costs.size(); ++i)
    ms[i] = std::isfinite(costs[i]) ? std::llround(std::clamp(costs[i], 0.0, 1e12) * 1e3) : 0;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ms[a] > ms[b]; });
  std::vector<long long> load(static_cast<size_t>(n), 0);
  std::vector<int> shard(costs.size(), 0);
  for (const size_t i : order) {
    const auto lightest = std::min_element(load.begin(), load.end());  // the first of equal loads
    shard[i] = static_cast<int>(lightest - load.begin());
    *lightest += ms[i];
  }
  return shard;
}

}  // namespace tb::suite
