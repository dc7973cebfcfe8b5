#!/usr/bin/python3
"""Plots one execution of `throwbench execute`: planned vs executed base x, arm angles, ball path and the
support normal forces against the model's lambda_z.

usage: reports/plot_execution.py RUN_DIR [--open-loop] [--out FILE.png]
Reads RUN_DIR/execution.csv (or execution-open-loop.csv) and writes RUN_DIR/execution.png by default.
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--open-loop", action="store_true", help="plot execution-open-loop.csv")
    ap.add_argument("--out", help="output image (default RUN_DIR/execution[-open-loop].png)")
    a = ap.parse_args()
    stem = "execution-open-loop" if a.open_loop else "execution"
    path = os.path.join(a.run_dir, stem + ".csv")
    try:
        d = read(path)
        with open(os.path.join(a.run_dir, stem + ".json")) as f:
            summary = json.load(f)
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_execution: {e}", file=sys.stderr)
        return 2
    t = d["t"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    ax[0][0].plot(t, d["x_b_plan"], "k--", label="x_b planned")
    ax[0][0].plot(t, d["x_b"], "C0", label="x_b executed")
    ax[0][0].set_ylabel("base x [m]")
    ax[0][1].plot(t, d["q1_plan"], "k--", label="q1 planned")
    ax[0][1].plot(t, d["q1"], "C1", label="q1 executed")
    ax[0][1].plot(t, d["q2_plan"], "k:", label="q2 planned")
    ax[0][1].plot(t, d["q2"], "C2", label="q2 executed")
    ax[0][1].set_ylabel("arm angles [rad]")
    def above(xs, zs):  # the flight down to the ground only
        keep = [(x, z) for x, z in zip(xs, zs) if z >= 0]
        return [x for x, _ in keep], [z for _, z in keep]

    ax[1][0].plot(*above(d["ball_x_plan"], d["ball_z_plan"]), "k--", label="planned")
    ax[1][0].plot(*above(d["ball_x"], d["ball_z"]), "C3", label="executed")
    ax[1][0].axhline(0, color="0.6", lw=0.8, label="ground z = 0")
    ax[1][0].set_xlabel("ball x [m]")
    ax[1][0].set_ylabel("ball z [m]")
    ax[1][1].plot(t, d["f_wheel"], label="wheel")
    ax[1][1].plot(t, d["f_rear"], label="rear caster")
    ax[1][1].plot(t, d["f_front"], label="front caster")
    tot = [a + b + c for a, b, c in zip(d["f_wheel"], d["f_rear"], d["f_front"])]
    ax[1][1].plot(t, tot, "k", lw=0.8, label="sum")
    ax[1][1].plot(t, d["lambda_z"], "k--", lw=0.8, label="model lambda_z")
    ax[1][1].set_ylabel("normal force [N]")
    for a_ in (ax[0][0], ax[0][1], ax[1][1]):
        a_.set_xlabel("t [s]")
    for a_ in ax.flat:
        a_.legend(fontsize=7)
        a_.grid(alpha=0.3)
    loop = "closed loop" if summary.get("tracking") else "open loop"
    err = summary.get("landing_error_m")
    verdict = "executable" if summary.get("executable") else "not executable"
    fig.suptitle(f"{os.path.basename(os.path.normpath(a.run_dir))}: {loop}, {verdict}, landing error "
                 f"{err if err is None else f'{err:.3g} m'}, end speed {summary.get('end_speed', float('nan')):.3g}")
    fig.tight_layout()
    out = a.out or os.path.join(a.run_dir, stem + ".png")
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
