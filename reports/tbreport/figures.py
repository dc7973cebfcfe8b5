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


def performance_profile(taus, rho, path, title):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for s, r in rho.items():
        ax.step(taus, r, where="post", label=s, color=color(s), lw=2)
    ax.set_xscale("log", base=2)
    ax.set_xlim(1, taus[-1])
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel(r"$\tau$ (time / best time on the problem, log scale)")
    ax.set_ylabel(r"fraction of problems solved within $\tau$")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right")
    save(fig, path)


def normalised_sgm(values, path, shift):
    fig, ax = plt.subplots(figsize=(5.0, 2.8))
    names = list(values)
    ax.barh(names, [values[n] for n in names], color=[color(n) for n in names])
    for i, n in enumerate(names):
        ax.text(values[n], i, f" {values[n]:.2f}", va="center", fontsize=9)
    ax.axvline(1, color="k", lw=0.8)
    ax.set_xlabel(f"shifted geometric mean of time / best (shift {shift:g} s)")
    ax.invert_yaxis()
    ax.set_xlim(0, max(values.values()) * 1.25)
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


def time_split(split, path):
    """split: {solver: (eval, linalg, rest)} seconds."""
    fig, ax = plt.subplots(figsize=(6.4, 1.4 + 0.45 * len(split)))
    names = list(split)
    left = np.zeros(len(names))
    for k, (lab, c) in enumerate((("evaluations (f, c, J, H)", "tab:orange"), ("linear algebra", "tab:purple"),
                                  ("rest of the solver", "tab:gray"))):
        vals = np.array([split[n][k] for n in names])
        ax.barh(names, vals, left=left, color=c, label=lab)
        left += vals
    ax.invert_yaxis()
    ax.set_xlabel("median wall time per run [s]")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.35 - 0.1 / len(split)), ncol=3, frameon=False)
    save(fig, path)


