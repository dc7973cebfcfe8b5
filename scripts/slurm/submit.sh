#!/usr/bin/env bash
# Submits a throwbench suite to Slurm as a job array of N shards and a dependent merge-and-render job:
#   scripts/slurm/submit.sh MATRIX N DIR [sbatch options...] [-- suite options...]
# e.g. scripts/slurm/submit.sh paper 8 /scratch/$USER/paper --partition=short --exclusive -- --timeout 600
# Prints the two job ids (array, merge). The shards write DIR/shard-K-of-N/, the merge DIR/merged/ with its
# report.md. The sbatch options go to both jobs (partition, account, --exclusive or --constraint for timing,
# --output); the suite options to every shard. Run from anywhere: the jobs run in the source tree.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: scripts/slurm/submit.sh MATRIX N DIR [sbatch options...] [-- suite options...]" >&2
  exit 2
fi
matrix=$1 n=$2 out=$3
shift 3
case "$n" in
  ''|*[!0-9]*|0) echo "submit.sh: N must be a whole number >= 1 (got '$n')" >&2; exit 2 ;;
esac
sbatch_args=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do sbatch_args+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
root=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mkdir -p "$out" && cd "$out" && pwd)
array=$(sbatch --parsable --array=0-$((n - 1)) --chdir="$root" "${sbatch_args[@]}" \
  "$root/scripts/slurm/suite.sbatch" "$matrix" "$out" "$n" "$@")
array=${array%%;*}  # --parsable prints "id" or "id;cluster"
merge=$(sbatch --parsable --dependency=afterok:"$array" --kill-on-invalid-dep=yes --chdir="$root" \
  "${sbatch_args[@]}" "$root/scripts/slurm/merge.sbatch" "$out" "$n")
merge=${merge%%;*}
echo "$array $merge"
