"""The report's figures (PNG, matplotlib Agg)."""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import robot as rb  # noqa: E402

COLORS = {"ipopt": "tab:blue", "sqp": "tab:green", "slsqp": "tab:red", "ipopt-qn": "tab:cyan", "sqp-qn": "tab:olive"}
DPI = 110


def color(solver):
    return COLORS.get(solver, "tab:gray")


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def performance_profiles(panels, path, title):
    """panels: {metric: (label, taus, {solver: rho})}, one Dolan-Moré profile per panel (2 x 2)."""
    keys = list(panels)
    cols = 2 if len(keys) > 1 else 1
    rows = (len(keys) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.4 * rows), squeeze=False)
    for ax, key in zip(axes.flat, keys):
        label, taus, rho = panels[key]
        for s, r in rho.items():
            ax.step(taus, r, where="post", label=s, color=color(s), lw=2)
        ax.set_xscale("log", base=2)
        ax.set_xlim(1, taus[-1])
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(rf"$\tau$ ({label} / best on the problem, log scale)", fontsize=9)
        ax.set_ylabel(r"fraction of problems within $\tau$", fontsize=9)
        ax.set_title(f"by {label}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    for ax in list(axes.flat)[len(keys):]:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    save(fig, path)


def normalised_sgm(values, path, shift, what="CPU time"):
    fig, ax = plt.subplots(figsize=(5.0, 2.8))
    names = list(values)
    ax.barh(names, [values[n] for n in names], color=[color(n) for n in names])  # named on the axis
    for i, n in enumerate(names):
        ax.text(values[n], i, f" {values[n]:.2f}", va="center", fontsize=9)
    ax.axvline(1, color="k", lw=0.8, label="best = 1")
    ax.set_xlabel(f"shifted geometric mean of {what} / best (shift {shift:g} s)")
    ax.invert_yaxis()
    ax.set_xlim(0, max(values.values()) * 1.25)
    ax.legend(fontsize=7, loc="lower right")
    save(fig, path)


def convergence(series, path, title):
    """series: list of (label, solver, iters, primal_inf, dual_inf)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=False)
    styles = ["-", "--", ":", "-."]
    for k, (label, solver, it, p, d) in enumerate(series):
        ls = styles[k % len(styles)] if label.count(" ") else "-"
        for ax, y in ((axes[0], p), (axes[1], d)):
            y = np.where(np.asarray(y) > 0, y, np.nan)
            ax.semilogy(it, y, ls, color=color(solver), label=label, lw=1.5)
    axes[0].set_title("primal infeasibility", fontsize=10)
    axes[1].set_title("dual infeasibility (as each backend reports it)", fontsize=10)
    for ax in axes:
        ax.set_xlabel("iteration")
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    save(fig, path)


def time_split(split, per_run, path):
    """split: {solver: (eval, linalg, rest)} summed wall seconds; per_run: [(label, solver, eval, linalg, rest,
    wall, note)], the note printed after the bar's total (a goal sweep's "k of n goals", or empty). Left: each
    backend's shares of its summed wall time; right: each bar's (a run, or a goal sweep's runs summed)."""
    parts = (("evaluations (f, ∇f, c, J, H)", "tab:orange"), ("linear algebra", "tab:purple"),
             ("rest of the solver", "tab:gray"))
    fig, axes = plt.subplots(1, 2, figsize=(12, 1.6 + 0.32 * max(len(split), len(per_run))),
                             gridspec_kw={"width_ratios": [1, 1.4]})
    ax = axes[0]
    names = list(split)
    left = np.zeros(len(names))
    tot = np.array([sum(split[n]) for n in names])
    tot[tot == 0] = 1
    for k, (lab, c) in enumerate(parts):
        vals = np.array([split[n][k] for n in names]) / tot * 100
        ax.barh(names, vals, left=left, color=c, label=lab)
        left += vals
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("share of the backend's summed wall time [%]")
    ax.set_title("per backend, all its runs", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=3, frameon=False)
    ax = axes[1]
    # a bar per run at its own position (bars given as category labels would merge runs of equal labels)
    pos = np.arange(len(per_run))
    left = np.zeros(len(per_run))
    walls = np.array([p[5] for p in per_run])
    for k, (lab, c) in enumerate(parts):
        vals = np.array([p[2 + k] for p in per_run]) / np.where(walls > 0, walls, 1) * 100
        ax.barh(pos, vals, left=left, color=c, label=lab)
        left += vals
    ax.set_yticks(pos, [p[0] for p in per_run])
    for i, (w, p) in enumerate(zip(walls, per_run)):
        ax.text(101, i, f"{w:.3g} s" + (f", {p[6]}" if p[6] else ""), va="center", fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 118)
    ax.tick_params(axis="y", labelsize=7)
    ax.set_xlabel("share of the run's wall time [%] (its total at the right)")
    ax.set_title("per run (first repetition; a goal sweep summed over its goals)", fontsize=10)
    save(fig, path)


MIN_SCALING_SIZES = 3  # a slope from two sizes is a line through two points: no fit, no check


def scaling(points, path, min_sizes=MIN_SCALING_SIZES):
    """points: {solver: [(n, t, verified), ...]}; fits log t = k log n + b over every point of a solver with at least
    min_sizes distinct n and draws the fit; returns {solver: k}."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    slopes = {}
    for s, pts in points.items():
        pts = sorted(p for p in pts if p[1] > 0 and not math.isnan(p[1]))
        if not pts:
            continue
        n = np.array([p[0] for p in pts], dtype=float)
        t = np.array([p[1] for p in pts], dtype=float)
        ok = np.array([p[2] for p in pts], dtype=bool)
        ax.loglog(n[ok], t[ok], "o", color=color(s), label=f"{s}: verified")
        if (~ok).any():
            ax.loglog(n[~ok], t[~ok], "o", mfc="none", color=color(s), label=f"{s}: finished, not verified")
        if len(set(n)) >= min_sizes:
            k, b = np.polyfit(np.log(n), np.log(t), 1)
            slopes[s] = k
            nn = np.geomspace(n.min(), n.max(), 20)
            ax.loglog(nn, np.exp(b) * nn ** k, "-", color=color(s), label=f"{s}: fit, slope {k:.2f}")
        elif len(n) > 1:
            ax.loglog(n, t, ":", color=color(s), lw=0.8, label=f"{s}: {len(set(n))} sizes, no fit")
    ax.set_xlabel("number of variables n")
    ax.set_ylabel("median CPU time [s]")
    ax.set_title(f"CPU time against NLP size (fit: at least {min_sizes} sizes)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    save(fig, path)
    return slopes


def across_goals(points, path, title):
    """points: {solver: [(goal, cpu_s, iterations, verified), ...]}: CPU time (log scale) and iterations against
    the goal, a line per solver; hollow markers for a goal where the solver's runs were not verified."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for s, pts in points.items():
        pts = sorted(pts)
        g = np.array([p[0] for p in pts], dtype=float)
        ok = np.array([p[3] for p in pts], dtype=bool)
        for ax, col in ((axes[0], 1), (axes[1], 2)):
            v = np.array([p[col] for p in pts], dtype=float)
            ax.plot(g, v, "-", color=color(s), lw=1, alpha=0.6)
            ax.plot(g[ok], v[ok], "o", color=color(s), ms=4, label=s)
            if (~ok).any():
                ax.plot(g[~ok], v[~ok], "o", mfc="none", color=color(s), ms=6, label=f"{s}: not nlp_solved")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("median CPU time [s] (log scale)")
    axes[1].set_ylabel("median iterations")
    for ax in axes:
        ax.set_xlabel("goal x_goal [m]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    save(fig, path)


COMPONENT_STYLES = ["-", "--", ":"]


def motion(robot, runs, bounds, path, title):
    """Joint positions, velocities, torques, the ZMP with the support and the balance margins (paper Figs. 4, 6, 8,
    12). runs: [(traj, release_index, label)]; one run: a colour per component; several (Fig. 8's A1 vs A2): a
    colour per run, a line style per component. One unit per axis; every line, bound and release in a legend."""
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.6))
    several = len(runs) > 1
    run_colors = ["tab:blue", "tab:green", "tab:red", "tab:purple"]

    def style(k_run, k_comp):
        if several:
            return dict(color=run_colors[k_run % len(run_colors)], ls=COMPONENT_STYLES[k_comp % 3])
        return dict(color=f"C{k_comp}", ls="-")

    def hold(u):  # zero-order hold: each input holds over its interval, drawn up to t_N
        return np.append(u[:-1], u[-2])

    # (axis, title with unit, [(column, symbol)], bound source ("x"/"u", index per column) or None, step?)
    panels = [
        (axes[0, 0], "base position [m]", [("x_b", r"$x_b$")], ("x", [0]), False),
        (axes[0, 1], "joint positions [rad]", [("q1", r"$q_1$"), ("q2", r"$q_2$")], ("x", [1, 2]), False),
        (axes[0, 2], "base velocity [m/s]", [("x_b_dot", r"$\dot x_b$")], ("x", [3]), False),
        (axes[0, 3], "joint velocities [rad/s]", [("q1_dot", r"$\dot q_1$"), ("q2_dot", r"$\dot q_2$")], ("x", [4, 5]),
         False),
        (axes[1, 0], "wheel torque [N m]", [("u_w", r"$u_w$")], ("u", [0]), True),
        (axes[1, 1], "joint torques [N m]", [("u1", r"$u_1$"), ("u2", r"$u_2$")], ("u", [1, 2]), True),
    ]
    for ax, name, cols, bsrc, step in panels:
        for k_run, (traj, rel, lab) in enumerate(runs):
            t = traj["t"]
            for k_comp, (col, sym) in enumerate(cols):
                label = sym + (f" {lab}" if several and lab else "")
                if step:
                    ax.step(t, hold(traj[col]), where="post", label=label, lw=1.3, **style(k_run, k_comp))
                else:
                    ax.plot(t, traj[col], label=label, lw=1.3, **style(k_run, k_comp))
        far = []
        if bounds and bsrc:
            kind, idx = bsrc
            data = np.concatenate([traj[c] for traj, _, _ in runs for c, _ in cols])
            lo_d, hi_d = np.nanmin(data), np.nanmax(data)
            span = max(hi_d - lo_d, 1e-9)
            for k_comp, (i, (col, sym)) in enumerate(zip(idx, cols)):
                lo, hi = bounds[f"{kind}_min"][i], bounds[f"{kind}_max"][i]
                shown = []
                for v, rel in ((lo, "≥"), (hi, "≤")):
                    if v is None:
                        continue
                    # A bound far off the data (x_b >= 0 m beside x_b near 10 m) would flatten the curve: named
                    # in the title instead of drawn.
                    if v < lo_d - span or v > hi_d + span:
                        far.append(f"{sym} {rel} {v:g}")
                    else:
                        shown.append(v)
                for j, v in enumerate(shown):
                    ax.axhline(v, color="k" if several else f"C{k_comp}", ls=(0, (1, 2)), lw=0.9,
                               label=f"bounds of {sym}" if j == 0 else None)
        ax.set_title(name + (f" (bound off scale: {', '.join(far)})" if far else ""), fontsize=10 if not far else 8)
    ax = axes[1, 2]
    for k_run, (traj, rel, lab) in enumerate(runs):
        ax.plot(traj["t"][:-1], traj["zmp"][:-1], lw=1.3, label=r"$x_{zmp}$" + (f" {lab}" if several and lab else ""),
                color=run_colors[k_run % 4] if several else "tab:red")
    ax.axhspan(robot["p_r"], robot["p_f"], color="tab:green", alpha=0.12, label="support [p_r, p_f]")
    ax.axhline(robot["p_r"], color="tab:green", lw=0.8)
    ax.axhline(robot["p_f"], color="tab:green", lw=0.8)
    ax.set_title("ZMP relative to the wheel contact [m]", fontsize=10)
    ax = axes[1, 3]
    for k_run, (traj, rel, lab) in enumerate(runs):
        if "mu_r" not in traj:
            continue
        for k_comp, (col, sym) in enumerate((("mu_r", r"$\mu_r$"), ("mu_f", r"$\mu_f$"))):
            ax.plot(traj["t"][:-1], traj[col][:-1], lw=1.3, label=sym + (f" {lab}" if several and lab else ""),
                    **style(k_run, k_comp))
    ax.axhline(0, color="k", ls=(0, (1, 2)), lw=0.9, label="balance limit 0")
    ax.set_title("balance margins (eq. 10) [N m]", fontsize=10)
    for k_run, (traj, rel, lab) in enumerate(runs):
        t = traj["t"]
        t_rel = t[rel] if rel < len(t) else t[-1]
        for a in axes.flat:
            a.axvline(t_rel, color="k" if not several else run_colors[k_run % 4], ls="--", lw=0.8,
                      label=r"release $t_{rel}$" + (f" {lab}" if several and lab else ""))
    for a in axes.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
        a.set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    save(fig, path)


