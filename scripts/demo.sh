#!/usr/bin/env bash
# Installs dependencies, builds the optimized binaries, prints the model at the paper's initial state,
# runs the quick benchmark matrix
# (bench/matrices/quick.toml) and renders its report.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
scripts/configure.sh release
cmake --build --preset release -j "${JOBS:-$(nproc)}"

# The model at the paper's initial state: loaded, at rest, arm torques that cancel gravity.
echo "demo: the model at the paper's initial state (throwbench model --u hold):"
./build/release/bin/throwbench model --x 9.3647,1.4062,1.5707963267948966,0,0,0 --u hold --loaded 1

OUT=${OUT:-reports/results/quick}
rm -rf "$OUT"  # a fresh measurement each time (reports/results/ is not tracked)
./build/release/bin/throwbench suite --matrix quick --out "$OUT"
reports/render.sh "$OUT"
echo "demo: report in $OUT/report.md (figures in $OUT/figures/, data in $OUT/runs.csv)"
