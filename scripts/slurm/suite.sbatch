#!/usr/bin/env bash
# One shard of a throwbench suite as one task of a Slurm job array (scripts/slurm/submit.sh submits it):
#   sbatch --array=0-(N-1) scripts/slurm/suite.sbatch MATRIX DIR N [suite options...]
# Task K runs shard K of N (`suite --shard K/N`, K = SLURM_ARRAY_TASK_ID) into DIR/shard-K-of-N/, always with
# --resume, so that a task re-run after a kill (sbatch --array=K scripts/slurm/suite.sbatch MATRIX DIR N)
# continues its folder. N is given, not read from SLURM_ARRAY_TASK_COUNT, which is 1 in such a re-run. One CPU per task; when Slurm confines
# the task to one CPU, the runs are pinned to it (--pin, recorded per row). Run from the source tree
# (submit.sh passes --chdir); THROWBENCH names the executable (default build/release/bin/throwbench).
#SBATCH --job-name=throwbench-suite
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=throwbench-suite-%A_%a.out
set -euo pipefail
if [ $# -lt 3 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=0-(N-1) scripts/slurm/suite.sbatch MATRIX DIR N [suite options...] (in a job array)" >&2
  exit 2
fi
matrix=$1 out=$2 n=$3
shift 3
THROWBENCH=${THROWBENCH:-build/release/bin/throwbench}
allowed=$(awk '/^Cpus_allowed_list:/ {print $2}' /proc/self/status)
pin=()
case "$allowed" in
  ''|*[,-]*) ;;               # several CPUs (no confinement, e.g. TaskPlugin=task/none): not pinned
  *) pin=(--pin "$allowed") ;;  # Slurm gave this task one CPU: pin the runs to it, so that rows say so
esac
echo "throwbench-suite: shard $SLURM_ARRAY_TASK_ID of $n on $(hostname), CPUs $allowed"
exec "$THROWBENCH" suite --matrix "$matrix" --out "$out" --shard "$SLURM_ARRAY_TASK_ID/$n" --resume "${pin[@]}" "$@"
