#!/usr/bin/env bash
# Installs dependencies, builds the optimized binaries, runs the quick benchmark matrix
# (bench/matrices/quick.toml) and renders its report.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "${JOBS:-$(nproc)}"

OUT=${OUT:-reports/results/quick}
rm -rf "$OUT"  # a fresh measurement each time (reports/results/ is not tracked)
./build/release/bin/throwbench suite --matrix quick --out "$OUT"
reports/render.sh "$OUT"
echo "demo: report in $OUT/report.md (figures in $OUT/figures/, data in $OUT/runs.csv)"
