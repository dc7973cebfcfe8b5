#!/usr/bin/env bash
# Installs dependencies, builds the optimized binaries and runs the main job.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "${JOBS:-$(nproc)}"

# The model at the paper's initial state (loaded, at rest, zero input).
./build/release/bin/throwbench model --x 9.3647,1.4062,1.5707963267948966,0,0,0 --u 0,0,0 --loaded 1 --goal 13
