#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test through ctest, each build making only what it runs:
#  1. the test build (build/asan: ASan + UBSan, warnings as errors): every test executable but the heavy
#     ones (target tests_light), and every test but those labelled "heavy", among them the layering tests;
#  2. the optimized build (build/release): the heavy test executables, throwbench and throwbench-micro
#     (build preset "heavy"; the benchmarks are built so that a change of an internal API they use fails
#     here, not only in scripts/demo.sh), and the tests labelled "heavy"
#     (paper-scale solves, e.g. dense SLSQP on 816 variables).
# The two halves run side by side (HALVES=serial runs them one after the other): each alone leaves a core
# idle for long stretches (the last link of a build, a minute-long heavy test), and no test reads a clock,
# so sharing the machine changes no result. The optimized half's output goes to build/test-logs/heavy.out
# and is printed when it fails. The closing lines are ctest's own, of both runs (CI reads them).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/deps.sh
JOBS=${JOBS:-$(nproc)}
# Tests at twice as many at once as cores: a long suite that starts late then shares the machine instead
# of running on alone at the end (no test reads a clock, so sharing changes no result).
CTEST_JOBS=${CTEST_JOBS:-$(( 2 * JOBS ))}
HALVES=${HALVES:-parallel}
case "$HALVES" in
  parallel|serial) ;;
  *) echo "test.sh: HALVES must be parallel or serial (got '$HALVES')" >&2; exit 2 ;;
esac
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
logs=build/test-logs
mkdir -p "$logs"
rm -f "$logs"/*.phases

start=$(date +%s)
phase() {  # phase <half> <name> <command...>: runs it, records its wall time in <half>.phases
  local half=$1 name=$2 t0; shift 2
  t0=$(date +%s)
  "$@"
  printf '  %-28s %5d s\n' "$name" $(( $(date +%s) - t0 )) >> "$logs/$half.phases"
}
ctest_logged() {  # ctest_logged <log> <ctest args...>: ctest, its output also kept for the summary
  local log=$1; shift
  ctest "$@" 2>&1 | tee "$log"
}
optimized_half() {
  phase heavy "build release (heavy)" cmake --build --preset heavy -j "$JOBS"
  phase heavy "ctest heavy" ctest_logged "$logs/heavy.log" --preset heavy -j "$CTEST_JOBS"
}

phase asan "configure asan" scripts/configure.sh asan
phase heavy "configure release" scripts/configure.sh release
heavy_pid=
if [ "$HALVES" = serial ]; then
  optimized_half
else
  # In a process group of its own (job control on for this one job), so that it can be ended whole: it
  # does not outlive this script, whichever way the script ends.
  set -m
  optimized_half > "$logs/heavy.out" 2>&1 &
  heavy_pid=$!
  set +m
  trap 'if [ -n "$heavy_pid" ]; then kill -- -"$heavy_pid" 2>/dev/null || true; fi' EXIT
  trap 'exit 130' INT
  trap 'exit 143' TERM
  trap 'exit 129' HUP
fi
phase asan "build asan (tests_light)" cmake --build --preset asan -j "$JOBS"
phase asan "ctest asan" ctest_logged "$logs/asan.log" --preset asan -j "$CTEST_JOBS"
if [ -n "$heavy_pid" ]; then
  heavy_status=0
  wait "$heavy_pid" || heavy_status=$?
  heavy_pid=
  if [ "$heavy_status" -ne 0 ]; then
    echo "test.sh: the optimized half (heavy tests) failed; the end of $logs/heavy.out:"
    tail -n 60 "$logs/heavy.out"
    exit "$heavy_status"
  fi
fi

echo
echo "test.sh: all tests passed in $(( $(date +%s) - start )) s (halves: $HALVES)"
cat "$logs/asan.phases"
cat "$logs/heavy.phases"
for run in asan heavy; do
  echo "-- ctest $run:"
  sed -n '/tests passed, /,$p' "$logs/$run.log"
done
