#!/usr/bin/env bash
# CPU time of paper-a2's solve by an old and a new build, pinned and interleaved, with the ratios of issue 13's
# "done when" (README "Micro benchmarks" and solve ratios):
#   scripts/solve_ratio.sh OLD_THROWBENCH NEW_THROWBENCH [REPS]     (REPS default 5)
# Each round runs, in an order shuffled per round, `throwbench solve --scenario paper-a2 --backend B
# --execute off --out DIR` of the old and of the new binary for B = sqp and ipopt (exact Hessian, the same
# derivatives in one binary), and the new binary's warm solve: `throwbench suite` with a one-run matrix
# (paper-a2, sqp, warm_start = "warm": goal 13.0 m warm-started from the solution at 12.9 m, primal and
# multipliers; the source solve is untimed). Every run is `nice -n 19 taskset -c $CPU` (CPU default 1). The CPU
# time is the solve's alone, summary.json's (runs.csv's) cpu_s; a run that is not nlp_solved is reported and
# left out of the medians. Environment:
#   CPU=1                 the CPU every run is pinned to
#   NEW_OPTIONS="..."     extra flags for the new binary's sqp runs, cold and warm, e.g.
#                         "--option sqp.qp_linear_solver=riccati" (default none: the new binary's defaults)
#   KEEP=DIR              keep the runs' folders and the raw table (runs.tsv) in DIR (default: a temporary folder, removed)
# Flags the old binary may lack (--quiet, --force) are passed only where `solve --help` lists them.
set -euo pipefail
if [[ $# -lt 2 || $# -gt 3 ]]; then
  sed -n '2,3p' "$0" >&2
  exit 2
fi
OLD=$1 NEW=$2 REPS=${3:-5}
CPU=${CPU:-1}
NEW_OPTIONS=${NEW_OPTIONS:-}
for b in "$OLD" "$NEW"; do
  [[ -x $b ]] || { echo "solve_ratio.sh: $b: not an executable" >&2; exit 2; }
done
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "solve_ratio.sh: REPS: must be a positive integer (got '$REPS')" >&2; exit 2; }
if [[ -n ${KEEP:-} ]]; then
  WORK=$KEEP
  mkdir -p "$WORK"
else
  WORK=$(mktemp -d "${TMPDIR:-/tmp}/solve_ratio.XXXXXX")
  trap 'rm -rf "$WORK"' EXIT
fi
RUN=(nice -n 19 taskset -c "$CPU")

# The flags of `solve` that a binary has, from its --help.
flags_of() {
  local help extra=()
  help=$("$1" solve --help 2>&1 || true)
  grep -q -- '--quiet' <<<"$help" && extra+=(--quiet)
  grep -q -- '--force' <<<"$help" && extra+=(--force)
  echo "${extra[@]}"
}
read -r -a OLD_FLAGS <<<"$(flags_of "$OLD")"
read -r -a NEW_FLAGS <<<"$(flags_of "$NEW")"
read -r -a NEW_OPTS <<<"$NEW_OPTIONS"

cat >"$WORK/warm.toml" <<'EOF'
name = "solve-ratio-warm"
description = "paper-a2 by the SQP, goal 13.0 m warm-started from the solution at 12.9 m (scripts/solve_ratio.sh)"
scenarios = ["paper-a2"]
backends = ["sqp"]
integrators = ["rk4"]
tol = ["default"]
warm_start = ["warm"]
warm_goal_offset = -0.1
repeat = 1
execute = false
EOF

TSV=$WORK/runs.tsv
printf 'row\trep\tcpu_s\titerations\tnlp_solved\texit\n' >"$TSV"

# One cold solve: row, rep, binary, backend, flags...
solve() {
  local row=$1 rep=$2 bin=$3 backend=$4
  shift 4
  local dir=$WORK/$row-$rep rc=0
  rm -rf "$dir"
  "${RUN[@]}" "$bin" solve --scenario paper-a2 --backend "$backend" --execute off --out "$dir" "$@" \
    >"$dir.log" 2>&1 || rc=$?
  /usr/bin/python3 - "$dir/summary.json" "$row" "$rep" "$rc" >>"$TSV" <<'EOF'
import json, sys
path, row, rep, rc = sys.argv[1:]
try:
    j = json.load(open(path))
    print(f"{row}\t{rep}\t{j['cpu_s']}\t{j['iterations']}\t{int(bool(j['nlp_solved']))}\t{rc}")
except (OSError, ValueError, KeyError) as e:
    print(f"{row}\t{rep}\tnan\tnan\t0\t{rc}")
    print(f"solve_ratio.sh: {row} {rep}: {path}: {e}", file=sys.stderr)
EOF
}

# The warm solve: the new binary's suite with the one-run matrix.
warm() {
  local row=$1 rep=$2 dir=$WORK/$1-$2 rc=0
  rm -rf "$dir"
  "${RUN[@]}" "$NEW" suite --matrix "$WORK/warm.toml" --out "$dir" --quiet "${NEW_OPTS[@]}" >"$dir.log" 2>&1 || rc=$?
  /usr/bin/python3 - "$dir/runs.csv" "$row" "$rep" "$rc" >>"$TSV" <<'EOF'
import csv, sys
path, row, rep, rc = sys.argv[1:]
try:
    rows = [r for r in csv.DictReader(open(path)) if r.get("warm_start") == "warm"]
    r = [x for x in rows if x.get("nlp") == "all"][-1:] or rows[-1:]  # the run's row (sums over its NLPs)
    r = r[0]
    solved = int(r["nlp_solved"].lower() in ("1", "true"))
    print(f"{row}\t{rep}\t{r['cpu_s']}\t{r['iterations']}\t{solved}\t{rc}")
except (OSError, ValueError, KeyError, IndexError) as e:
    print(f"{row}\t{rep}\tnan\tnan\t0\t{rc}")
    print(f"solve_ratio.sh: {row} {rep}: {path}: {e}", file=sys.stderr)
EOF
}

ROWS=(old_sqp new_sqp old_ipopt new_ipopt new_sqp_warm)
for ((rep = 1; rep <= REPS; rep++)); do
  for row in $(printf '%s\n' "${ROWS[@]}" | shuf); do
    case $row in
      old_sqp) solve "$row" "$rep" "$OLD" sqp "${OLD_FLAGS[@]}" ;;
      new_sqp) solve "$row" "$rep" "$NEW" sqp "${NEW_FLAGS[@]}" "${NEW_OPTS[@]}" ;;
      old_ipopt) solve "$row" "$rep" "$OLD" ipopt "${OLD_FLAGS[@]}" ;;
      new_ipopt) solve "$row" "$rep" "$NEW" ipopt "${NEW_FLAGS[@]}" ;;
      new_sqp_warm) warm "$row" "$rep" ;;
    esac
  done
  echo "solve_ratio.sh: round $rep of $REPS done" >&2
