"""Convergence figures: one per transcribed problem (scenario with its variant, goal, integrator), every backend and
setting that ran on it, in the verified measures of history.csv (one scaling for every backend), against
iterations and against CPU time, with the tolerances drawn."""
import math
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .data import H  # noqa: E402
from .figures import color  # noqa: E402

# One line style per NLP of a pipeline, the same in every figure: the NLP is the style, the solver the colour.
NLP_STYLE = {"(14)": "-", "(18)": "--", "(20)": ":", "(22)": "-", "(24)": "--", "(26)": "-"}
# Settings of one solver on one problem (tolerance, start) are told apart by their marker.
MARKERS = ["o", "s", "^", "D", "v", "P", "X"]
FLOOR = 1e-16  # a measure of exactly 0 is drawn here (log axes)
VERIFY_FACTOR = 10  # nlp_solved: both verified measures at most 10 x the run's tolerance (bench/lib/pipeline.hpp)


def groups(runs, history):
    """{(scenario, goal_m, integrator): [run, ...]}: the runs (first repetition) with a history, per problem."""
    out = defaultdict(list)
    for r in runs:
        if r.repeat == 1 and history.get(r.run_id):
            out[(r.scenario, r.goal_m, r.integrator)].append(r)
    return out


def series_of(runs, history, nlp_rows):
    """One series per run and NLP: dict(label, solver, nlp, marker, it, cpu, primal, dual, verified, tol).
    Iterations and CPU time run on across a pipeline's NLPs (each NLP starts where the previous one ended)."""
    def setting(r):
        return (r.hessian, r.tol, r.warm_start)

    settings = sorted({setting(r) for r in runs}, key=str)
    vary = [len({s[k] for s in settings}) > 1 for k in range(3)]
    per_solver = defaultdict(list)
    for r in runs:
        if setting(r) not in per_solver[r.solver]:
            per_solver[r.solver].append(setting(r))
    nlp_cpu = {(n.run_id, n.nlp): n.cpu_s for n in nlp_rows}
    order = {"ipopt": 0, "sqp": 1, "slsqp": 2}
    out = []
    for r in sorted(runs, key=lambda r: (order.get(r.backend, 9), r.solver, str(setting(r)))):
        hs = history[r.run_id]
        by_nlp = defaultdict(list)
        for h in hs:
            by_nlp[h[H["nlp"]]].append(h)
        it0, t0 = 0, 0.0
        parts = [r.solver]
        if vary[1]:
            parts.append(f"tol {r.tol:g}")
        if vary[2]:
            parts.append(r.warm_start)
        for nlp, rows in by_nlp.items():
            it = np.array([h[H["iter"]] for h in rows], dtype=float) + it0
            cpu = np.array([h[H["cpu_s"]] for h in rows], dtype=float) + t0
            kp = np.array([h[H["kkt_primal_inf"]] for h in rows], dtype=float)
            kd = np.array([h[H["kkt_dual_inf"]] for h in rows], dtype=float)
            verified = bool(np.isfinite(kp).any() or np.isfinite(kd).any())
            if not verified:  # a history.csv from before the verified columns: the backend's own figures
                kp = np.array([h[H["primal_inf"]] for h in rows], dtype=float)
                kd = np.array([h[H["dual_inf"]] for h in rows], dtype=float)
            label = " ".join(parts) + (f" {nlp}" if len(by_nlp) > 1 else "")
            out.append(dict(label=label, solver=r.solver, nlp=nlp,
                            marker=MARKERS[per_solver[r.solver].index(setting(r)) % len(MARKERS)]
                            if len(per_solver[r.solver]) > 1 else None,
                            it=it, cpu=cpu, primal=kp, dual=kd, verified=verified, tol=r.tol,
                            restoration_gaps=int(np.sum(~np.isfinite(kd))) if verified else 0, run=r))
            it0 = it[-1] + 1 if len(it) else it0
            step = nlp_cpu.get((r.run_id, nlp), math.nan)
            t0 += step if not math.isnan(step) else (np.nanmax(cpu) - t0 if np.isfinite(cpu).any() else 0.0)
    return out


def figure(series, path, title):
    """2 x 2: primal infeasibility and stationarity against iterations and against CPU time."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.6), sharey="row")
    have_time = any(np.isfinite(s["cpu"]).any() for s in series)
    for s in series:
        ls = NLP_STYLE.get(s["nlp"], "-.")
        # every tenth point by count: matplotlib's fractional markevery raises on a line with no finite point
        # (SLSQP's own figures have no dual infeasibility where the verified measure was skipped)
        kw = dict(color=color(s["solver"]), ls=ls, lw=1.4, marker=s["marker"], ms=3.5,
                  markevery=max(1, len(s["it"]) // 10))
        for row, key in ((0, "primal"), (1, "dual")):
            y = np.where(np.isfinite(s[key]), np.maximum(s[key], FLOOR), np.nan)
            axes[row, 0].semilogy(s["it"], y, label=s["label"], **kw)
            if have_time:  # log time: a 0.1 s and a 10 s solve on one axis
                axes[row, 1].loglog(np.maximum(s["cpu"], 1e-4), y, **kw)
    tols = sorted({s["tol"] for s in series})
    for k, tol in enumerate(tols):
        for ax in axes.flat:
            ax.axhline(VERIFY_FACTOR * tol, color="k", ls="--", lw=0.9,
                       label=(f"nlp_solved threshold {VERIFY_FACTOR} × tol = {VERIFY_FACTOR * tol:g}"
                              if ax is axes[0, 0] else None))
            ax.axhline(tol, color="0.45", ls=":", lw=0.9,
                       label=f"solver tolerance tol = {tol:g}" if ax is axes[0, 0] else None)
    verified = all(s["verified"] for s in series)
    what = "verified (measure_kkt, one scaling for all)" if verified else "as each backend reports it"
    axes[0, 0].set_ylabel("primal infeasibility\n(max violation, each row in its unit)", fontsize=9)
    axes[1, 0].set_ylabel("stationarity\n(scaled, least-squares multipliers)" if verified
                          else "dual infeasibility\n(each backend's own scaling)", fontsize=9)
    axes[0, 0].set_title(f"against iterations ({what})", fontsize=9)
    axes[0, 1].set_title("against CPU time of the solve", fontsize=9)
    for ax in axes[1, :]:
        ax.set_xlabel("iteration (the pipeline's NLPs one after the other)" if ax is axes[1, 0]
                      else "CPU time since the solve began [s] (log)", fontsize=9)
    if not have_time:
        for ax in axes[:, 1]:
            ax.text(0.5, 0.5, "no per-iteration times in history.csv", ha="center", va="center",
                    transform=ax.transAxes, fontsize=9)
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.06 + 0.03 * ((len(labels) - 1) // 4), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return verified
