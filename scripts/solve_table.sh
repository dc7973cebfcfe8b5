#!/usr/bin/env bash
# Issue 13's solve table from throwbench-micro's solve benchmarks (bench/micro/micro_solve.cpp), pinned and
# interleaved (README "Micro benchmarks"):
#   scripts/solve_table.sh [MICRO] [REPS]     (default build/release/bin/throwbench-micro, 5 repetitions)
# Runs BM_Solve_paper_a2/{sqp_riccati,sqp_ldl,ipopt,ipopt_lm}/{cold,warm} and BM_SolveScaling_paper_a2/* with
# `nice -n 19 taskset -c $CPU` (CPU default 1), --benchmark_repetitions=REPS and
# --benchmark_enable_random_interleaving=true (every repetition of every benchmark in a random order), and
# prints scripts/solve_table.py's table: median CPU time of the solve, NLP and QP iterations, time split, and
# the slope of the SQP's time per iteration in N. Environment: CPU, FILTER (a --benchmark_filter regex
# instead of the one above), OUT (the JSON file to keep; default a temporary one).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
MICRO=${1:-$here/../build/release/bin/throwbench-micro}
REPS=${2:-5}
CPU=${CPU:-1}
FILTER=${FILTER:-'^BM_Solve_paper_a2/(sqp_riccati|sqp_ldl|ipopt|ipopt_lm)/|^BM_SolveScaling_paper_a2/'}
[[ -x $MICRO ]] || { echo "solve_table.sh: $MICRO: not an executable (build throwbench-micro)" >&2; exit 2; }
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "solve_table.sh: REPS: must be a positive integer (got '$REPS')" >&2; exit 2; }
if [[ -n ${OUT:-} ]]; then
  json=$OUT
else
  json=$(mktemp "${TMPDIR:-/tmp}/solve_table.XXXXXX.json")
  trap 'rm -f "$json"' EXIT
fi
nice -n 19 taskset -c "$CPU" "$MICRO" --benchmark_filter="$FILTER" --benchmark_repetitions="$REPS" \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=false \
  --benchmark_out="$json" --benchmark_out_format=json >&2
/usr/bin/python3 "$here/solve_table.py" "$json"
