#!/usr/bin/python3
"""The solve table of throwbench-micro's solve benchmarks (bench/micro/micro_solve.cpp).

    /usr/bin/python3 scripts/solve_table.py RESULTS.json

RESULTS.json: `throwbench-micro --benchmark_out=RESULTS.json --benchmark_out_format=json` of
BM_Solve_paper_a2/* and BM_SolveScaling_paper_a2/* (scripts/solve_table.sh runs it). Prints, per benchmark, the
median over its repetitions of the CPU time of the solve (Google Benchmark's process CPU time), of the NLP and
QP iterations and of the time split (evaluations, linear algebra, the rest, as fractions of the solve's wall
time; they hold where cpu/wall, the solve's CPU over its wall time, is near 1), and for the scaling benchmarks
the median CPU time per SQP iteration (and per QP iteration, every QP's) at each N with the least-squares slope
of log(time per iteration) against log(N) per row. Repetitions that failed (an error, or a solution the
verified rule does not accept) are counted apart and left out of the medians.
"""
import json
import math
import re
import statistics
import sys

TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def repetitions(doc):
    """{run_name: [iteration entries]} in the file's order, aggregates dropped."""
    runs = {}
    for b in doc.get("benchmarks", []):
        if b.get("run_type", "iteration") != "iteration":
            continue
        name = re.sub(r"/(iterations:\d+|process_time|real_time|manual_time)", "", b.get("run_name", b["name"]))
        runs.setdefault(name, []).append(b)
    return runs


def median(entries, key):
    values = [e[key] for e in entries if key in e]
    return statistics.median(values) if values else float("nan")


def cpu_ms(e):
    return e["cpu_time"] * TO_MS[e.get("time_unit", "ns")]


ROWS = ["sqp_riccati", "sqp_ldl", "ipopt", "ipopt_lm", "slsqp"]


def order(name):
    """The table's order: the solve benchmarks by row (the issue's), cold before warm, then the scaling by N."""
    parts = name.split("/")
    row = ROWS.index(parts[1]) if len(parts) > 1 and parts[1] in ROWS else len(ROWS)
    n = int(parts[2][2:]) if len(parts) > 2 and parts[2].startswith("N:") else 0
    return (parts[0] != "BM_Solve_paper_a2", parts[0], row, parts[2] if n == 0 and len(parts) > 2 else "", n)


def fmt(v, spec="g"):
    return "" if math.isnan(v) else format(v, spec)


def slope(points):
    """Least-squares slope of log y against log x."""
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(y) for _, y in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    try:
        with open(argv[1]) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        print(f"solve_table.py: {argv[1]}: {e}", file=sys.stderr)
        return 2
    ctx = doc.get("context", {})
    print(f"# {ctx.get('executable', '?')}, {ctx.get('date', '?')}, host {ctx.get('host_name', '?')}, "
          f"{ctx.get('num_cpus', '?')} CPUs; medians over the repetitions; CPU = process CPU time of the solve")
    print()
    print("| benchmark | reps | CPU ms | solve_cpu_s ms | NLP it | QP it (history) | QP it (all) | CPU ms / it | eval | "
          "linalg | rest | cpu/wall | faults | label |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    scaling = {}
    for name, entries in sorted(repetitions(doc).items(), key=lambda kv: order(kv[0])):
        good = [e for e in entries if not e.get("error_occurred") and e.get("verified", 1) == 1]
        bad = len(entries) - len(good)
        reps = f"{len(good)}" + (f" (+{bad} failed)" if bad else "")
        if not good:
            msg = next((e.get("error_message", "") for e in entries if e.get("error_occurred")), "not verified")
            print(f"| {name} | {reps} | | | | | | | | | | | | {msg} |")
            continue
        cpu = statistics.median([cpu_ms(e) for e in good])
        per_it = statistics.median([cpu_ms(e) / e["iterations"] for e in good if e.get("iterations", 0) > 0] or [math.nan])
        labels = sorted({e.get("label", "") for e in good})
        print(f"| {name} | {reps} | {cpu:.2f} | {1e3 * median(good, 'solve_cpu_s'):.2f} | "
              f"{median(good, 'iterations'):g} | {median(good, 'qp_iterations'):g} | {fmt(median(good, 'qp_iterations_all'))} | "
              f"{per_it:.3f} | "
              f"{median(good, 'eval_frac'):.2f} | {median(good, 'linalg_frac'):.2f} | {median(good, 'rest_frac'):.2f} | "
              f"{fmt(median(good, 'cpu_wall'), '.2f')} | {fmt(median(good, 'minor_faults'), '.0f')} | "
              f"{'; '.join(labels)} |")
        m = re.match(r"BM_SolveScaling_paper_a2/([^/]+)/N:(\d+)$", name)
        if m and math.isfinite(per_it):
            per_qp = statistics.median([cpu_ms(e) / e["qp_iterations_all"] for e in good
                                        if e.get("qp_iterations_all", 0) > 0] or [math.nan])
            scaling.setdefault(m.group(1), []).append((int(m.group(2)), per_it, per_qp))
    if scaling:
        print()
        print("| row | N: CPU ms per SQP iteration | slope in N | N: CPU ms per QP iteration | slope in N |")
        print("|---|---|---|---|---|")
        for row, points in scaling.items():
            points.sort()
            per_it = [(n, t) for n, t, _ in points]
            per_qp = [(n, q) for n, _, q in points if math.isfinite(q)]
            fit = lambda p: f"{slope(p):.2f}" if len(p) >= 2 else "needs 2 sizes"
            print(f"| {row} | {', '.join(f'{n}: {t:.3f}' for n, t in per_it)} | {fit(per_it)} | "
                  f"{', '.join(f'{n}: {q:.4f}' for n, q in per_qp)} | {fit(per_qp) if per_qp else ''} |")
        print("\nslope: least-squares fit of log(CPU time per iteration) against log(N), N = intervals")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
