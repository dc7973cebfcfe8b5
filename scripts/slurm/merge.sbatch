#!/usr/bin/env bash
# The job that follows a suite's job array (scripts/slurm/submit.sh: --dependency=afterok:<array>): merges
# DIR/shard-*-of-N into DIR/merged (throwbench merge: refused, naming them, when runs are missing or
# duplicated) and renders its report (reports/render.sh: DIR/merged/report.md).
#   sbatch --dependency=afterok:JOB scripts/slurm/merge.sbatch DIR N [merge options, e.g. --allow-missing]
#SBATCH --job-name=throwbench-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=throwbench-merge-%j.out
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --dependency=afterok:JOB scripts/slurm/merge.sbatch DIR N [merge options]" >&2
  exit 2
fi
out=$1 n=$2
shift 2
THROWBENCH=${THROWBENCH:-build/release/bin/throwbench}
shards=()
for k in $(seq 0 $((n - 1))); do
  # A shard that never started has no folder: merge names its missing runs from the others' meta.json.
  if [ -d "$out/shard-$k-of-$n" ]; then shards+=("$out/shard-$k-of-$n"); fi
done
if [ ${#shards[@]} -eq 0 ]; then
  echo "throwbench-merge: no shard folder $out/shard-*-of-$n" >&2
  exit 2
fi
"$THROWBENCH" merge --out "$out/merged" "$@" "${shards[@]}"
reports/render.sh "$out/merged"
