#!/usr/bin/env bash
# CPU time of paper-a2's solve by an old and a new build, pinned and interleaved, with the ratios of issue 13's
# "done when" (README "Micro benchmarks" and solve ratios):
#   scripts/solve_ratio.sh OLD_THROWBENCH NEW_THROWBENCH [REPS]     (REPS default 5)
# Each round runs, in an order shuffled per round, `throwbench solve --scenario paper-a2 --backend B
# --execute off --out DIR` of the old and of the new binary for B = sqp and ipopt (exact Hessian, the same
# derivatives in one binary), and the new binary's warm solve: `throwbench suite` with a one-run matrix
# (paper-a2, sqp, warm_start = "warm": the goal warm-started from the solution at goal - 0.1 m, primal and
# multipliers; the source solve is untimed). Every run is `nice -n 19 taskset -c $CPU` (CPU default 1). The CPU
# time is the solve's alone, summary.json's (runs.csv's) cpu_s; a run that is not nlp_solved is reported and
# left out of the medians. Environment:
#   CPU=1                 the CPU every run is pinned to
#   NEW_OPTIONS="..."     extra flags for the new binary's sqp runs, cold and warm, e.g.
#                         "--option sqp.qp_linear_solver=riccati" (default none: the new binary's defaults)
#   GOALS="12.5 13 13.5"  goals x_goal [m] to solve at instead of the scenario's own (13.0 m): every row at
#                         every goal, all shuffled together in each round; the ratios are then given per goal
#                         and as their geometric mean (one goal is one path of each solver: docs/decisions.md,
#                         "One goal is one draw")
#   KEEP=DIR              keep the runs' folders and the raw table (runs.tsv) in DIR (default: a temporary folder, removed)
# Flags the old binary may lack (--quiet, --force) are passed only where `solve --help` lists them.
set -euo pipefail
if [[ $# -lt 2 || $# -gt 3 ]]; then
  sed -n '2,4p' "$0" >&2
  exit 2
fi
OLD=$1 NEW=$2 REPS=${3:-5}
CPU=${CPU:-1}
NEW_OPTIONS=${NEW_OPTIONS:-}
for b in "$OLD" "$NEW"; do
  [[ -x $b ]] || { echo "solve_ratio.sh: $b: not an executable" >&2; exit 2; }
done
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "solve_ratio.sh: REPS: must be a positive integer (got '$REPS')" >&2; exit 2; }
read -r -a GOAL_LIST <<<"${GOALS:-own}"
[[ ${#GOAL_LIST[@]} -gt 0 ]] || GOAL_LIST=(own)
for g in "${GOAL_LIST[@]}"; do
  [[ $g == own || $g =~ ^[0-9]+(\.[0-9]+)?$ ]] ||
    { echo "solve_ratio.sh: GOALS: each goal must be a number of metres, e.g. 12.5 (got '$g')" >&2; exit 2; }
done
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

# The warm run's one-run matrix, per goal.
for g in "${GOAL_LIST[@]}"; do
  {
    echo 'name = "solve-ratio-warm"'
    echo 'description = "paper-a2 by the SQP, warm-started from the solution at goal - 0.1 m (scripts/solve_ratio.sh)"'
    echo 'scenarios = ["paper-a2"]'
    echo 'backends = ["sqp"]'
    echo 'integrators = ["rk4"]'
    echo 'tol = ["default"]'
    echo 'warm_start = ["warm"]'
    echo 'warm_goal_offset = -0.1'
    [[ $g == own ]] || echo "goals = [$g]"
    echo 'repeat = 1'
    echo 'execute = false'
  } >"$WORK/warm-$g.toml"
done

TSV=$WORK/runs.tsv
printf 'row\tgoal\trep\tcpu_s\titerations\tnlp_solved\texit\n' >"$TSV"

# One cold solve: row, goal, rep, binary, backend, flags...
solve() {
  local row=$1 goal=$2 rep=$3 bin=$4 backend=$5
  shift 5
  local dir=$WORK/$row-$goal-$rep rc=0 goal_flag=()
  [[ $goal == own ]] || goal_flag=(--goal "$goal")
  rm -rf "$dir"
  "${RUN[@]}" "$bin" solve --scenario paper-a2 "${goal_flag[@]}" --backend "$backend" --execute off --out "$dir" "$@" \
    >"$dir.log" 2>&1 || rc=$?
  /usr/bin/python3 - "$dir/summary.json" "$row" "$goal" "$rep" "$rc" >>"$TSV" <<'EOF'
import json, sys
path, row, goal, rep, rc = sys.argv[1:]
try:
    j = json.load(open(path))
    print(f"{row}\t{goal}\t{rep}\t{j['cpu_s']}\t{j['iterations']}\t{int(bool(j['nlp_solved']))}\t{rc}")
except (OSError, ValueError, KeyError) as e:
    print(f"{row}\t{goal}\t{rep}\tnan\tnan\t0\t{rc}")
    print(f"solve_ratio.sh: {row} {goal} {rep}: {path}: {e}", file=sys.stderr)
EOF
}

# The warm solve: the new binary's suite with the goal's one-run matrix.
warm() {
  local row=$1 goal=$2 rep=$3 dir=$WORK/$1-$2-$3 rc=0
  rm -rf "$dir"
  "${RUN[@]}" "$NEW" suite --matrix "$WORK/warm-$goal.toml" --out "$dir" --quiet "${NEW_OPTS[@]}" >"$dir.log" 2>&1 || rc=$?
  /usr/bin/python3 - "$dir/runs.csv" "$row" "$goal" "$rep" "$rc" >>"$TSV" <<'EOF'
import csv, sys
path, row, goal, rep, rc = sys.argv[1:]
try:
    rows = [r for r in csv.DictReader(open(path)) if r.get("warm_start") == "warm"]
    r = [x for x in rows if x.get("nlp") == "all"][-1:] or rows[-1:]  # the run's row (sums over its NLPs)
    r = r[0]
    solved = int(r["nlp_solved"].lower() in ("1", "true"))
    print(f"{row}\t{goal}\t{rep}\t{r['cpu_s']}\t{r['iterations']}\t{solved}\t{rc}")
except (OSError, ValueError, KeyError, IndexError) as e:
    print(f"{row}\t{goal}\t{rep}\tnan\tnan\t0\t{rc}")
    print(f"solve_ratio.sh: {row} {goal} {rep}: {path}: {e}", file=sys.stderr)
EOF
}

ROWS=(old_sqp new_sqp old_ipopt new_ipopt new_sqp_warm)
started=$SECONDS
for ((rep = 1; rep <= REPS; rep++)); do
  for job in $(for g in "${GOAL_LIST[@]}"; do for row in "${ROWS[@]}"; do echo "$row:$g"; done; done | shuf); do
    row=${job%%:*} goal=${job#*:}
    case $row in
      old_sqp) solve "$row" "$goal" "$rep" "$OLD" sqp "${OLD_FLAGS[@]}" ;;
      new_sqp) solve "$row" "$goal" "$rep" "$NEW" sqp "${NEW_FLAGS[@]}" "${NEW_OPTS[@]}" ;;
      old_ipopt) solve "$row" "$goal" "$rep" "$OLD" ipopt "${OLD_FLAGS[@]}" ;;
      new_ipopt) solve "$row" "$goal" "$rep" "$NEW" ipopt "${NEW_FLAGS[@]}" ;;
      new_sqp_warm) warm "$row" "$goal" "$rep" ;;
    esac
  done
  elapsed=$((SECONDS - started))
  echo "solve_ratio.sh: round $rep of $REPS done (${#GOAL_LIST[@]} goal(s), ${#ROWS[@]} rows each), elapsed ${elapsed} s, ETA $((elapsed * (REPS - rep) / rep)) s" >&2
