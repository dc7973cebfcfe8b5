"""An animated GIF of a solved motion: the robot at the knots, the ball carried until the release and then in its
ballistic flight to the ground (spec section 5), the ZMP on the ground while an input acts. Kept small and cheap:
a few dozen frames at a low resolution (Debian's matplotlib, frames written by python3-pil)."""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import robot as rb  # noqa: E402

FRAMES = 20   # motion frames (knots sampled evenly), plus the flight's end held
FPS = 8
DPI = 65


def available():
    try:
        import PIL  # noqa: F401
        return True
    except ImportError:
        return False


def ball_path(robot, x_rel):
    """Ballistic flight from the release state: (t_f, function t -> (x, z)) (eqs. 1-2)."""
    g = robot.get("g", 9.81)
    _, _, p0 = rb.kinematics(robot, *x_rel[:3])
    v0 = rb.ee_velocity(robot, x_rel)
    disc = (v0[1] / g) ** 2 + 2 * p0[1] / g
    t_f = v0[1] / g + math.sqrt(disc) if p0[1] > 0 and disc >= 0 else 0.0
    return t_f, lambda t: (p0[0] + v0[0] * t, p0[1] + v0[1] * t - 0.5 * g * t * t)


def motion_gif(robot, traj, release_index, goal, path, title):
    """Writes the GIF; returns the number of frames."""
    X = np.column_stack([traj[k] for k in ("x_b", "q1", "q2", "x_b_dot", "q1_dot", "q2_dot")])
    t = traj["t"]
    N = len(X) - 1
    k_rel = min(release_index, N)
    t_f, flight = ball_path(robot, X[k_rel])
    t_rel = t[k_rel]
    # Frame times: the motion's span and the ball's flight, whichever ends later, sampled evenly.
    t_end = max(t[-1], t_rel + t_f)
    times = np.linspace(0, t_end, FRAMES)
    fx, fz = rb.flight(robot, X[k_rel])
    xmin = min(X[:, 0].min() + robot["p_r"] - 0.3, X[:, 0].min() - 0.5)
    xmax = max(fx.max(), goal if goal else 0) + 0.3
    ymax = max(2.2, fz.max() + 0.2)
    fig, ax = plt.subplots(figsize=(6.4, 2.2 + 4.0 * (ymax + 0.1) / (xmax - xmin)))

    # The static scene once; each frame removes the previous frame's artists and adds its own (ax.clear() and
    # a fresh axis per frame cost most of the time).
    ax.axhline(0, color="k", lw=1)
    if goal:
        ax.plot(goal, 0, marker="v", color="tab:red", ms=8)
    ax.set_aspect("equal")
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(-0.1, ymax)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("z [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    drawn = []

    def draw(j):
        for artist in drawn:
            artist.remove()
        before = set(ax.lines) | set(ax.patches)
        tj = times[j]
        i = max(min(int(np.searchsorted(t, tj, side="right")) - 1, N), 0)
        held = tj < t_rel
        rb.draw(ax, robot, *X[i, :3], color="tab:blue", ball=held)
        if not held:
            bx, bz = flight(min(tj - t_rel, t_f))
            ax.plot(fx, fz, color="tab:orange", ls="--", lw=0.8)
            ax.add_patch(plt.Circle((bx, max(bz, 0.05)), 0.05, facecolor="tab:orange", edgecolor="k", lw=0.6, zorder=6))
        if i < N and "zmp" in traj and np.isfinite(traj["zmp"][i]):
            ax.plot(X[i, 0] + traj["zmp"][i], 0, marker="^", color="cyan", mec="k", ms=7, zorder=8)
        drawn[:] = [a for a in list(ax.lines) + list(ax.patches) if a not in before]
        phase = "throwing" if tj < t_rel else ("stopping" if tj <= t[-1] else "ball in flight")
        ax.set_title(f"{title}  t = {tj:.2f} s ({phase}); cyan: ZMP, red: goal", fontsize=8)

    # One canvas draw per frame, handed to PIL as it is (matplotlib's writers draw each frame twice).
    from PIL import Image
    fig.set_dpi(DPI)
    frames = []
    for j in range(len(times)):
        draw(j)
        fig.canvas.draw()
        frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).quantize(
            colors=32, method=Image.Quantize.FASTOCTREE))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / FPS), loop=0)
    plt.close(fig)
    return len(times)
