#!/usr/bin/env bash
# One shard of a throwbench suite as one task of a Slurm job array (scripts/slurm/submit.sh submits it):
#   sbatch --array=0-(N-1) scripts/slurm/suite.sbatch MATRIX DIR [suite options...]
# Task K runs shard K of N (`suite --shard slurm`) into DIR/shard-K-of-N/, always with --resume, so that a
# task re-run after a kill (sbatch --array=K ...) continues its folder. One CPU per task; when Slurm confines
# the task to one CPU, the runs are pinned to it (--pin, recorded per row). Run from the source tree
# (submit.sh passes --chdir); THROWBENCH names the executable (default build/release/bin/throwbench).
#SBATCH --job-name=throwbench-suite
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=throwbench-suite-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-(N-1) scripts/slurm/suite.sbatch MATRIX DIR [suite options...]" >&2
  exit 2
fi
matrix=$1 out=$2
shift 2
THROWBENCH=${THROWBENCH:-build/release/bin/throwbench}
allowed=$(awk '/^Cpus_allowed_list:/ {print $2}' /proc/self/status)
pin=()
case "$allowed" in
  ''|*[,-]*) ;;               # several CPUs (no confinement, e.g. TaskPlugin=task/none): not pinned
  *) pin=(--pin "$allowed") ;;  # Slurm gave this task one CPU: pin the runs to it, so that rows say so
esac
echo "throwbench-suite: task ${SLURM_ARRAY_TASK_ID:-?} of ${SLURM_ARRAY_TASK_COUNT:-?} on $(hostname), CPUs $allowed"
exec "$THROWBENCH" suite --matrix "$matrix" --out "$out" --shard slurm --resume "${pin[@]}" "$@"
