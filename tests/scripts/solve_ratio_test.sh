#!/usr/bin/env bash
# scripts/solve_ratio.sh with one binary as both builds, one round at two goals (GOALS): every row of both goals
# solved, the per-goal tables and the geometric means over the two goals printed; a malformed GOALS refused
# with a line naming it, exit status 2. Usage: solve_ratio_test.sh THROWBENCH
set -euo pipefail
bin=$1
out=$(mktemp -d "${TMPDIR:-/tmp}/solve_ratio_test.XXXXXX")
trap 'rm -rf "$out"' EXIT
fail() { echo "solve_ratio_test: $*" >&2; echo "--- output:" >&2; cat "$out/table.md" >&2 || true; exit 1; }

GOALS="12.9 13" CPU=0 scripts/solve_ratio.sh "$bin" "$bin" 1 >"$out/table.md" 2>"$out/err" || fail "exit status $? ($(tail -3 "$out/err"))"
for g in 12.9 13; do
  grep -q "^## goal $g m$" "$out/table.md" || fail "no table for goal $g"
done
# five rows a goal, each 1/1 solved
[[ $(grep -c '^| \(old\|new\)_[a-z_]* | 1/1 |' "$out/table.md") -eq 10 ]] || fail "not every row of both goals solved once"
grep -q '^## over the 2 goals' "$out/table.md" || fail "no geometric means over the goals"
for r in "old sqp cold / new sqp cold" "new ipopt / new sqp cold" "old sqp cold / new sqp warm" "old ipopt / new ipopt"; do
  line=$(grep "^| $r | [0-9.]* | [0-9.]* | [0-9.]* | 2/2 |" "$out/table.md") || fail "no geometric mean of '$r' over 2/2 goals"
  # the mean lies between the per-goal values (columns: mean, min, max)
  read -r mean lo hi < <(awk -F'|' '{print $3, $4, $5}' <<<"$line")
  awk -v m="$mean" -v a="$lo" -v b="$hi" 'BEGIN { exit !(a <= m && m <= b && a > 0) }' || fail "'$r': mean $mean outside [$lo, $hi]"
done

rc=0
GOALS="13 far" scripts/solve_ratio.sh "$bin" "$bin" 1 >/dev/null 2>"$out/bad" || rc=$?
[[ $rc -eq 2 ]] || fail "GOALS='13 far': exit status $rc, expected 2"
grep -q "GOALS: each goal must be a number of metres, e.g. 12.5 (got 'far')" "$out/bad" || fail "GOALS='13 far': $(cat "$out/bad")"
echo "solve_ratio_test: passed"
