#!/usr/bin/env bash
# Installs dependencies, builds the optimized binaries, prints the model at the paper's initial state,
# runs the quick benchmark matrix (bench/matrices/quick.toml), executes two plans in MuJoCo and renders
# the report.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
scripts/configure.sh release
cmake --build --preset release -j "${JOBS:-$(nproc)}"

# The model at the paper's initial state: loaded, at rest, arm torques that cancel gravity.
echo "demo: the model at the paper's initial state (throwbench model --u hold):"
./build/release/bin/throwbench model --x 9.3647,1.4062,1.5707963267948966,0,0,0 --u hold --loaded 1

OUT=${OUT:-reports/results/quick}
# A fresh measurement each time (reports/results/ is not tracked): the previous demo's folder is removed.
if [ -e "$OUT" ]; then
  echo "demo: removing $OUT (the previous demo's results) for a fresh measurement"
  rm -rf "$OUT"
fi
./build/release/bin/throwbench suite --matrix quick --out "$OUT"
# Two plans executed in MuJoCo with contacts, closed and open loop: paper-a2 (little feedback needed) and
# aggressive-c2-s1 (an arm held upright while the base accelerates: open loop it misses). Exit status 1 of
# execute = not executable, 3 of solve = solved but not consistent: results, not errors.
for plan in paper-a2 aggressive-c2-s1; do
  dir="$OUT/executions/$plan"
  ./build/release/bin/throwbench solve --scenario "$plan" --out "$dir" --execute off >/dev/null || [ $? -eq 3 ]
  ./build/release/bin/throwbench execute "$dir" || [ $? -eq 1 ]
  ./build/release/bin/throwbench execute "$dir" --open-loop || [ $? -eq 1 ]
done
reports/render.sh "$OUT"
echo "demo: report in $OUT/report.md (figures in $OUT/figures/, data in $OUT/runs.csv)"
