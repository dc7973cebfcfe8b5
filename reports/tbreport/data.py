"""Loading a suite folder: runs.csv, history.csv, meta.json, runs/<run_id>/{result.json, trajectory.csv},
max_range/*.csv."""
import csv
import json
import math
import os
from collections import defaultdict

import numpy as np

# runs.csv's columns the report cannot do without (a file without them is refused in one line).
REQUIRED = ("run_id", "nlp", "scenario", "goal_m", "backend", "integrator", "hessian", "tol", "warm_start",
            "status")
# runs.csv's numeric columns (their units and meanings: the folder's COLUMNS.md, bench/lib/suite_csv.cpp).
NUMERIC = {"delta_s", "T_t_s", "rk4_substeps", "rtol", "atol", "constraints_at_interval_end",
           "constraints_at_subpoints", "approach", "n", "m", "nnz_jac", "nnz_hess", "goal_m", "tol", "repeat",
           "success", "iterations", "objective", "primal_inf", "dual_inf",
           "wall_s", "cpu_s", "f_evals", "grad_evals", "con_evals", "jac_evals", "hess_evals", "landing_error_m",
           "min_margin_knots_Nm", "min_margin_fine_Nm", "max_bound_violation", "final_qdot_norm", "t_eval_s",
           "t_linalg_s", "rhs_evals", "sens_evals", "objective_gap", "solver_says_success", "nlp_solved",
           "plan_consistent", "executable", "max_defect", "max_rel_bound_violation_interval",
           "min_margin_interval_Nm", "min_lambda_z_interval_N", "landing_error_exact_m", "final_qdot_norm_exact",
           "intervals_outside_support", "knots_outside_support", "resim_accuracy", "exec_landing_error_m",
           "exec_min_support_force_N", "exec_tracking_torque_max_Nm", "exec_end_qdot_norm", "landing_sensitivity",
           "setup_wall_s", "setup_cpu_s", "check_wall_s", "check_cpu_s", "validate_wall_s", "validate_cpu_s",
           "exec_wall_s", "exec_cpu_s", "pinned_cpu"}


# history.csv's columns as Suite.history keeps them (index = position in each row's tuple).
HISTORY = ("nlp", "iter", "objective", "primal_inf", "dual_inf", "step_length", "step_norm", "wall_s", "cpu_s",
           "kkt_primal_inf", "kkt_dual_inf", "qp_iterations")
H = {k: i for i, k in enumerate(HISTORY)}


def num(text):
    """A CSV field as float; NaN when empty or not a number."""
    if text is None or text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        return math.nan


class Run:
    """One row of runs.csv (fields as numbers where numeric)."""

    def __init__(self, row):
        self.raw = row
        for k, v in row.items():
            setattr(self, k, num(v) if k in NUMERIC else v)
        # The three verdicts (README "Verdicts"). `ok` is nlp_solved, the backends' verdict: every count of
        # solved runs, time and profile in the report uses it. A runs.csv from before the verdicts has only
        # `success`, then the same KKT rule; plan_consistent and executable are NaN there (not measured).
        self.ok = (self.nlp_solved if "nlp_solved" in row else self.success) == 1
        for k in NUMERIC - set(row):
            setattr(self, k, math.nan)
        if "plan_check" not in row:
            self.plan_check = ""
        if "base_scenario" not in row:  # a runs.csv from before the variant's own columns
            self.base_scenario = self.scenario.split("@", 1)[0]
            self.variant = self.scenario.split("@", 1)[1] if "@" in self.scenario else ""
        self.consistent = self.plan_consistent == 1
        self.says = self.solver_says_success == 1

    @property
    def solver(self):
        """The compared entity: the backend, with "-qn" when a backend that can use exact Hessians ran
        quasi-Newton (SLSQP always builds its own BFGS, so it carries no suffix)."""
        if self.hessian == "quasi-newton" and self.backend != "slsqp":
            return self.backend + "-qn"
        return self.backend

    @property
    def problem(self):
        """What is solved: the same problem for every solver."""
        return (self.scenario, self.goal_m, self.integrator, self.tol, self.warm_start)

    @property
    def setting(self):
        return (self.integrator, self.hessian, self.tol, self.warm_start)