def scaling(points, path):
    """points: {solver: [(n, t, verified), ...]}; fits log t = k log n + b over every point; returns {solver: k}."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    slopes = {}
    for s, pts in points.items():
        pts = sorted(p for p in pts if p[1] > 0 and not math.isnan(p[1]))
        if not pts:
            continue
        n = np.array([p[0] for p in pts], dtype=float)
        t = np.array([p[1] for p in pts], dtype=float)
        ok = np.array([p[2] for p in pts], dtype=bool)
        ax.loglog(n[ok], t[ok], "o", color=color(s))
        ax.loglog(n[~ok], t[~ok], "o", mfc="none", color=color(s))
        if len(set(n)) >= 2:
            k, b = np.polyfit(np.log(n), np.log(t), 1)
            slopes[s] = k
            nn = np.geomspace(n.min(), n.max(), 20)
            ax.loglog(nn, np.exp(b) * nn ** k, "-", color=color(s), label=f"{s}: slope {k:.2f}")
        else:
            ax.plot([], [], "o", color=color(s), label=s)
    ax.set_xlabel("number of variables n")
    ax.set_ylabel("median wall time [s]")
    ax.set_title("filled: verified, hollow: finished but not verified", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)
    return slopes


def _release_line(axes, t_rel):
    for ax in axes:
        ax.axvline(t_rel, color="k", ls="--", lw=0.8)


def motion(robot, traj, release_index, bounds, path, title):
    """Joint positions, velocities, torques and ZMP with the support limits (paper Figs. 4, 6, 8, 12)."""
    t = traj["t"]
    t_rel = t[release_index] if release_index < len(t) else t[-1]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    ax = axes[0, 0]
    ax.plot(t, traj["x_b"], color="tab:blue", label=r"$x_b$ [m]")
    ax.set_title("base position", fontsize=10)
    ax = axes[0, 1]
    ax.plot(t, traj["q1"], label=r"$q_1$")
    ax.plot(t, traj["q2"], label=r"$q_2$")
    if bounds:
        for k, c in ((1, "C0"), (2, "C1")):
            for side in ("x_min", "x_max"):
                v = bounds[side][k]
                if v is not None:
                    ax.axhline(v, color=c, ls=":", lw=0.8)
    ax.set_title("joint positions [rad]", fontsize=10)
    ax = axes[0, 2]
    ax.plot(t, traj["x_b_dot"], label=r"$\dot x_b$ [m/s]")
    ax.plot(t, traj["q1_dot"], label=r"$\dot q_1$ [rad/s]")
    ax.plot(t, traj["q2_dot"], label=r"$\dot q_2$ [rad/s]")
    ax.set_title("velocities", fontsize=10)
    # Zero-order hold: each input holds over its interval, drawn up to t_N.
    tu = t

    def hold(u):
        return np.append(u[:-1], u[-2])

    ax = axes[1, 0]
    ax.step(tu, hold(traj["u_w"]), where="post", label=r"$u_w$")
    if bounds:
        for side in ("u_min", "u_max"):
            ax.axhline(bounds[side][0], color="C0", ls=":", lw=0.8)
    ax.set_title("wheel torque [N m]", fontsize=10)
    ax = axes[1, 1]
    ax.step(tu, hold(traj["u1"]), where="post", label=r"$u_1$")
    ax.step(tu, hold(traj["u2"]), where="post", label=r"$u_2$")
    if bounds:
        for side in ("u_min", "u_max"):
            ax.axhline(bounds[side][1], color="k", ls=":", lw=0.8)
    ax.set_title("joint torques [N m]", fontsize=10)
    ax = axes[1, 2]
    ax.plot(t[:-1], traj["zmp"][:-1], color="tab:red", label=r"$x_{zmp}$")
    ax.axhspan(robot["p_r"], robot["p_f"], color="tab:green", alpha=0.12, label="support")
    ax.axhline(robot["p_r"], color="tab:green", lw=0.8)
    ax.axhline(robot["p_f"], color="tab:green", lw=0.8)
    ax.set_title("ZMP relative to the wheel contact [m]", fontsize=10)
    for a in axes.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
        a.set_xlabel("t [s]")
    _release_line(axes.flat, t_rel)
    fig.suptitle(title + "   (dashed: release)", fontsize=10)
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
        ax.axhline(0, color="k", lw=1)
        ax.set_aspect("equal")
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(-0.1, ymax)
        ax.set_title(f"{name}: t = {traj['t'][i]:.3f} s", fontsize=10)
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("z [m]")
    fig.suptitle(title + "   (gray: intermediate knots; orange: ball flight; red: goal)", fontsize=10)
    save(fig, path)


def balance_comparison(robot, on, off, path, labels):
    """ZMP with and without the balance constraint (paper Fig. 9)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    for (traj, rel), lab, c in ((on, labels[0], "tab:blue"), (off, labels[1], "tab:red")):
        ax.plot(traj["t"][:-1], traj["zmp"][:-1], color=c, label=lab)
        ax.axvline(traj["t"][min(rel, len(traj["t"]) - 1)], color=c, ls="--", lw=0.7)
    ax.axhspan(robot["p_r"], robot["p_f"], color="tab:green", alpha=0.12, label="support polygon")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$x_{zmp}$ [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)


def max_range(rows, path, title):
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    for mode, c in (("cold", "tab:blue"), ("warm", "tab:green")):
        pts = [(float(r["goal"]), float(r["wall_s"]), r["success"] == "1") for r in rows if r["warm_start"] == mode]
        if not pts:
            continue
        g, t, ok = zip(*pts)
        ax.plot(g, t, "-", color=c, lw=1, label=mode)
        ax.scatter([x for x, o in zip(g, ok) if o], [y for y, o in zip(t, ok) if o], color=c, s=18)
        ax.scatter([x for x, o in zip(g, ok) if not o], [y for y, o in zip(t, ok) if not o], color=c, marker="x", s=30)
    ax.set_xlabel(r"goal $x_{goal}$ [m]")
    ax.set_ylabel("wall time [s]")
    ax.set_title(title + "   (x: not solved)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)
