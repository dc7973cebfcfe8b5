"""Aggregates over runs: per (problem, solver) timings, shifted geometric means, Dolan-More profiles."""
import math
from collections import defaultdict

import numpy as np


def finite(values):
    return [v for v in values if v is not None and not math.isnan(v) and not math.isinf(v)]


def median(values):
    v = finite(values)
    return float(np.median(v)) if v else math.nan


def cv(values):
    """Coefficient of variation (sample standard deviation / mean); NaN below two values."""
    v = finite(values)
    if len(v) < 2 or np.mean(v) == 0:
        return math.nan
    return float(np.std(v, ddof=1) / np.mean(v))


def sgm(values, shift):
    """Shifted geometric mean exp(mean(log(t + s))) - s."""
    v = finite(values)
    if not v:
        return math.nan
    return float(math.exp(np.mean(np.log(np.array(v) + shift))) - shift)


# What a comparison measures per run (runs.csv's overall row). CPU time first: the suite's machine may be busy,
# and the process's CPU time is what the load changes least; iterations and evaluations no load changes.
METRICS = {
    "cpu": ("CPU time", "s", lambda r: r.cpu_s),
    "wall": ("wall time", "s", lambda r: r.wall_s),
    "iterations": ("iterations", "", lambda r: r.iterations),
    "evaluations": ("evaluations (f + ∇f + c + J + H calls)", "",
                    lambda r: r.f_evals + r.grad_evals + r.con_evals + r.jac_evals + r.hess_evals),
}
DEFAULT_METRIC = "cpu"
COUNTS = ("iterations", "evaluations")  # metrics that count (0 is a value): their ratios are taken from 1 up


def value(run, metric=DEFAULT_METRIC):
    return METRICS[metric][2](run)


class Cell:
    """All repetitions of one solver on one problem."""

    def __init__(self):
        self.runs = []

    @property
    def solved(self):
        """Solved when at least half of the repetitions were verified successes."""
        return sum(r.ok for r in self.runs) * 2 >= len(self.runs) and any(r.ok for r in self.runs)

    def time(self, metric=DEFAULT_METRIC):
        """Median of the metric (default CPU time) over the verified repetitions (NaN when not solved)."""
        return median([value(r, metric) for r in self.runs if r.ok]) if self.solved else math.nan

    def wall_time(self):
        """Median wall time over the verified repetitions, the rule of `suite --summary` (NaN when not solved)."""
        return self.time("wall")

    def charged_time(self, limit, metric=DEFAULT_METRIC):
        """The cell's time (time(): the median over its verified repetitions) where it is solved, else `limit`: the
        one rule of solved and time that the profiles and problem_summary.csv use too."""
        return self.time(metric) if self.solved else limit

    def walls(self):
        return [r.wall_s for r in self.runs]

    def cpus(self):
        return [r.cpu_s for r in self.runs]


def cells(all_rows):
    """{problem: {solver: Cell}} over the overall rows."""
    out = defaultdict(lambda: defaultdict(Cell))
    for r in all_rows:
        out[r.problem][r.solver].runs.append(r)
    return out


def solvers_of(all_rows):
    order = {"ipopt": 0, "sqp": 1, "slsqp": 2}
    names = sorted({r.solver for r in all_rows}, key=lambda s: (order.get(s.split("-")[0], 9), s))
    return names


def common_problems(table, solvers):
    """Problems that every solver attempted (the fair set for means and profiles)."""
    return [p for p, row in table.items() if all(s in row for s in solvers)]


def performance_profile(table, solvers, problems, metric=DEFAULT_METRIC):
    """Dolan-More: ratios r_ps = m_ps / min_s m_ps of the metric (inf when unsolved); returns (taus, {solver:
    rho(tau)}, ratios)."""
    ratios = {s: [] for s in solvers}
    for p in problems:
        times = {s: table[p][s].time(metric) for s in solvers}
        best = min([t for t in times.values() if not math.isnan(t)], default=math.nan)
        for s in solvers:
            t = times[s]
            if math.isnan(t) or math.isnan(best):
                ratios[s].append(math.inf)
            else:  # a metric of 0 (no iteration) ties with the best; over a best of 0, counts from 1
                floor = 1.0 if metric in COUNTS else 1e-12
                ratios[s].append(1.0 if t <= best else max(t, floor) / max(best, floor))
    finite_r = [r for s in solvers for r in ratios[s] if not math.isinf(r)]
    r_max = max(finite_r + [1.0])
    taus = np.unique(np.concatenate([[1.0], np.sort(finite_r), [max(2.0, r_max * 1.5)]]))
    rho = {s: np.array([np.mean([r <= t * (1 + 1e-12) for r in ratios[s]]) if ratios[s] else 0.0 for t in taus])
           for s in solvers}
    return taus, rho, ratios
