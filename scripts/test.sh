#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test through ctest:
#  1. the test build (ASan + UBSan, warnings as errors): every test but those labelled "heavy";
#  2. the optimized build: the "heavy" tests (paper-scale solves, e.g. dense SLSQP on 816 variables).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
JOBS=${JOBS:-$(nproc)}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}

start=$(date +%s)
cmake --preset asan >/dev/null
cmake --build --preset asan -j "$JOBS"
ctest --preset asan -j "$JOBS"

cmake --preset release >/dev/null
cmake --build --preset release -j "$JOBS"
ctest --preset heavy -j "$JOBS" --no-tests=ignore

echo "test.sh: all tests passed in $(( $(date +%s) - start )) s"
