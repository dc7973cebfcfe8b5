#!/usr/bin/env bash
# Every experiment of the paper: the `paper` matrix (every scenario x backend, cold and warm), the
# maximum-goal search per approach (max-range, cold and warm-started), and the report.
#   scripts/paper.sh [DIR]        (default reports/results/paper; add RESUME=1 to continue an interrupted run)
# Long: about an hour for the matrix alone, one run at a time (`throwbench suite --matrix paper --plan`: 3711 s
# of expected cost, dense SLSQP on the T_t = 2 s scenarios dominating), then the max-range searches.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-reports/results/paper}
BACKENDS=${BACKENDS:-"ipopt sqp"}   # max-range backends

scripts/deps.sh
scripts/configure.sh release
cmake --build --preset release -j "${JOBS:-$(nproc)}" --target throwbench

TB=./build/release/bin/throwbench
"$TB" suite --matrix paper --out "$DIR" ${RESUME:+--resume}
mkdir -p "$DIR/max_range"
for s in paper-a0 paper-a1 paper-a2 paper-a2-torque70; do
  for b in $BACKENDS; do
    # A resumed folder's searches are redone whole (a search does not resume): --force replaces their CSVs.
    "$TB" max-range --scenario "$s" --backend "$b" --step 0.1 --warm-start on ${RESUME:+--force} \
      --out "$DIR/max_range/${s}_${b}_rk4.csv" || echo "paper.sh: max-range $s $b reached no goal" >&2
  done
done
reports/render.sh "$DIR"
echo "paper.sh: report in $DIR/report.md"
