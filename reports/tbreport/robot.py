"""Drawing the planar mobile manipulator (spec section 2) and the ball's flight (spec section 5)."""
import math

import numpy as np
from matplotlib.patches import Circle, Rectangle


def kinematics(robot, x_b, q1, q2):
    """Shoulder, elbow and end-effector positions on the ground (z_b = theta_y = 0)."""
    ps = np.array([x_b + robot["a3"] * math.cos(robot["psi"]), robot["a3"] * math.sin(robot["psi"])])
    p2 = ps + robot["h1"] * np.array([math.cos(q1), math.sin(q1)])
    pe = p2 + robot["h2"] * np.array([math.cos(q1 + q2), math.sin(q1 + q2)])
    return ps, p2, pe


def ee_velocity(robot, x):
    """End-effector velocity J(q_r) qd_r (spec section 5)."""
    x_b, q1, q2, xd, q1d, q2d = x
    h1, h2 = robot["h1"], robot["h2"]
    vx = xd - h1 * math.sin(q1) * q1d - h2 * math.sin(q1 + q2) * (q1d + q2d)
    vz = h1 * math.cos(q1) * q1d + h2 * math.cos(q1 + q2) * (q1d + q2d)
    return np.array([vx, vz])


def flight(robot, x, samples=40):
    """Ballistic flight of a ball released at state x, to z = 0 (eqs. 1-2): arrays x(t), z(t)."""
    g = robot.get("g", 9.81)
    _, _, p0 = kinematics(robot, *x[:3])
    v0 = ee_velocity(robot, x)
    a = v0[1] / g
    disc = a * a + 2 * p0[1] / g
    if p0[1] <= 0 or disc < 0:
        return np.array([p0[0]]), np.array([p0[1]])
    t_f = a + math.sqrt(disc)
    t = np.linspace(0, t_f, samples)
    return p0[0] + v0[0] * t, p0[1] + v0[1] * t - 0.5 * g * t * t


def draw(ax, robot, x_b, q1, q2, color="C0", alpha=1.0, ball=True, lw=2.5, zorder=3):
    """Base (chassis, driving wheel, casters), mast to the shoulder, two links, optional ball."""
    r_w, d_b = robot["r_w"], robot["d_b"]
    top = max(0.45, 2 * robot.get("c_bz", 0.35) - r_w)
    ax.add_patch(Rectangle((x_b - d_b / 2, 0.6 * r_w), d_b, top - 0.6 * r_w, facecolor=color, alpha=0.25 * alpha,
                           edgecolor=color, lw=1, zorder=zorder))
    ax.add_patch(Circle((x_b, r_w), r_w, facecolor="white", edgecolor=color, lw=1.2, alpha=alpha, zorder=zorder + 1))
    for px in (robot["p_r"], robot["p_f"]):
        ax.add_patch(Circle((x_b + px, 0.03), 0.03, facecolor=color, alpha=0.6 * alpha, lw=0, zorder=zorder))
    ps, p2, pe = kinematics(robot, x_b, q1, q2)
    ax.plot([x_b, ps[0]], [top, ps[1]], color=color, lw=lw * 0.8, alpha=alpha, solid_capstyle="round", zorder=zorder)
    ax.plot([ps[0], p2[0], pe[0]], [ps[1], p2[1], pe[1]], color=color, lw=lw, alpha=alpha, marker="o", ms=4,
            solid_capstyle="round", zorder=zorder + 1)
    if ball:
        ax.add_patch(Circle(pe, 0.05, facecolor="tab:orange", edgecolor="k", lw=0.6, alpha=alpha, zorder=zorder + 2))
    return pe