class Suite:
    def __init__(self, folder):
        self.folder = folder
        path = os.path.join(folder, "runs.csv")
        if not os.path.exists(path):
            raise SystemExit(f"render: {path} not found (is {folder} a folder written by throwbench suite?)")
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            self.columns = reader.fieldnames or []
            # the columns every runs.csv since the first milestone has (older verdicts: `success`)
            for need in REQUIRED + (() if "success" in self.columns else ("nlp_solved",)):
                if need not in self.columns:
                    raise SystemExit(f"render: {path} has no column {need} (written by another version of "
                                     f"throwbench?)")
            self.rows = [Run(r) for r in reader]
        self.all = [r for r in self.rows if r.nlp == "all"]
        self.nlp_rows = [r for r in self.rows if r.nlp != "all"]
        self.meta = {}
        mp = os.path.join(folder, "meta.json")
        if os.path.exists(mp):
            with open(mp) as f:
                self.meta = json.load(f)
        self.history = defaultdict(list)
        hp = os.path.join(folder, "history.csv")
        if os.path.exists(hp):
            with open(hp, newline="") as f:
                for r in csv.DictReader(f):
                    # a tuple in HISTORY's order; NaN for a column an older file lacks
                    self.history[r["run_id"]].append(
                        (r["nlp"], int(num(r["iter"])) if r["iter"] else 0) +
                        tuple(num(r.get(k)) for k in HISTORY[2:]))
        self._results = {}
        self._traj = {}
        self.max_range = self._load_max_range()

    @property
    def timeout(self):
        t = self.meta.get("timeout_s") or self.meta.get("matrix", {}).get("timeout_s")
        if t:
            return float(t)
        walls = [r.wall_s for r in self.all if not math.isnan(r.wall_s)]
        return max(walls) if walls else 1.0

    def result(self, run_id):
        """The run's result.json (summary.json as a fallback), or None."""
        if run_id not in self._results:
            res = None
            for name in ("result.json", "summary.json"):
                p = os.path.join(self.folder, "runs", run_id, name)
                if os.path.exists(p):
                    try:
                        with open(p) as f:
                            res = json.load(f)
                        break
                    except (OSError, ValueError):
                        res = None
            self._results[run_id] = res
        return self._results[run_id]

    def trajectory(self, run_id):
        """The run's trajectory.csv as {column: array} plus "phase" as a list, or None."""
        if run_id not in self._traj:
            p = os.path.join(self.folder, "runs", run_id, "trajectory.csv")
            t = None
            if os.path.exists(p):
                with open(p, newline="") as f:
                    rows = list(csv.DictReader(f))
                if rows:
                    t = {k: np.array([num(r[k]) for r in rows]) for k in rows[0] if k != "phase"}
                    t["phase"] = [r["phase"] for r in rows]
            self._traj[run_id] = t
        return self._traj[run_id]

    def num_variables(self, scenario_label):
        """Largest NLP size of any run of this scenario label (from result.json), or None."""
        best = None
        for r in self.all:
            if r.scenario != scenario_label:
                continue
            res = self.result(r.run_id)
            if res and res.get("nlps"):
                n = max(int(x.get("num_variables", 0)) for x in res["nlps"])
                best = max(best or 0, n)
                break
        return best

    def _load_max_range(self):
        out = []
        d = os.path.join(self.folder, "max_range")
        if not os.path.isdir(d):
            return out
        for name in sorted(os.listdir(d)):
            if name.endswith(".csv"):
                with open(os.path.join(d, name), newline="") as f:
                    rows = list(csv.DictReader(f))
                if rows:
                    out.append((name[:-4], rows))
        return out
