#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test through ctest, each build making only what it runs:
#  1. the test build (build/asan: ASan + UBSan, warnings as errors): every test executable but the heavy
#     ones (target tests_light), and every test but those labelled "heavy", among them the layering tests;
#  2. the optimized build (build/release): the heavy test executables and throwbench (build preset
#     "heavy"; throwbench-micro is built by scripts/demo.sh, not here), and the tests labelled "heavy"
#     (paper-scale solves, e.g. dense SLSQP on 816 variables).
# The closing lines are ctest's own, of both runs (CI reads them).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
JOBS=${JOBS:-$(nproc)}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
logs=build/test-logs
mkdir -p "$logs"

start=$(date +%s)
summary=()
phase() {  # phase <name> <command...>: runs it, records its wall time
  local name=$1 t0; shift
  t0=$(date +%s)
  "$@"
  summary+=("$(printf '  %-28s %5d s' "$name" $(( $(date +%s) - t0 )))")
}
ctest_logged() {  # ctest_logged <log> <ctest args...>: ctest, its output also kept for the summary
  local log=$1; shift
  ctest "$@" 2>&1 | tee "$log"
}

phase "configure asan" scripts/configure.sh asan
phase "build asan (tests_light)" cmake --build --preset asan -j "$JOBS"
phase "ctest asan" ctest_logged "$logs/asan.log" --preset asan -j "$JOBS"
phase "configure release" scripts/configure.sh release
phase "build release (heavy)" cmake --build --preset heavy -j "$JOBS"
phase "ctest heavy" ctest_logged "$logs/heavy.log" --preset heavy -j "$JOBS"

echo
echo "test.sh: all tests passed in $(( $(date +%s) - start )) s"
printf '%s\n' "${summary[@]}"
for run in asan heavy; do
  echo "-- ctest $run:"
  sed -n '/tests passed, /,$p' "$logs/$run.log"
done
