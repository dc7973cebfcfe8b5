#!/usr/bin/python3
"""Renders a `throwbench suite` results folder into DIR/report.md, DIR/figures/*.png and CSV exports.

Usage: reports/render.sh DIR [--shift SECONDS]   (see README "Reports")
"""
import argparse
import csv
import math
import json
import os
import subprocess
import sys
from collections import Counter, defaultdict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from tbreport import convergence as conv  # noqa: E402
from tbreport import animation, figures, provenance, stats  # noqa: E402
from tbreport.data import H, Suite, num  # noqa: E402

# The paper's reported results (spec section 7): its own robot and MATLAB SQP; for comparison only.
PAPER = [
    ("Approach 0, bounds (28)", "paper-a0", 11.9, (3.2243, 0.0284), 0.6404, 2.0648),
    ("Approach 1, bounds (28)", "paper-a1", 13.0, (4.8297, 0.1100), 0.6174, 2.9817),
    ("Approach 2, bounds (28)", "paper-a2", 13.0, (4.6793, 0.3393), 0.6439, 3.0130),
    ("Approach 2, bounds (29)", "paper-a2-torque70", 14.6, None, None, None),
]
BACKEND_ORDER = {"ipopt": 0, "sqp": 1, "slsqp": 2}
FAILED_TO_FINISH = ("timeout", "crash", "error")
MIN_SWEEP_GOALS = 3  # a setting run at this many goals or more is a goal sweep ("Across goals")


def fmt(v, spec=".3g", dash="—"):
    if v is None:
        return dash
    if isinstance(v, str):
        return v
    if isinstance(v, float) and math.isnan(v):
        return dash
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    text = format(v, spec)
    # "g" names things (goals, tolerances in labels and file names): exact, as the run ids are
    if spec == "g" and isinstance(v, float) and float(text) != v:
        return repr(v)
    return text


def table(headers, rows):
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out) + "\n"


def times(v):
    """A ratio as "2.00×"; a missing one as a dash alone."""
    return "—" if math.isnan(v) else fmt(v, ".2f") + "×"


def problem_text(p):
    scenario, goal, integ, tol, warm = p
    return f"{scenario} (goal {fmt(goal, 'g')}, {integ}, tol {fmt(tol, 'g')}, {warm})"