def snapshots(robot, traj, release_index, goal, path, title):
    """The robot at start, release and stop with the ball's flight (paper Figs. 3, 5, 7, 11)."""
    X = np.column_stack([traj[k] for k in ("x_b", "q1", "q2", "x_b_dot", "q1_dot", "q2_dot")])
    N = len(X) - 1
    k = min(release_index, N)
    fx, fz = rb.flight(robot, X[k])
    xmin = min(X[:, 0].min() + robot["p_r"] - 0.3, X[:, 0].min() - 0.5)
    xmax = max(fx.max(), goal if goal else 0) + 0.3
    ymax = max(2.2, fz.max() + 0.2)
    # Equal axes: the height follows the scene's aspect so that titles and labels keep their room.
    height = min(7.0, 13.0 / 3 * (ymax + 0.1) / (xmax - xmin) + 1.3)
    fig, axes = plt.subplots(1, 3, figsize=(13, height), sharey=True)
    frames = (("start", 0, range(0, 1)), ("release", k, range(0, k + 1, max(1, k // 6))),
              ("stop", N, range(k, N + 1, max(1, (N - k) // 6))))
    for ax, (name, i, ghosts) in zip(axes, frames):
        for j in ghosts:
            if j != i:
                rb.draw(ax, robot, *X[j, :3], color="0.6", alpha=0.35, ball=j < k, lw=1.5, zorder=2)
        rb.draw(ax, robot, *X[i, :3], color="tab:blue", ball=i < k or name == "release")
        if name != "start":
            ax.plot(fx, fz, color="tab:orange", ls="--", lw=1.2)
            ax.plot(fx[-1], 0, "x", color="tab:orange", ms=8)
        if goal:
            ax.plot(goal, 0, marker="v", color="tab:red", ms=9)
        # The ZMP on the ground (paper Figs. 3, 5, 7, 11: the cyan marker); none at the stop, which has no input.
        if name != "stop" and "zmp" in traj and np.isfinite(traj["zmp"][i]):
            ax.plot(X[i, 0] + traj["zmp"][i], 0, marker="^", color="cyan", mec="k", mew=0.6, ms=9, zorder=8)
        ax.axhline(0, color="k", lw=1)
        ax.set_aspect("equal")
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(-0.1, ymax)
        ax.set_title(f"{name}: t = {traj['t'][i]:.3f} s", fontsize=10)
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("z [m]")
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="tab:blue", lw=2.5, marker="o", ms=4, label="robot at the instant"),
               Line2D([], [], color="0.6", lw=1.5, alpha=0.6, label="intermediate knots"),
               Line2D([], [], color="tab:orange", ls="--", lw=1.2, label="ball flight"),
               Line2D([], [], color="tab:orange", ls="", marker="x", ms=8, label="landing"),
               Line2D([], [], color="tab:red", ls="", marker="v", ms=9, label="goal"),
               Line2D([], [], color="cyan", mec="k", ls="", marker="^", ms=9, label="ZMP (not at the stop: no input)")]
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def balance_comparison(robot, on, off, path, labels):
    """ZMP with and without the balance constraint (paper Fig. 9), told apart by colour, line style and marker;
    right: a zoom on the part outside the support (or on the closest approach to its edge when none is)."""
    p_r, p_f = robot["p_r"], robot["p_f"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.9), gridspec_kw={"width_ratios": [1.3, 1]})
    styles = ((on, labels[0], dict(color="tab:blue", ls="-", marker="o", ms=3)),
              (off, labels[1], dict(color="tab:orange", ls="--", marker="x", ms=4)))
    for ax in axes:
        for (traj, rel), lab, st in styles:
            ax.plot(traj["t"][:-1], traj["zmp"][:-1], lw=1.4, label=r"$x_{zmp}$ " + lab, **st)
            ax.axvline(traj["t"][min(rel, len(traj["t"]) - 1)], color=st["color"], ls=":", lw=0.9,
                       label=f"release, {lab}")
        ax.axhspan(p_r, p_f, color="tab:green", alpha=0.12, label="support [p_r, p_f]")
        ax.axhline(p_r, color="tab:green", lw=0.8)
        ax.axhline(p_f, color="tab:green", lw=0.8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$x_{zmp}$ [m]")
        ax.grid(True, alpha=0.3)
    # The zoom: where the twin's ZMP leaves [p_r, p_f], else where it comes closest to an edge.
    t, z = off[0]["t"][:-1], off[0]["zmp"][:-1]
    outside = np.where((z > p_f) | (z < p_r))[0]
    if outside.size:
        i0, i1 = outside.min(), outside.max()
        edge = p_f if np.nanmax(z[outside]) > p_f else p_r
        title = f"zoom: {outside.size} knots outside the support"
    else:
        dist = np.minimum(np.abs(z - p_f), np.abs(z - p_r))
        i0 = i1 = int(np.nanargmin(dist))
        edge = p_f if abs(z[i0] - p_f) < abs(z[i0] - p_r) else p_r
        title = "zoom: closest approach to the support's edge (none outside)"
    dt = (t[1] - t[0]) if len(t) > 1 else 0.01
    lo_t, hi_t = t[max(0, i0 - 3)] - 0.5 * dt, t[min(len(t) - 1, i1 + 3)] + 0.5 * dt
    window = (t >= lo_t) & (t <= hi_t)
    vals = np.concatenate([z[window], on[0]["zmp"][:-1][(on[0]["t"][:-1] >= lo_t) & (on[0]["t"][:-1] <= hi_t)], [edge]])
    span = max(np.nanmax(np.abs(vals - edge)), 1e-3)
    ax = axes[1]
    ax.set_xlim(lo_t, hi_t)
    ax.set_ylim(edge - 1.2 * span, edge + 1.2 * span)
    # Outside the support shaded red in the zoom.
    if edge == p_f:
        ax.axhspan(p_f, edge + 2 * span, color="tab:red", alpha=0.08, label="outside the support")
    else:
        ax.axhspan(edge - 2 * span, p_r, color="tab:red", alpha=0.08, label="outside the support")
    ax.set_title(title, fontsize=9)
    axes[0].set_title("whole motion", fontsize=9)
    handles, labs = axes[1].get_legend_handles_labels()
    fig.legend(handles, labs, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.14, 1, 1))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def max_range(rows, path, title, clock="cpu_s"):
    """Each goal's solve time, cold and warm, in `clock` (a column of the max-range CSV: cpu_s or wall_s)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    for mode, c in (("cold", "tab:blue"), ("warm", "tab:green")):
        pts = [(float(r["goal"]), float(r[clock]), r["success"] == "1") for r in rows if r["warm_start"] == mode]
        if not pts:
            continue
        g, t, ok = zip(*pts)
        ax.plot(g, t, "-", color=c, lw=1, label=mode)
        ax.scatter([x for x, o in zip(g, ok) if o], [y for y, o in zip(t, ok) if o], color=c, s=18)
        ax.scatter([x for x, o in zip(g, ok) if not o], [y for y, o in zip(t, ok) if not o], color=c, marker="x", s=30)
    ax.set_xlabel(r"goal $x_{goal}$ [m]")
    ax.set_ylabel("CPU time [s]" if clock == "cpu_s" else "wall time [s]")
    ax.set_title(title + "   (x: not solved)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)