done

/usr/bin/python3 - "$TSV" "$OLD" "$NEW" "$CPU" "$NEW_OPTIONS" <<'EOF'
import csv, math, statistics, sys
path, old, new, cpu, opts = sys.argv[1:]
runs = list(csv.DictReader(open(path), delimiter="\t"))
print(f"# paper-a2, pinned to CPU {cpu}, interleaved; old = {old}, new = {new}" + (f" (sqp: {opts})" if opts else ""))
print("# median CPU time of the solve (summary.json cpu_s) over the nlp_solved runs\n")
print("| row | runs solved | median CPU s | min | max | iterations |")
print("|---|---|---|---|---|---|")
med = {}
for row in ["old_sqp", "new_sqp", "new_sqp_warm", "old_ipopt", "new_ipopt"]:
    rs = [r for r in runs if r["row"] == row]
    ok = [r for r in rs if r["nlp_solved"] == "1" and math.isfinite(float(r["cpu_s"]))]
    cpu_s = [float(r["cpu_s"]) for r in ok]
    its = sorted({r["iterations"] for r in ok})
    if cpu_s:
        med[row] = statistics.median(cpu_s)
        print(f"| {row} | {len(ok)}/{len(rs)} | {med[row]:.4f} | {min(cpu_s):.4f} | {max(cpu_s):.4f} | {', '.join(its)} |")
    else:
        print(f"| {row} | 0/{len(rs)} | | | | |")
print("\n| ratio | value | issue 13 asks |")
print("|---|---|---|")
for name, a, b, goal in [("old sqp cold / new sqp cold", "old_sqp", "new_sqp", ">= 8"),
                         ("new ipopt / new sqp cold", "new_ipopt", "new_sqp", ">= 3"),
                         ("old sqp cold / new sqp warm", "old_sqp", "new_sqp_warm", ">= 25"),
                         ("old ipopt / new ipopt", "old_ipopt", "new_ipopt", "(the derivatives' share)")]:
    v = f"{med[a] / med[b]:.2f}" if a in med and b in med and med[b] > 0 else "n/a"
    print(f"| {name} | {v} | {goal} |")
EOF