class Report:
    def __init__(self, folder, shift):
        self.s = Suite(folder)
        self.folder = folder
        self.shift = shift
        self.fig_dir = os.path.join(folder, "figures")
        os.makedirs(self.fig_dir, exist_ok=True)
        self.md = []
        self.solvers = stats.solvers_of(self.s.all)
        self.table = stats.cells(self.s.all)
        self.figures = []
        self.animations = []
        self.reps = {}
        self.mr = {}
        self.savings = []

    def fig(self, name):
        self.figures.append(name)
        return os.path.join(self.fig_dir, name)

    def add(self, text=""):
        self.md.append(text)

    def image(self, name, alt):
        self.add(f"![{alt}](figures/{name})\n")

    # ---------- pieces ----------
    def representative(self, scenario_label, need_trajectory=True, goal=None):
        """The run whose motion is shown: verified, at the scenario's own goal (meta.json's scenario_goals, where a
        goal sweep ran it at others too), ipopt > sqp > slsqp, rk4, exact, tightest default tol, cold, r1; at `goal`
        where one is given."""
        cands = [r for r in self.s.all if r.scenario == scenario_label and r.status not in FAILED_TO_FINISH
                 and (goal is None or r.goal_m == goal)]
        if need_trajectory:
            cands = [r for r in cands if self.s.trajectory(r.run_id) is not None]
        if not cands:
            return None
        own = self.s.meta.get("scenario_goals", {})

        def elsewhere(r):  # not at its scenario's own goal (False where that goal is not recorded)
            g = own.get(r.base_scenario)
            return isinstance(g, (int, float)) and not abs(r.goal_m - g) <= 1e-9

        # verified first, then what the solver called a success, then anything that finished
        cands.sort(key=lambda r: (not r.ok, not r.says, elsewhere(r), BACKEND_ORDER.get(r.backend, 9),
                                  r.integrator != "rk4", r.hessian != "exact",
                                  abs(math.log10(r.tol) + 6) if r.tol > 0 else 9, r.warm_start != "cold", r.repeat))
        return cands[0]

    def header(self):
        m = self.s.meta
        mat = m.get("matrix", {})
        self.add(f"# Benchmark report: {mat.get('name', os.path.basename(os.path.abspath(self.folder)))}\n")
        if mat.get("description"):
            self.add(mat["description"] + "\n")
        n_runs = len(self.s.all)
        self.add(f"{n_runs} runs ({len(self.s.rows)} rows of `runs.csv`), {len({r.problem for r in self.s.all})} "
                 f"problems, backends {', '.join(self.solvers)}.\n")
        libs = ", ".join(f"{k} {v}" for k, v in sorted(m.get("libraries", {}).items()))
        osinfo = m.get("os", {})
        git = m.get("git", {})
        rows = [("date", m.get("date", "—")), ("command", f"`{m.get('command', '—')}`"),
                ("machine", f"{m.get('cpu', '—')}, {m.get('cores', '—')} logical cores"),
                ("OS", f"{osinfo.get('name', '—')} ({osinfo.get('kernel', '')})"),
                ("compiler / build", f"{m.get('compiler', '—')}, {m.get('build', '—')}"),
                ("libraries", libs or "—"),
                ("git commit", f"{git.get('commit', '—')}{' (uncommitted changes)' if git.get('dirty') else ''}"),
                ("time limit per run", f"{fmt(self.s.timeout, 'g')} s")]
        load = m.get("load_average")
        if load:
            busy = m.get("cores") and load[0] > 0.5 * float(m["cores"])
            rows.append(("load average at the start", f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}" +
                         (" (**the machine was busy: wall times are inflated; every comparison below uses CPU time `cpu_s`**)"
                          if busy else "")))
        self.add(table(["", ""], rows))
        for note in provenance.notes(m, self.s.all, table):
            self.add(note)
        # plan_consistent's tolerances as the runs applied them (result.json's plan_tolerances).
        tol = next((t for t in ((self.s.result(r.run_id) or {}).get("plan_tolerances") for r in self.s.all) if t), None)

        def t(key, spec="g"):
            return fmt(tol.get(key), spec) if tol else "(see README)"

        pct = "(see README)" if not tol else f"{100 * tol['accuracy_fraction']:g} %"
        self.add("**Three verdicts** (README \"Verdicts\"), each its own column of `runs.csv`:\n\n"
                 "- `nlp_solved`: at the returned point of every NLP of the pipeline, the largest violation of "
                 "bounds, path constraints and multiple-shooting defects and the scaled stationarity error with "
                 "least-squares multipliers on the ε-active set (one code for every backend) are both at most "
                 "10 × the run's tolerance. The solver's own verdict is `solver_says_success`.\n"
                 "- `plan_consistent`: from each planned knot with its input, the exact flow of its interval "
                 "(CVODES, checked against a second tolerance) on a fine grid that includes the interval's end, the "
                 "extrema searched between its points: "
                 f"the defect to the next knot at most {t('defect')} (max norm), state and input bounds violated "
                 f"by at most {t('bound')} relative to the bound, balance margins min(μ_r, μ_f) ≥ −{t('margin')} "
                 "N m and λ_z > 0 on every point (whether or not the scenario constrains balance), the exact "
                 f"release state (the last throwing interval's flow from its knot) landing within {t('landing')} m "
                 f"of the goal, the last interval's flow ending at rest (‖q̇‖ ≤ {t('rest')}), and the "
                 f"re-simulation's accuracy below {pct} of each of these tolerances.\n"
                 "- `executable`: the solved plan executed closed loop in MuJoCo with contacts (planned torques "
                 "plus a tracking law, clipped to the bounds): it lands within 2 cm of the goal, the wheel and both "
                 "casters stay loaded throughout, it ends at rest, and the plan's torques are within their bounds "
                 "(not run: the NLPs were not solved, or `--execute off`). It is not part of `success`: it judges "
                 "the plan with a controller, not the solver.\n\n"
                 "`success` = `nlp_solved` and `plan_consistent`. **The backend comparisons (solved counts, "
                 "times, profiles, means) use `nlp_solved`**: a backend's job is to solve the NLP; whether the "
                 "transcription's plan is the robot's motion is the plan's verdict, shown per run in "
                 "\"Verdicts per run\".\n")

    def solver_settings(self):
        """Each backend's solver, linear solver, BLAS, Hessian modes and every setting unlike the solver's default
        (meta.json's backends, as throwbench recorded them)."""
        backends = self.s.meta.get("backends")
        self.add("## Solver settings\n")
        if not backends:
            self.add("(this folder's meta.json has no record of the solvers' settings: written before it was kept)\n")
            return
        self.add(table(["backend", "solver", "linear solver", "BLAS", "Hessian", "options given"],
                       [(b, v.get("solver", "—"), v.get("linear_solver", "—"), v.get("blas", "—"),
                         ", ".join(v.get("hessian", [])) or "—", f"`{v['options']}`" if v.get("options") else "none")
                        for b, v in backends.items()]))
        def shown(text):  # a number to 6 digits (100 x 1e-6 is 9.999999999999999e-05 in binary)
            try:
                return f"{float(text):.6g}"
            except ValueError:
                return text

        rows = [(b, f"`{d['option']}`", f"`{shown(d['value'])}`", f"`{shown(d['default'])}`", d.get("set_by", "—"))
                for b, v in backends.items() for d in v.get("non_default", [])]
        self.add("Every setting that differs from the solver's own default (`throwbench`: how the backend maps the "
                 "common tolerance, iteration limit and Hessian mode and its own choices; `user`: a matrix's "
                 "`[options.<backend>]` or `--option`; values of several tolerances or Hessian modes joined by "
                 "`|`):\n")
        self.add(table(["backend", "option", "value", "default", "set by"], rows) if rows else "none\n")
        if "sqp" in backends:
            self.add("The sparse SQP is this project's own, so its defaults are its settings (docs/matrices.md, "
                     "`options.sqp`); like SLSQP, it iterates on the NLP scaled by Ipopt's gradient rule, and "
                     "every backend's point is judged by the one `nlp_solved` rule.\n")

    def charged_note(self, compared, problems, limit):
        """How much of each SGM is the time-limit charge: the problems charged, and the SGM over the problems every
        compared backend solved, where no charge enters."""
        if len(compared) < 2 or not problems:
            return
        charged = {s: sum(not self.table[p][s].solved for p in problems) for s in compared}
        if not any(charged.values()):
            return
        solved = [p for p in problems if all(self.table[p][s].solved for s in compared)]
        part = {s: stats.sgm([self.table[p][s].charged_time(limit) for p in solved], self.shift) for s in compared}
        best = min(part.values()) if solved else math.nan
        self.add("The time-limit charge weighs heavily in a small set: "
                 + ", ".join(f"{s} {charged[s]} of {len(problems)} problems charged (not solved)"
                             for s in compared)
                 + (f". Over the {len(solved)} problems every compared backend solved (no charge), the SGM CPU time "
                    "over the best is " + ", ".join(f"{s} {part[s] / best:.2f}" for s in compared)
                    if solved and best > 0 else ". No problem was solved by every compared backend")
                 + ".\n")

    def verdicts(self):
        runs = [r for r in self.s.all]
        if not runs:
            return
        self.add("## Verdicts per run\n")
        self.add("One row per run (overall rows). The measures behind `plan_consistent`: the largest defect of an "
                 "interval's exact flow to its next knot, the largest bound violation relative to the bound "
                 "along the flows, the smallest balance margin and λ_z there, the landing error of the exact "
                 "release state, the intervals and the knots outside the support, and the re-simulation's own "
                 "accuracy (largest state difference between the two tolerances). `why not` names the first "
                 "failed check of the plan and, for a plan executed and not executable, what failed in MuJoCo "
                 "(runs.csv's `plan_check` and `exec_check`). The open-loop replay's landing error (the inputs replayed from x_0 without the "
                 "knots) describes open-loop execution and decides nothing.\n")

        def yn(v):
            return "—" if math.isnan(v) else ("yes" if v == 1 else "**no**")

        rows = []
        for r in sorted(runs, key=lambda r: (r.scenario, r.goal_m, BACKEND_ORDER.get(r.backend, 9), r.run_id)):
            why = getattr(r, "plan_check", "") or ""
            exec_why = r.raw.get("exec_check", "") or ""
            if r.executable == 0 and exec_why:
                why = (why + "; " if why else "") + "execution: " + exec_why
            rows.append([r.run_id, yn(r.nlp_solved if "nlp_solved" in r.raw else r.success),
                         yn(r.plan_consistent), yn(r.executable) if not math.isnan(r.executable) else "not run",
                         fmt(r.max_defect, ".1e"), fmt(r.max_rel_bound_violation_interval, ".1e"),
                         fmt(r.min_margin_interval_Nm, ".4g"), fmt(r.min_lambda_z_interval_N, ".4g"),
                         fmt(r.landing_error_exact_m, ".1e"),
                         f"{fmt(r.intervals_outside_support, '.0f')} / {fmt(r.knots_outside_support, '.0f')}",
                         fmt(r.resim_accuracy, ".0e"), fmt(r.landing_error_m, ".1e"), why.replace("|", "/")])
        self.add(table(["run", "nlp_solved", "plan_consistent", "executable", "max defect", "bound viol. (rel.)",
                        "min margin [N m]", "min λ_z [N]", "landing, exact release [m]",
                        "intervals / knots outside", "resim accuracy", "open-loop landing [m]", "why not"], rows))
        n = len(runs)
        executed = [r for r in runs if not math.isnan(r.executable)]
        measured = [r for r in runs if not math.isnan(r.plan_consistent)]  # NaN: a runs.csv from before the verdict
        text = f"{sum(r.ok for r in runs)}/{n} runs nlp_solved"
        if measured:
            m = len(measured)
            text += (f", {sum(r.consistent for r in measured)}/{m} plan_consistent, "
                     f"{sum(r.ok and r.consistent for r in measured)}/{m} success")
        if len(measured) < n:
            text += f", plan_consistent not measured on {n - len(measured)} (nor success)"
        self.add(text + (f"; {sum(r.executable == 1 for r in executed)}/{len(executed)} of the plans executed are "
                         "executable" if executed else "; no plan executed") + ".\n")

    def backend_summary(self):
        self.add("## Backends at a glance\n")
        # The compared set: every backend over the problems all of them ran, unless that leaves fewer than
        # half the problems of the busiest backend: then the backends that ran fewest are left out of the
        # means and profiles (still counted in the other columns).
        compared = list(self.solvers)
        count = {s: sum(s in row for row in self.table.values()) for s in self.solvers}
        while len(compared) > 2 and len(stats.common_problems(self.table, compared)) < 0.5 * max(count.values()):
            compared.remove(min(compared, key=lambda s: count[s]))
        problems = stats.common_problems(self.table, compared)
        self.compared = compared
        limit = self.s.timeout
        # Shifted geometric means of CPU time (the comparison's clock) and of wall time beside it, labelled.
        sgm = {m: {s: math.nan for s in self.solvers} for m in ("cpu", "wall")}
        for m in sgm:
            for s in compared:
                sgm[m][s] = stats.sgm([self.table[p][s].charged_time(limit, m) for p in problems], self.shift)
        best = {m: min([v for v in sgm[m].values() if not math.isnan(v)], default=math.nan) for m in sgm}

        def norm(m, s):
            return sgm[m][s] / best[m] if best[m] and not math.isnan(best[m]) else math.nan

        rows, export = [], []
        for s in self.solvers:
            runs = [r for r in self.s.all if r.solver == s]
            ok = sum(r.ok for r in runs)
            # the solver's own verdict where recorded (solver_says_success: NaN in a runs.csv from before it)
            known = [r for r in runs if not math.isnan(r.solver_says_success)]
            correct = sum(r.ok == r.says for r in known)
            false_ok = sum(r.says and not r.ok for r in known)
            false_fail = sum(r.ok and not r.says for r in known)
            timeouts = sum(r.status == "timeout" for r in runs)
            rows.append([s, len(runs), f"{ok}/{len(runs)} ({100 * ok / len(runs):.0f} %)",
                         f"{100 * correct / len(known):.0f} %" if known else "not recorded", false_ok, false_fail,
                         timeouts,
                         fmt(sgm["cpu"][s], ".4g"), fmt(norm("cpu", s), ".2f"), fmt(sgm["wall"][s], ".4g"),
                         fmt(norm("wall", s), ".2f")])
            export.append([s, len(runs), ok, correct, false_ok, false_fail, timeouts, sgm["cpu"][s], norm("cpu", s),
                           sgm["wall"][s], norm("wall", s)])
        self.add(table(["backend", "runs", "nlp_solved", "status correct", "says success, is not",
                        "says failure, is solved", "timeouts", "SGM CPU time [s]", "SGM CPU / best",
                        "SGM wall time [s]", "SGM wall / best"], rows))
        left_out = [s for s in self.solvers if s not in compared]
        self.add(f"Status correct: the solver's verdict agrees with the verification. SGM: shifted geometric mean "
                 f"of the median **CPU time** per problem (`cpu_s`, the process's CPU time in the backend's solve; "
                 f"the wall time `wall_s` beside it) over the {len(problems)} problems "
                 f"{'every backend' if not left_out else ', '.join(compared)} ran, a problem not solved "
                 f"charged the time limit ({fmt(limit, 'g')} s); shift {self.shift:g} s. Every comparison of this "
                 "report uses CPU time unless a column says wall: a busy machine inflates wall time by waiting, "
                 "not CPU time (both are single-threaded runs)."
                 + (f" Left out of the means and the profile: {', '.join(f'{s} ({count[s]} problem' + ('' if count[s] == 1 else 's') + ')' for s in left_out)}."
                    if left_out else "") + "\n")
        self.charged_note(compared, problems, limit)
        self.problem_summary()
        with open(os.path.join(self.folder, "backend_summary.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["backend", "runs", "verified", "status_correct", "false_success", "false_failure", "timeouts",
                        f"sgm_cpu_s_shift_{self.shift:g}", "sgm_cpu_normalised", f"sgm_wall_s_shift_{self.shift:g}",
                        "sgm_wall_normalised"])
            w.writerows(export)
        if len(compared) > 1 and any(not math.isnan(v) for v in sgm["cpu"].values()):
            name = "sgm.png"
            figures.normalised_sgm({s: (sgm["cpu"][s] / best["cpu"]) for s in compared if not math.isnan(sgm["cpu"][s])},
                                   self.fig(name), self.shift, "CPU time")
            self.image(name, "normalised shifted geometric means of CPU time")
        if problems and len(compared) > 1:
            self.profiles(compared, problems)

    def profiles(self, compared, problems):
        """Dolan-Moré profiles by CPU time, wall time, iterations and evaluations (one figure, four panels); the
        CPU-time profile exported as performance_profile.csv, each metric's as performance_profile_<metric>.csv."""
        panels = {}
        for metric in ("cpu", "wall", "iterations", "evaluations"):
            taus, rho, ratios = stats.performance_profile(self.table, compared, problems, metric)
            panels[metric] = (stats.METRICS[metric][0], taus, rho)
            suffix = "" if metric == "cpu" else "_" + metric
            with open(os.path.join(self.folder, f"performance_profile{suffix}.csv"), "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["tau"] + compared)
                for i, t in enumerate(taus):
                    w.writerow([f"{t:.6g}"] + [f"{rho[s][i]:.6g}" for s in compared])
            with open(os.path.join(self.folder, f"performance_ratios{suffix}.csv"), "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["problem"] + compared)
                for i, p in enumerate(problems):
                    w.writerow([problem_text(p)] + [f"{ratios[s][i]:.6g}" for s in compared])
        name = "performance_profile.png"
        figures.performance_profiles(panels, self.fig(name), f"Dolan-Moré performance profiles, {len(problems)} problems")
        self.add("### Performance profile\n")
        self.image(name, "performance profiles by CPU time, wall time, iterations and evaluations")
        self.add("ρ(τ): the fraction of problems a backend solves (verified) within τ times the best backend's "
                 "figure on that problem, by CPU time (the comparison's clock), wall time, iterations and "
                 "evaluations (the last two are the same on a busy and an idle machine; an evaluation is one call "
                 "of f, ∇f, c, J or H through the counting wrapper, whatever it costs). Exported as "
                 "`performance_profile.csv` (CPU time) and `performance_profile_{wall,iterations,evaluations}.csv` "
                 "(the ratios as `performance_ratios*.csv`).\n")

    def problem_summary(self):
        """problem_summary.csv: per problem and backend, in the report's order, what `throwbench suite --summary`
        prints (bench/lib/suite_summary.cpp, the same rule: stats.Cell over the nlp_solved runs): wall and CPU
        medians, minima and maxima; x_best and x_ipopt by CPU time, the report's clock."""
        rows = []
        for p in sorted(self.table, key=problem_text):
            cells = self.table[p]
            solved = {s: c.time("cpu") for s, c in cells.items() if c.solved}
            best = min(solved.values(), default=math.nan)
            for s in self.solvers:
                c = cells.get(s)
                if not c:
                    continue
                ok = [r for r in c.runs if r.ok]
                t = c.wall_time()
                walls = stats.finite([r.wall_s for r in ok])
                cpus = stats.finite([r.cpu_s for r in ok])
                rows.append([problem_text(p), s, len(c.runs), len(ok), int(c.solved), t,
                             min(walls, default=math.nan), max(walls, default=math.nan),
                             stats.median([r.iterations for r in ok]),
                             c.time("cpu") / best if c.solved and best > 0 else math.nan,
                             c.time("cpu") / solved["ipopt"] if c.solved and solved.get("ipopt", 0) > 0 else math.nan,
                             c.time("cpu"), min(cpus, default=math.nan), max(cpus, default=math.nan)])
        with open(os.path.join(self.folder, "problem_summary.csv"), "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["problem", "backend", "runs", "nlp_solved", "solved", "median_s", "min_s", "max_s", "iterations",
                        "x_best", "x_ipopt", "cpu_median_s", "cpu_min_s", "cpu_max_s"])
            w.writerows([[f"{v:.10g}" if isinstance(v, float) else v for v in r] for r in rows])

    def repetitions(self):
        if not any(len(c.runs) > 1 for row in self.table.values() for c in row.values()):
            return
        self.add("## Time per run over repetitions\n")
        rows = []
        for p in sorted(self.table, key=problem_text):
            for s in self.solvers:
                c = self.table[p].get(s)
                if not c:
                    continue
                w = c.cpus()
                ok = sum(r.ok for r in c.runs)
                rows.append([problem_text(p), s, len(w), f"{ok}/{len(w)}", fmt(stats.median(w), ".4g"),
                             fmt(min(stats.finite(w), default=math.nan), ".4g"),
                             fmt(max(stats.finite(w), default=math.nan), ".4g"), fmt(stats.cv(w), ".1%"),
                             fmt(stats.median(c.walls()), ".4g"), fmt(stats.cv(c.walls()), ".1%")])
        self.add(table(["problem", "backend", "repetitions", "verified", "CPU median [s]", "CPU min [s]",
                        "CPU max [s]", "CPU CV", "wall median [s]", "wall CV"], rows))
        self.add("Every repetition (verified or not), CPU time `cpu_s` and wall time `wall_s` of the backend's "
                 "solves; CV the coefficient of variation.\n")

    def time_split(self):
        """Issue 12's split per backend: evaluations, linear algebra, the rest of the solver. All three parts and
        the total are the steady wall clock (t_eval_s: the counting wrapper's ScopedTimer; t_linalg_s: Ipopt's
        TimingStatistics wall clock of its augmented-system solves, the SQP's KKT factorizations and solves,
        SLSQP's time inside nlopt_optimize outside the callbacks), so they are split against wall_s."""
        per_backend, per_run, finished = {}, [], {}
        sweeps = self.goal_sweeps()
        for s in self.solvers:
            runs = self.finished_runs(s)
            if not runs:
                continue
            finished[s] = runs
            ev = sum(0.0 if math.isnan(r.t_eval_s) else r.t_eval_s for r in runs)
            la = sum(0.0 if math.isnan(r.t_linalg_s) else r.t_linalg_s for r in runs)
            wall = sum(r.wall_s for r in runs)
            cpu = sum(stats.finite([r.cpu_s for r in runs]))
            per_backend[s] = (ev, la, max(0.0, wall - ev - la), wall, cpu, len(runs))
            # [label, eval, linalg, rest, wall, runs, the sweep's goals (0: no sweep)]: a run's, or a goal
            # sweep's summed over its goals
            bars = {}
            for r in sorted(runs, key=lambda r: (problem_text(r.problem), r.repeat)):
                if r.repeat != 1:
                    continue
                e = 0.0 if math.isnan(r.t_eval_s) else r.t_eval_s
                li = 0.0 if math.isnan(r.t_linalg_s) else r.t_linalg_s
                scenario, goal, integ, tol, warm = r.problem
                goals = sweeps.get((scenario, integ, tol, warm))
                # the problem in the label: runs of one scenario at other goals, tolerances or starts are other
                # bars, except a goal sweep's, one bar of its summed times (96 runs would make 96 bars)
                sweep = bool(goals) and goal in goals
                label = (f"{scenario} (goals {fmt(goals[0], 'g')}–{fmt(goals[-1], 'g')}, {integ}, "
                         f"tol {fmt(tol, 'g')}, {warm}) {s}" if sweep else f"{problem_text(r.problem)} {s}")
                # a sweep's runs share a bar; any other run has its own, whatever its label
                b = bars.setdefault(label if sweep else (label, r.run_id),
                                    [label, 0.0, 0.0, 0.0, 0.0, 0, len(goals) if sweep else 0])
                for k, v in enumerate((e, li, max(0.0, r.wall_s - e - li), r.wall_s, 1)):
                    b[1 + k] += v
            per_run += [(b[0], s, *b[1:]) for b in bars.values()]
        if not per_backend:
            return
        self.add("## Where the time goes\n")
        name = "time_split.png"
        figures.time_split({k: v[:3] for k, v in per_backend.items()},
                           [(*b[:6], f"{b[6]} of {b[7]} goals" if b[7] else "") for b in per_run], self.fig(name))
        with open(os.path.join(self.folder, "time_split.csv"), "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            # runs of a sweep's bar: the goals whose first repetition finished, of sweep_goals
            w.writerow(["bar", "backend", "runs", "sweep_goals", "t_eval_s", "t_linalg_s", "t_rest_s", "wall_s"])
            w.writerows([[lab, s, n, g or "", *(f"{v:.10g}" for v in (e, li, rest, wall))]
                         for lab, s, e, li, rest, wall, n, g in per_run])
        self.image(name, "time split per backend: evaluations, linear algebra, rest (wall clock)")
        rows = []
        for s, (ev, la, rest, wall, cpu, n) in per_backend.items():
            def pct(v):  # SLSQP's evaluations are 0.3 % of its time: not "0 %"
                p = 100 * v / wall
                return f"{p:.0f} %" if p >= 1 or p == 0 else f"{p:.1f} %"

            rows.append([s, n, fmt(wall, ".4g"), fmt(cpu, ".4g"), pct(ev), pct(la), pct(rest)])
        self.add(table(["backend", "runs", "wall [s], summed", "CPU [s], summed", "evaluations", "linear algebra",
                        "rest"], rows))
        self.add("Sums over each backend's finished runs (every scenario it ran; the figure's right panel: each "
                 "run's first repetition, and one bar per backend for a goal sweep, a setting run at "
                 f"{MIN_SWEEP_GOALS} goals or more, with its finished runs' times summed over the goals and the "
                 "number of goals they cover beside the total; `time_split.csv` has the bars' seconds). "
                 "**Which clock:** "
                 "the three parts are wall-clock seconds of the steady clock, the clock of `wall_s`, and are "
                 "shares of it: `t_eval_s` is measured around every call of the NLP (f, ∇f, c, J, H, the "
                 "integrator inside them) by the counting wrapper every backend shares; "
                 "`t_linalg_s` is Ipopt's own wall-clock timing of its augmented-system solves "
                 "(`StdAugSystemSolverMultiSolve`: the KKT matrix handed to MUMPS, its analysis, numeric "
                 "factorizations and back solves), the SQP's KKT factorizations and solves (the Riccati "
                 "recursion or the sparse LDL), and for SLSQP the time inside NLopt outside the callbacks (its "
                 "dense least-squares subproblems and BFGS updates: all of SLSQP's own work); the rest is the "
                 "solver's remaining work (Ipopt's and the SQP's vector algebra, the SQP's interior-point QP "
                 "iterations apart from their factorizations and solves, line searches, bookkeeping). There is "
                 "no CPU-time split: on a busy machine each part includes its share of waiting (compare the CPU "
                 "column with the wall column).\n")
        self.newton_steps(per_backend, finished)

    def finished_runs(self, solver):
        """The solver's runs that finished with a solve time: those the time split and the Newton steps sum."""
        return [r for r in self.s.all if r.solver == solver and r.status not in FAILED_TO_FINISH
                and not math.isnan(r.wall_s) and r.wall_s > 0]

    def newton_steps(self, per_backend, finished):
        """The SQP against the interior point in the unit both share: the Newton (KKT) systems solved. Ipopt solves
        one per iteration; the SQP one per interior-point iteration of its QPs (history.csv's qp_iterations, which
        sum to all of them where meta.json says history_qp_iterations; in an older folder a lower bound). The
        other backends report none. per_backend: time_split's sums (la = [1], cpu = [4]) over the runs of finished."""
        rows, export = [], []
        # before this key, history.csv's qp_iterations held the taken step's QP alone: a lower bound of the steps
        every_qp = self.s.meta.get("history_qp_iterations") == "since_previous_row"
        for s, (_, la, _, _, cpu, _) in per_backend.items():
            runs = finished[s]
            its = sum(stats.finite([r.iterations for r in runs]))
            backend = runs[0].backend
            if backend == "ipopt":
                steps = its
            elif backend == "sqp":
                qp = [h[H["qp_iterations"]] for r in runs for h in self.s.history.get(r.run_id, [])]
                steps = sum(qp) if qp and not any(math.isnan(v) for v in qp) else math.nan
            else:
                steps = math.nan
            lower_bound = backend == "sqp" and not every_qp and not math.isnan(steps)
            per_step = ((lambda v: v / steps * 1e3) if steps and not math.isnan(steps) and not lower_bound
                        else (lambda v: math.nan))
            at_least = "≥ " if lower_bound else ""
            rows.append([s, len(runs), fmt(its, ".0f"), at_least + fmt(steps, ".0f"),
                         at_least + fmt(steps / its if its else math.nan, ".3g"),
                         fmt(cpu / its * 1e3 if its else math.nan, ".3g"),
                         fmt(per_step(cpu), ".3g"), fmt(per_step(la), ".3g")])
            export.append([s, len(runs), int(its), "" if math.isnan(steps) or lower_bound else int(steps),
                           *(f"{v:.10g}" for v in (cpu, la))])
        if not any(r[3] != "—" for r in rows):
            return
        self.add("### Iterations and Newton steps: the SQP against the interior point\n")
        self.add(table(["backend", "runs", "iterations, summed", "Newton steps, summed", "steps per iteration",
                        "CPU per iteration [ms]", "CPU per Newton step [ms]", "linear algebra per Newton step [ms]"],
                       rows))
        self.add("The same finished runs as above. A **Newton step** is one solve of a KKT system, the unit both "
                 "methods are made of: Ipopt takes one per iteration (its inertia corrections factor that system "
                 "again), the SQP one per interior-point iteration of its QPs (a QP solved on its predicted active "
                 "set counts its factorizations), summed from `history.csv`'s `qp_iterations`, which count every QP "
                 "of the solve (steering, feasibility and restoration QPs included). One step's linear algebra is the "
                 "factorization and solves of its KKT system (\"Solver settings\" names each backend's: the SQP's "
                 "Riccati recursion over the stages or its sparse LDL, Ipopt's MUMPS on the whole matrix); linear "
                 "algebra per step is `t_linalg_s` (wall clock, see above) over the steps. SLSQP has none (—): "
                 "NLopt reports no iterations of its least-squares subproblems. `newton_steps.csv` has the sums.\n")
        if any(r[3].startswith("≥") for r in rows):
            self.add("**This folder was written before `history.csv` counted every QP** (its `meta.json` has no "
                     "`history_qp_iterations`): its SQP rows hold only the QPs whose steps were taken, so the SQP's "
                     "Newton steps are a lower bound (≥; per step: —, and empty in `newton_steps.csv`).\n")
        with open(os.path.join(self.folder, "newton_steps.csv"), "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["backend", "runs", "iterations", "newton_steps", "cpu_s", "t_linalg_s"])
            w.writerows(export)

    def convergence(self):
        """One figure per transcribed problem (scenario and variant, goal, integrator): every backend and setting
        that ran (first repetition), in history.csv's verified measures (tbreport/convergence.py)."""
        grouped = conv.groups(self.s.all, self.s.history)
        if not grouped:
            return
        self.add("## Convergence\n")
        self.add("One figure per problem (scenario with its variant, goal, integrator) with every backend and setting "
                 "that ran on it (first repetition). Both measures are the **verified** ones of `history.csv` "
                 "(`kkt_primal_inf`, `kkt_dual_inf`): `measure_kkt` at each iterate with least-squares multipliers, "
                 "the rule `nlp_solved` applies to the returned point, so every backend is drawn in one scaling "
                 "(each backend's own `primal_inf`, `dual_inf` stay in `history.csv`). Left against iterations, "
                 "right against the CPU time of the solve; a pipeline's NLPs follow one another. Colour: the "
                 "backend; line style: the NLP ((14)/(22)/(26) solid, (18)/(24) dashed, (20) dotted); marker: the "
                 "setting (tolerance, start) where one backend ran several. Dashed black: the nlp_solved threshold "
                 "10 × tol; dotted gray: the solver's tolerance. Ipopt's restoration-phase iterates belong to "
                 "another NLP and have no verified measure (gaps in its lines); SLSQP's iterate is stamped when "
                 "NLopt moves on from it, one trial evaluation later.\n")
        labels = defaultdict(int)
        for key in grouped:
            labels[key[0]] += 1
        for key in sorted(grouped, key=lambda k: (k[0], k[1], k[2])):
            lab, goal, integ = key
            series = conv.series_of(grouped[key], self.s.history, self.s.nlp_rows)
            if not series:
                continue
            name = f"convergence_{safe(lab)}" + ("" if labels[lab] == 1 else f"_g{fmt(goal, 'g')}_{integ}") + ".png"
            title = f"{lab} (goal {fmt(goal, 'g')} m, {integ})"
            verified = conv.figure(series, self.fig(name), title)
            self.image(name, f"convergence on {title}")
            gaps = sum(s["restoration_gaps"] for s in series)
            if not verified:
                self.add("(This folder's `history.csv` has no verified measures per iteration: the lines are each "
                         "backend's own figures, in its own scaling.)\n")
            elif gaps:
                self.add(f"{gaps} iterates without a verified measure (restoration phase).\n")
            # A line that stops short of its NLP's last iterate would hide how long that solve ran.
            cut = []
            for s in series:
                drawn = np.isfinite(s["primal"]) | np.isfinite(s["dual"])
                if len(s["it"]) and drawn.any() and not drawn[-1]:
                    last = int(np.nonzero(drawn)[0][-1])
                    cut.append(f"{s['label']}: drawn to its iterate {last} of {len(s['it']) - 1}, its last "
                               f"{len(s['it']) - 1 - last} without a verified measure (CPU "
                               f"{fmt(float(np.nanmax(s['cpu'])) - float(s['cpu'][0]), '.3g')} s in all)")
            if cut:
                self.add("Lines that end before their solve did: " + "; ".join(cut) + ".\n")

    def solution_distance(self):
        rows = []
        for p in sorted(self.table, key=problem_text):
            refs = {}
            for s, c in self.table[p].items():
                r = next((x for x in sorted(c.runs, key=lambda x: x.repeat) if x.ok), None)
                if r is not None and self.s.trajectory(r.run_id) is not None:
                    refs[s] = r
            if len(refs) < 2:
                continue
            ref_s = sorted(refs, key=lambda s: (BACKEND_ORDER.get(s.split("-")[0], 9), s))[0]
            tr = self.s.trajectory(refs[ref_s].run_id)
            for s, r in refs.items():
                if s == ref_s:
                    continue
                to = self.s.trajectory(r.run_id)
                if len(to["t"]) != len(tr["t"]):
                    continue
                dq = max(abs(to[k] - tr[k]).max() for k in ("x_b", "q1", "q2"))
                dqd = max(abs(to[k] - tr[k]).max() for k in ("x_b_dot", "q1_dot", "q2_dot"))
                du = max(abs(to[k][:-1] - tr[k][:-1]).max() for k in ("u_w", "u1", "u2"))
                df = abs(r.objective - refs[ref_s].objective) / max(1.0, abs(refs[ref_s].objective))
                rows.append([problem_text(p), f"{s} vs {ref_s}", fmt(dq, ".2e"), fmt(dqd, ".2e"), fmt(du, ".2e"),
                             fmt(df, ".2e")])
        if rows:
            self.add("## How far apart the backends' solutions are\n")
            self.add(table(["problem", "backends", "max Δq [m, rad]", "max Δq̇ [m/s, rad/s]", "max Δu [N m]",
                            "relative Δ objective"], rows))
            self.add("Largest absolute differences over the knots and components of the verified solutions' "
                     "trajectories (first repetition), against the first backend of the list. Large "
                     "differences with a small objective difference mean another local minimum of the same "
                     "quality.\n")

    def scaling(self):
        groups = defaultdict(list)  # (base scenario, goal, integrator, tol, warm) -> scenario labels
        for r in self.s.all:
            groups[(r.base_scenario, r.goal_m, r.integrator, r.tol, r.warm_start)].append(r)
        done = False
        for key, runs in sorted(groups.items(), key=lambda kv: str(kv[0])):
            labels = {r.scenario for r in runs}
            if len(labels) < 2 or not any("@" in lab for lab in labels):
                continue
            points = defaultdict(list)
            for lab in labels:
                for s in self.solvers:
                    c = [r for r in runs if r.scenario == lab and r.solver == s and r.status not in FAILED_TO_FINISH]
                    if not c:
                        continue
                    # n: the NLP's variables from runs.csv (overall row: summed over the pipeline), else result.json
                    n = c[0].n if not math.isnan(c[0].n) else self.s.num_variables(lab)
                    if not n:
                        continue
                    ok = [r for r in c if r.ok]
                    points[s].append((n, stats.median([r.cpu_s for r in (ok or c)]), bool(ok)))
            if not any(len(v) >= 2 for v in points.values()):
                continue
            if not done:
                self.add("## Scaling with the problem size\n")
                done = True
            # one figure per group: the goal, tolerance and start are in its name as in its caption
            name = (f"scaling_{safe(key[0])}_g{safe(fmt(key[1], 'g'))}_{safe(key[2])}_tol{safe(fmt(key[3], 'g'))}"
                    f"_{safe(key[4])}.png")
            slopes = figures.scaling(points, self.fig(name), figures.MIN_SCALING_SIZES)
            self.add(f"{key[0]} (goal {fmt(key[1], 'g')}, {key[2]}, tol {fmt(key[3], 'g')}, {key[4]}), its "
                     f"discretization variants (interval length, horizon, substeps: the number of variables) "
                     f"{', '.join(sorted(labels))}:\n")
            fitted = any(len({p[0] for p in v}) >= figures.MIN_SCALING_SIZES for v in points.values())
            self.image(name, "scaling: median CPU time against the number of variables"
                       + (", with the fitted power law" if fitted else " (too few sizes for a fit)"))
            self.add(table(["backend", "sizes", "fitted log-log slope k (CPU time ~ n^k)"],
                           [[s, len({p[0] for p in points[s]}),
                             fmt(slopes.get(s), ".2f") if s in slopes else
                             f"— (needs {figures.MIN_SCALING_SIZES} sizes)"]
                            for s in self.solvers if s in points]))
            self.add(f"Median CPU time of the verified runs (of the finished ones where none is verified) against "
                     f"the NLP's number of variables n; the slope is a least-squares fit of log t = k log n + b over "
                     f"at least {figures.MIN_SCALING_SIZES} sizes, drawn as a line (two points always fit a line "
                     "exactly, so they give no slope; `bench/matrices/scaling.toml` runs four). A dense method's "
                     "cubic linear algebra shows as a slope near 3; sparse methods stay near 1.\n")

    def goal_sweeps(self):
        """{(scenario label, integrator, tol, warm): sorted goals} of each setting run at MIN_SWEEP_GOALS goals or
        more (timed-out runs too): the goal sweeps, which "Across goals" draws and the time split sums."""
        groups = defaultdict(set)
        for p in self.table:
            if not math.isnan(p[1]):
                groups[(p[0], p[2], p[3], p[4])].add(p[1])
        return {k: sorted(g) for k, g in groups.items() if len(g) >= MIN_SWEEP_GOALS}

    def across_goals(self):
        """Each goal sweep (goal_sweeps()): every solver's median CPU time and iterations against the
        goal (a figure), and per solver the spread over the goals and its ratio to the fastest at each goal
        (table, exported as across_goals.csv: one row per scenario setting, goal and solver)."""
        done, export = False, []
        for key, goals in sorted(self.goal_sweeps().items(), key=lambda kv: str(kv[0])):
            if not done:
                self.add("## Across goals\n")
                self.add("One goal is one path of each solver, and the path moves with the goal (docs/decisions.md, "
                         "\"One goal is one draw\"): here each scenario solved at three goals or more, per solver. "
                         "Median CPU time and iterations over the `nlp_solved` repetitions at each goal (over the finished "
                         "ones, hollow markers, where none is; a goal where every run timed out or crashed "
                         "has no marker but counts in \"goals nlp_solved\"); \"CPU / fastest\": at each goal where the "
                         "solver is nlp_solved, its median CPU time over the fastest nlp_solved solver's, summarised by "
                         "the geometric mean and the range over those goals.\n")
                done = True
            points, ratios, attempted = defaultdict(list), defaultdict(list), defaultdict(int)
            for g in goals:
                row = self.table[(key[0], g, key[1], key[2], key[3])]
                best = min([c.time() for c in row.values() if c.solved], default=math.nan)
                for s in self.solvers:
                    c = row.get(s)
                    if c is None:
                        continue
                    attempted[s] += 1  # a goal where every run timed out or crashed counts, unverified
                    runs = [r for r in c.runs if r.status not in FAILED_TO_FINISH]
                    if not runs:
                        export.append([key[0], key[1], key[2], key[3], g, s, math.nan, math.nan, 0, math.nan])
                        continue
                    t = c.time() if c.solved else stats.median([r.cpu_s for r in runs])
                    it = (stats.median([r.iterations for r in c.runs if r.ok]) if c.solved
                          else stats.median([r.iterations for r in runs]))
                    points[s].append((g, t, it, c.solved))
                    if c.solved and best > 0:
                        ratios[s].append(t / best)
                    export.append([key[0], key[1], key[2], key[3], g, s, t, it, int(c.solved),
                                   t / best if c.solved and best > 0 else math.nan])
            name = f"across_goals_{safe(key[0])}_{safe(key[1])}_tol{safe(fmt(key[2], 'g'))}_{safe(key[3])}.png"
            title = f"{key[0]} ({key[1]}, tol {fmt(key[2], 'g')}, {key[3]}) at {len(goals)} goals"
            figures.across_goals(points, self.fig(name), title)
            self.add(f"### {title}\n")
            self.image(name, "median CPU time and iterations against the goal, per solver")
            rows = []
            for s in self.solvers:
                if not attempted[s]:
                    continue
                ok = [p for p in points.get(s, []) if p[3]]
                ts, its, rs = [p[1] for p in ok], [p[2] for p in ok], ratios[s]
                gm = math.exp(sum(math.log(r) for r in rs) / len(rs)) if rs else math.nan
                rows.append([s, f"{len(ok)}/{attempted[s]}", fmt(stats.median(ts), ".4g"),
                             f"{fmt(min(ts), '.4g')}–{fmt(max(ts), '.4g')}" if ts else "—",
                             f"{fmt(min(its), 'g')}–{fmt(max(its), 'g')}" if its else "—", fmt(gm, ".2f"),
                             f"{fmt(min(rs), '.2f')}–{fmt(max(rs), '.2f')}" if rs else "—"])
            self.add(table(["backend", "goals nlp_solved", "median CPU [s]", "CPU range [s]", "iterations range",
                            "CPU / fastest: geometric mean", "CPU / fastest: range"], rows))
        if export:
            with open(os.path.join(self.folder, "across_goals.csv"), "w", newline="") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(["scenario", "integrator", "tol", "warm_start", "goal_m", "backend", "cpu_s_median",
                            "iterations_median", "nlp_solved", "cpu_over_fastest"])
                w.writerows([[f"{v:.10g}" if isinstance(v, float) else v for v in r] for r in export])

    def scenario_tables(self):
        self.add("## Results per scenario\n")
        for lab in sorted({r.scenario for r in self.s.all}):
            runs = [r for r in self.s.all if r.scenario == lab]
            self.add(f"### {lab}\n")
            groups = defaultdict(list)
            for r in runs:
                groups[(r.goal_m, r.solver, r.integrator, r.hessian, r.tol, r.warm_start)].append(r)
            rows = []
            for key in sorted(groups, key=lambda k: (k[0], k[2], k[4], k[5], BACKEND_ORDER.get(k[1], 9), k[1])):
                g = groups[key]
                status = Counter(r.status for r in g).most_common(1)[0][0]
                ok = sum(r.ok for r in g)
                measured = [r for r in g if not math.isnan(r.plan_consistent)]
                cons = f"{sum(r.consistent for r in measured)}/{len(measured)}" if measured else "not measured"
                rows.append([fmt(key[0], "g"), key[1], key[2], key[3], fmt(key[4], "g"), key[5], status,
                             f"{ok}/{len(g)}", cons, fmt(stats.median([r.iterations for r in g]), ".0f"),
                             fmt(stats.median([r.cpu_s for r in g]), ".4g"),
                             fmt(stats.median([r.wall_s for r in g]), ".4g"),
                             fmt(stats.median([r.objective for r in g]), ".8g"),
                             fmt(max(stats.finite([r.primal_inf for r in g]), default=math.nan), ".1e"),
                             fmt(max(stats.finite([r.dual_inf for r in g]), default=math.nan), ".1e"),
                             fmt(stats.median([r.landing_error_m for r in g]), ".2e"),
                             fmt(min(stats.finite([r.min_margin_knots_Nm for r in g]), default=math.nan), ".4g"),
                             fmt(min(stats.finite([r.min_margin_fine_Nm for r in g]), default=math.nan), ".4g")])
            self.add(table(["goal", "backend", "integrator", "hessian", "tol", "start", "solver's status",
                            "nlp_solved", "plan_consistent", "iterations", "CPU [s]", "wall [s]", "objective", "primal inf", "dual inf", "landing error [m]",
                            "min margin knots [N m]", "min margin fine [N m]"], rows))
            nl = [r for r in self.s.nlp_rows if r.scenario == lab]
            if len({r.nlp for r in nl}) > 1:
                per = defaultdict(list)
                for r in nl:
                    per[(r.nlp, r.solver)].append(r)
                self.add(table(["NLP", "backend", "runs", "nlp_solved", "iterations", "CPU [s]", "wall [s]",
                                "objective"],
                               [[k[0], k[1], len(v), sum(r.ok for r in v),
                                 fmt(stats.median([r.iterations for r in v]), ".0f"),
                                 fmt(stats.median([r.cpu_s for r in v]), ".4g"),
                                 fmt(stats.median([r.wall_s for r in v]), ".4g"),
                                 fmt(stats.median([r.objective for r in v]), ".8g")]
                                for k, v in sorted(per.items())]))
        self.add("`solver's status` is the backend's own word for its last NLP (the most frequent over repetitions); "
                 "the verdicts are the `nlp_solved` and `plan_consistent` counts beside it (\"Verdicts per run\"). "
                 "Medians over repetitions (iterations, CPU and wall time of the solves, objective, landing error), maxima of the verified "
                 "infeasibilities, minima of the balance margins ('fine': the open-loop replay at 10× the knot "
                 "rate). The landing error and 'fine' margin are the open-loop replay's (they decide nothing; "
                 "the plan's own figures are in \"Verdicts per run\"). The objective of an overall row is the "
                 "(26a) cost of the whole motion.\n")

    def rep_tuple(self, lab, goal=None):
        """(run, result.json, trajectory, release index, robot) of the representative run of `lab` (at `goal`), or
        None where there is none with a trajectory and a robot."""
        r = self.representative(lab, goal=goal)
        if r is None:
            return None
        res = self.s.result(r.run_id) or {}
        info = res.get("scenario_info") or {}
        robot = info.get("robot")
        if not robot:
            return None
        return (r, res, self.s.trajectory(r.run_id), int(res.get("release_index", info.get("N_t", 0))), robot)

    def twin_pair(self, a, b):
        """The shown runs of two scenarios compared with each other (A1 and A2, balance on and off, S1 and S2), at
        one goal: where the two shown runs are at different goals (a goal sweep), the other scenario's run at the
        first one's goal, or the first's at the other's; None where they share no goal."""
        ra, rb = self.reps.get(a), self.reps.get(b)
        if not ra or not rb:
            return None
        if ra[0].goal_m == rb[0].goal_m:
            return ra, rb
        rb2 = self.rep_tuple(b, goal=ra[0].goal_m)
        if rb2:
            return ra, rb2
        ra2 = self.rep_tuple(a, goal=rb[0].goal_m)
        return (ra2, rb) if ra2 else None

    def motions(self):
        labels = sorted({r.scenario for r in self.s.all if "@" not in r.scenario})
        done = False
        for lab in labels:
            rep = self.rep_tuple(lab)
            if rep is None:
                continue
            r, res, traj, rel, robot = rep
            info = res.get("scenario_info") or {}
            self.reps[lab] = rep
            if not done:
                self.add("## Solved scenarios: the motions\n")
                self.add("For each scenario, the verified run of the first backend in the order ipopt, sqp, slsqp "
                         "(at the scenario's own goal, RK4, exact Hessian, default tolerance, cold start, first "
                         "repetition where available); "
                         "when no run of a scenario is verified, the first the solver called a success, marked "
                         "as not verified.\n")
                done = True
            title = f"{lab}: {r.backend}, {r.integrator}, goal {fmt(r.goal_m, 'g')} m"
            if not r.ok:
                title += " (NOT nlp_solved)"
            elif r.plan_consistent == 0:  # NaN: not measured (a runs.csv from before the verdict)
                title += " (NOT plan_consistent)"
            self.add(f"### {lab}\n")
            rv = res.get("release_velocity") or [math.nan, math.nan]
            verdict = ("" if r.plan_consistent != 0 else f" (**not plan_consistent**: {getattr(r, 'plan_check', '')})") \
                if r.ok else " (**not nlp_solved**: " + r.status + ")"
            self.add(f"Run `{r.run_id}`{verdict}: release at t = {fmt(res.get('release_time'), '.3f')} s with velocity "
                     f"({fmt(rv[0], '.4f')}, {fmt(rv[1], '.4f')}) m/s, flight time {fmt(res.get('flight_time'), '.4f')} "
                     f"s, range {fmt(res.get('range'), '.4f')} m, landing error {fmt(r.landing_error_m, '.2e')} m "
                     f"open loop ({fmt(r.landing_error_exact_m, '.2e')} m from the exact release state), "
                     f"minimum balance margin {fmt(r.min_margin_knots_Nm, '.4g')} N m at the knots.\n")
            name = f"motion_{safe(lab)}.png"
            figures.motion(robot, [(traj, rel, None)], info.get("bounds"), self.fig(name), title + "   (dashed: release)")
            self.image(name, f"motion of {lab}")
            name = f"snapshots_{safe(lab)}.png"
            figures.snapshots(robot, traj, rel, r.goal_m, self.fig(name), title)
            self.image(name, f"snapshots of {lab}")
            self.animate(lab, robot, traj, rel, r)
        self.approach_overlays(labels)
        # Balance on/off (Fig. 9): a scenario and its "-nobalance" twin.
        for lab in labels:
            twin = lab + "-nobalance"
            pair = self.twin_pair(lab, twin)
            if pair:
                a, b = pair
                self.add(f"### Balance constraint on and off: {lab} vs {twin}\n")
                name = f"balance_{safe(lab)}.png"
                figures.balance_comparison(a[4], (a[2], a[3]), (b[2], b[3]), self.fig(name),
                                           (f"{lab} (balance on)", f"{twin} (balance off)"))
                self.image(name, "balance on/off")
                out_a = (a[1].get("validation") or {}).get("knots_outside_support", [])
                out_b = (b[1].get("validation") or {}).get("knots_outside_support", [])
                self.add(f"Knots with the ZMP outside the support: {len(out_a)} with the balance constraint, "
                         f"{len(out_b)} without{(' (' + ', '.join(map(str, out_b[:20])) + ')') if out_b else ''}.\n")

    def animate(self, lab, robot, traj, rel, r):
        """An animated GIF of the motion (tbreport/animation.py), linked from the report."""
        if not animation.available():
            self.add("(No animation: python3-pil is not installed.)\n")
            return
        name = f"motion_{safe(lab)}.gif"
        path = os.path.join(self.fig_dir, name)
        frames = animation.motion_gif(robot, traj, rel, r.goal_m, path, f"{lab} ({r.backend})")
        self.animations.append(name)
        self.add(f"[Animation of the motion (GIF, {frames} frames)](figures/{name})\n")

    def approach_overlays(self, labels):
        """Approach 1 against Approach 2 on the same experiment (paper Fig. 8): "<x>-a1" beside "<x>-a2"."""
        for lab in labels:
            if "-a1" not in lab:
                continue
            twin = lab.replace("-a1", "-a2", 1)
            pair = self.twin_pair(lab, twin)
            if not pair:
                continue
            a, b = pair
            self.add(f"### Approach 1 and Approach 2: {lab} vs {twin} (paper Fig. 8)\n")
            name = f"approaches_{safe(lab)}_{safe(twin)}.png"
            bounds = ((a[1].get("scenario_info") or {}).get("bounds"))
            figures.motion(a[4], [(a[2], a[3], f"A1 ({lab})"), (b[2], b[3], f"A2 ({twin})")], bounds, self.fig(name),
                           f"{lab} (blue) and {twin} (green) at goal {fmt(a[0].goal_m, 'g')} m: {a[0].backend} / "
                           f"{b[0].backend}; line style: the component")
            self.image(name, f"{lab} and {twin} overlaid")

    def max_range(self):
        self.mr = {}
        self.savings = []
        if not self.s.max_range:
            return
        self.add("## Maximum reachable goal (max-range)\n")
        rows, figs = [], []
        for name, mr in self.s.max_range:
            scen = mr[0].get("scenario", name)
            out = {}
            for mode in ("cold", "warm"):
                ok = [float(r["goal"]) for r in mr if r["warm_start"] == mode and r["success"] == "1"]
                out[mode] = max(ok) if ok else math.nan
            both = defaultdict(dict)
            for r in mr:
                both[r["goal"]][r["warm_start"]] = r
            # CPU time, the report's clock, where the CSV has it (max-range's CSVs from before cpu_s: wall time)
            clock = "cpu_s" if all(not math.isnan(num(r.get("cpu_s"))) for r in mr) else "wall_s"
            pairs = [(float(v["cold"][clock]), float(v["warm"][clock])) for v in both.values()
                     if "cold" in v and "warm" in v and v["cold"]["success"] == "1" and v["warm"]["success"] == "1"]
            total_c = sum(p[0] for p in pairs)
            total_w = sum(p[1] for p in pairs)
            saving = total_c / total_w if total_w > 0 else math.nan
            med = stats.median([p[0] / p[1] for p in pairs if p[1] > 0])
            if not math.isnan(saving):
                self.savings.append((f"{scen} {mr[0].get('backend', '')}", saving))
            # the larger of the two (max(nan, x) would be nan where cold never succeeded)
            self.mr.setdefault(scen, []).append(max(stats.finite(out.values()), default=math.nan))

            rows.append([scen, mr[0].get("backend", ""), mr[0].get("integrator", ""), mr[0].get("first_goal_m", ""),
                         fmt(out["cold"], "g"), fmt(out["warm"], "g"), len(pairs), fmt(total_c, ".3g"),
                         fmt(total_w, ".3g"), clock.replace("_s", ""), times(saving), times(med)])
            figs.append((f"max_range_{safe(name)}.png", mr, f"{scen}, {mr[0].get('backend', '')}", clock))
        self.add(table(["scenario", "backend", "integrator", "first goal [m]", "max goal cold", "max goal warm",
                        "goals solved both ways", "cold total [s]", "warm total [s]", "clock", "saving (totals)",
                        "saving (median ratio)"], rows))
        self.add("Goals increase in fixed steps from the start goal; the search begins at the first goal solved "
                 "(lower goals that fail are kept in the CSV) and ends at the first goal after it solved neither "
                 "cold nor warm; a warm solve starts from the previous goal's solution (primal and multipliers). "
                 "The saving counts the goals solved both ways, in CPU time (`cpu_s`; the column `clock` says "
                 "wall where a CSV from before that column has only `wall_s`). The paper reports a 4× saving.\n")
        for name, mr, title, clock in figs:
            figures.max_range(mr, self.fig(name), title, clock)
            self.image(name, title)

    def paper_table(self):
        self.add("## The paper's results beside ours\n")
        rows = []
        for name, scen, g_max, v, tf, rng in PAPER:
            ours_max = max(stats.finite(self.mr.get(scen, [])), default=math.nan) if hasattr(self, "mr") else math.nan
            rep = getattr(self, "reps", {}).get(scen)
            if rep is None:
                r = self.representative(scen, need_trajectory=False)
                res = (self.s.result(r.run_id) or {}) if r else {}
            else:
                res = rep[1]
            rv = res.get("release_velocity")
            ours_v = f"({rv[0]:.4f}, {rv[1]:.4f})" if rv and None not in rv else "—"
            goal = res.get("goal")
            rows.append([name, fmt(g_max, "g"), fmt(ours_max, "g"),
                         f"({v[0]:.4f}, {v[1]:.4f})" if v else "—", ours_v, fmt(tf, ".4f"),
                         fmt(res.get("flight_time"), ".4f"), fmt(rng, ".4f"), fmt(res.get("range"), ".4f"),
                         fmt(goal, "g")])
        self.add(table(["experiment", "max goal: paper", "ours", "release velocity [m/s]: paper", "ours",
                        "flight time [s]: paper", "ours", "range [m]: paper", "ours", "our goal [m]"], rows))
        self.add("The paper's figures come from its own robot (parameters unpublished) and MATLAB's SQP; ours from "
                 "this project's robot `paper-mm` (spec section 6). Our release figures are those of the run shown "
                 "for the scenario, at its goal; our maximum goal comes from max-range results in this folder "
                 "(`max_range/*.csv`), when there are any.\n")

    def findings(self):
        """The paper's qualitative findings (spec section 7), checked on this folder's runs where it has them."""
        rows = []

        def verdict(ok):
            return "yes" if ok else "**no**"

        mr = getattr(self, "mr", {})
        reach = {a: max(stats.finite(mr.get(f"paper-a{a}", [])), default=math.nan) for a in (0, 1, 2)}
        if all(not math.isnan(v) for v in reach.values()):
            rows.append(["A0 < A1 = A2 in reach", f"max goals {reach[0]:g}, {reach[1]:g}, {reach[2]:g} m",
                         verdict(reach[0] < reach[1] and abs(reach[1] - reach[2]) < 0.05)])

        def stopping_effort(r):
            traj, k = r[2], r[3]
            dt = traj["t"][1:] - traj["t"][:-1]
            u = (traj["u1"][:-1] ** 2 + traj["u2"][:-1] ** 2) * dt
            return float(u[k:].sum())

        def at(pair):  # the goal two compared runs share
            return f" (goal {fmt(pair[0][0].goal_m, 'g')} m)"

        a12 = self.twin_pair("paper-a1", "paper-a2")
        if a12:
            e1, e2 = stopping_effort(a12[0]), stopping_effort(a12[1])
            rows.append(["A2 spends less stopping effort on u1, u2 than A1",
                         f"∫(u1² + u2²) dt over the stopping phase{at(a12)}: A1 {e1:.4g}, A2 {e2:.4g} N² m² s",
                         verdict(e2 < e1)])
        margins = [(lab, self.reps[lab][0].min_margin_knots_Nm) for lab in ("paper-a0", "paper-a1", "paper-a2")
                   if lab in getattr(self, "reps", {})]
        if margins:
            rows.append(["under (28) the balance constraint is inactive",
                         ", ".join(f"{lab}: min margin {m:.4g} N m" for lab, m in margins),
                         verdict(all(m > 1.0 for _, m in margins))])
        t70 = self.twin_pair("paper-a2-torque70", "paper-a2-torque70-nobalance")
        if t70:
            on, off = t70
            n_on = len((on[1].get("validation") or {}).get("knots_outside_support", []))
            n_off = len((off[1].get("validation") or {}).get("knots_outside_support", []))
            # Between knots too: the intervals' exact flows from their knots (absent in older results).
            i_on = (on[1].get("validation") or {}).get("intervals_outside_support")
            i_off = (off[1].get("validation") or {}).get("intervals_outside_support")
            between = "" if i_on is None or i_off is None else \
                f"; intervals outside the support (exact flow from each knot): {len(i_on)} with, {len(i_off)} without"
            rows.append(["under (29), dropping balance lets the ZMP leave the support; keeping it is balance-safe",
                         f"knots outside the support{at(t70)}: {n_on} with, {n_off} without; min margin "
                         f"{on[0].min_margin_knots_Nm:.4g} / {off[0].min_margin_knots_Nm:.4g} N m{between}",
                         verdict(n_on == 0 and n_off > 0 and (i_on is None or len(i_on) == 0))])
        for c in (1, 2, 3):
            pair = self.twin_pair(f"aggressive-c{c}-s1", f"aggressive-c{c}-s2")
            if not pair:
                continue
            s1, s2 = pair

            def rel_dist(r):
                return r[0].goal_m - (r[1].get("release_position") or [math.nan])[0]

            def stop_dist(r):
                return float(r[2]["x_b"][-1] - r[2]["x_b"][r[3]])

            def executable(r):
                e = r[0].executable
                return "not run" if math.isnan(e) else ("yes" if e else "no")

            # The finding is about motions a robot performs: said on plans not executable in MuJoCo, it says so.
            ok = rel_dist(s2) > rel_dist(s1) and abs(stop_dist(s2)) < abs(stop_dist(s1))
            both = executable(s1) == "yes" and executable(s2) == "yes"
            rows.append([f"C{c}: S2 (rho = 1000) releases farther from the goal and stops in a shorter base "
                         "distance than S1",
                         f"release distance to the goal{at(pair)} S1 {rel_dist(s1):.3f} m, S2 {rel_dist(s2):.3f} m; base "
                         f"stopping distance S1 {stop_dist(s1):.3f} m, S2 {stop_dist(s2):.3f} m; plans executable "
                         f"(MuJoCo, closed loop): S1 {executable(s1)}, S2 {executable(s2)}",
                         verdict(ok) + ("" if both else " (plans not both executable)")])
        savings = getattr(self, "savings", [])
        if savings:
            rows.append(["warm-starting from a neighbouring goal cuts solve time (the paper: 4×)",
                         ", ".join(f"{n}: {v:.2f}×" for n, v in savings), verdict(all(v > 1 for _, v in savings))])
        if rows:
            self.add("### The paper's qualitative findings\n")
            self.add(table(["finding", "ours", "reproduced"], rows))

    def executions(self):
        """Plans executed in MuJoCo: every DIR/executions/<plan>/ holding execution.json (closed loop) and
        execution-open-loop.json (`throwbench execute`, scripts/demo.sh), a table and one figure each."""
        root = os.path.join(self.folder, "executions")
        plans = sorted(d for d in (os.listdir(root) if os.path.isdir(root) else [])
                       if os.path.exists(os.path.join(root, d, "execution.json")))
        if not plans:
            return
        self.add("## Plans executed in MuJoCo\n")
        self.add("The planned torques as feedforward plus the tracking law (closed loop) or alone (open loop), on the "
                 "robot with a free planar base standing on its wheel and two casters (real contacts), the ball "
                 "held until the release time (README \"throwbench execute\"). `executable` needs a landing within "
                 "2 cm of the goal, every support loaded throughout, rest at the end and the plan's torques within "
                 "their bounds.\n")
        rows = []
        for plan in plans:
            for stem, loop in (("execution", "closed"), ("execution-open-loop", "open")):
                path = os.path.join(root, plan, stem + ".json")
                if not os.path.exists(path):
                    continue
                with open(path) as f:
                    e = json.load(f)
                fz = e.get("min_support_force_N", {})
                du = e.get("tracking_torque_max") or [None] * 3
                rows.append([plan, loop, "yes" if e.get("executable") else "**no**", fmt(e.get("landing_error_m")),
                             " / ".join(fmt(fz.get(k), ".4g") for k in ("wheel", "rear", "front")),
                             " / ".join(fmt(v) for v in du), fmt(e.get("end_speed")), fmt(e.get("sensitivity")),
                             e.get("reasons", "")])
        self.add(table(["plan", "loop", "executable", "landing error [m]", "min normal force wheel / rear / front [N]",
                        "tracking torque max [N m]", "end speed", "landing sensitivity", "why not"], rows))
        for plan in plans:
            name = f"execution-{safe(plan)}.png"
            out = self.fig(name)
            script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot_execution.py")
            done = subprocess.run([sys.executable, script, os.path.join(root, plan), "--out", out],
                                  capture_output=True, text=True)
            if done.returncode == 0:
                self.image(name, f"{plan}: planned vs executed (closed loop)")
            else:
                self.figures.remove(name)
                self.add(f"(no figure for {plan}: {done.stderr.strip()})\n")

    def section(self, fn):
        """Runs one section into its own buffer (so sections can be computed in one order, printed in another)."""
        keep, self.md = self.md, []
        fn()
        out, self.md = self.md, keep
        return out

    def render(self):
        head = self.section(self.header) + self.section(self.solver_settings)
        summary = self.section(self.backend_summary)
        max_range = self.section(self.max_range)
        motions = self.section(self.motions)
        paper = self.section(self.paper_table)  # uses the max-range results and the motions' runs
        paper += self.section(self.findings)
        rest = []
        for fn in (self.verdicts, self.executions, self.scenario_tables, self.repetitions, self.time_split, self.convergence, self.solution_distance,
                   self.scaling, self.across_goals):
            rest += self.section(fn)
        self.md = head + paper + summary + max_range + rest + motions
        path = os.path.join(self.folder, "report.md")
        with open(path, "w") as f:
            f.write("\n".join(self.md))
        return path


def safe(text):
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in str(text))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", help="a results folder written by throwbench suite")
    ap.add_argument("--shift", type=float, default=0.1,
                    help="shift of the shifted geometric mean of times [s] (default 0.1)")
    a = ap.parse_args()
    if not 0 <= a.shift <= 1e3:  # also NaN
        raise SystemExit(f"render: --shift: must be a number in [0, 1000] s (got {a.shift:g})")
    rep = Report(a.folder, a.shift)
    path = rep.render()
    print(f"report: {path} ({len(rep.figures)} figures and {len(rep.animations)} animations in {rep.fig_dir})")


if __name__ == "__main__":
    main()