done

/usr/bin/python3 - "$TSV" "$OLD" "$NEW" "$CPU" "$NEW_OPTIONS" <<'EOF'
import csv, math, statistics, sys
path, old, new, cpu, opts = sys.argv[1:]
runs = list(csv.DictReader(open(path), delimiter="\t"))
goals = list(dict.fromkeys(r["goal"] for r in runs))
ROWS = ["old_sqp", "new_sqp", "new_sqp_warm", "old_ipopt", "new_ipopt"]
RATIOS = [("old sqp cold / new sqp cold", "old_sqp", "new_sqp", ">= 8"),
          ("new ipopt / new sqp cold", "new_ipopt", "new_sqp", ">= 3"),
          ("old sqp cold / new sqp warm", "old_sqp", "new_sqp_warm", ">= 25"),
          ("old ipopt / new ipopt", "old_ipopt", "new_ipopt", "(the derivatives' share)")]
def name(g):
    return "paper-a2's own goal" if g == "own" else f"goal {g} m"
print(f"# paper-a2, pinned to CPU {cpu}, interleaved; old = {old}, new = {new}" + (f" (sqp: {opts})" if opts else ""))
print("# median CPU time of the solve (summary.json cpu_s) over the nlp_solved runs")
ratios = {}  # ratio name -> per-goal values
for g in goals:
    print(f"\n## {name(g)}\n")
    print("| row | runs nlp_solved | median CPU s | min | max | iterations |")
    print("|---|---|---|---|---|---|")
    med = {}
    for row in ROWS:
        rs = [r for r in runs if r["row"] == row and r["goal"] == g]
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
    for label, a, b, ask in RATIOS:
        v = med[a] / med[b] if a in med and b in med and med[b] > 0 else None
        if v is not None:
            ratios.setdefault(label, []).append(v)
        print(f"| {label} | {'n/a' if v is None else f'{v:.2f}'} | {ask} |")
if len(goals) > 1:
    print(f"\n## over the {len(goals)} goals: geometric mean of the ratios (goals where both rows were solved)\n")
    print("| ratio | geometric mean | min | max | goals | issue 13 asks |")
    print("|---|---|---|---|---|---|")
    for label, a, b, ask in RATIOS:
        vs = ratios.get(label, [])
        if vs:
            gm = math.exp(sum(math.log(v) for v in vs) / len(vs))
            print(f"| {label} | {gm:.2f} | {min(vs):.2f} | {max(vs):.2f} | {len(vs)}/{len(goals)} | {ask} |")
        else:
            print(f"| {label} | n/a | | | 0/{len(goals)} | {ask} |")
EOF
