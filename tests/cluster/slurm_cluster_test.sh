#!/usr/bin/env bash
# The suite on a real Slurm (ctest label "cluster"): brings up a single-node Slurm of Debian's slurm-wlm and
# munge under a temporary folder (munged, slurmctld, slurmd in the foreground, as root; the node with this
# machine's real CPUs), submits MATRIX as a 3-task job array plus the dependent merge-and-render job
# (scripts/slurm/submit.sh), waits with a bound, and checks the merged folder against a single-machine
# run of the same matrix (tests/cluster/compare_runs.py): the same run ids exactly, no duplicates, every
# status, verdict, iteration count and objective equal (times aside), the report rendered. Then a shard that
# never ran: the merge job fails naming its runs, and re-running its array task and the merge completes the
# folder (checked again). Every daemon it
# started is stopped by its PID and the folder removed, however the test ends. Where the daemons cannot
# start it fails, printing their logs: it never skips.
#   tests/cluster/slurm_cluster_test.sh THROWBENCH MATRIX
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: tests/cluster/slurm_cluster_test.sh THROWBENCH MATRIX" >&2
  exit 2
fi
tb=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
matrix=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
PY=/usr/bin/python3
fail() { echo "cluster test: FAIL: $*" >&2; exit 1; }

[ -x "$tb" ] || fail "$tb is not an executable (build throwbench first)"
[ "$(id -u)" -eq 0 ] || fail "needs root to start munged, slurmctld and slurmd (uid $(id -u))"
for p in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$p" > /dev/null || fail "$p not found: install the Debian packages slurm-wlm and munge (scripts/deps.sh)"
done

T=$(mktemp -d /tmp/tb-cluster.XXXXXX)
pids=()
stop_daemons() {  # the daemons this test started, by PID, last started first; then the folder
  local i pid
  for (( i=${#pids[@]}-1; i>=0; i-- )); do
    pid=${pids[$i]}
    kill -TERM "$pid" 2>/dev/null || continue
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  rm -rf "$T"
}
trap stop_daemons EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
logs() { for f in "$T"/munged.log "$T"/slurmctld.log "$T"/slurmd.log "$T"/logs/*; do
  [ -f "$f" ] && { echo "---- $f (end)"; tail -n 30 "$f"; }; done; return 0; }
daemon_up() {  # daemon_up NAME PID CHECK-COMMAND...: waits up to 30 s for CHECK to succeed
  local name=$1 pid=$2; shift 2
  for _ in $(seq 1 300); do
    kill -0 "$pid" 2>/dev/null || { logs; fail "$name exited at its start (logs above)"; }
    if "$@" > /dev/null 2>&1; then return 0; fi
    sleep 0.1
  done
  logs
  fail "$name did not come up within 30 s (logs above)"
}

# munge: a fresh key, its own socket; --force as root.
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/logs" "$T/results"
chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged -F --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" --pid-file="$T/munge/munged.pid" \
  --seed-file="$T/munge/munged.seed" --log-file="$T/munged.log" > "$T/munged.out" 2>&1 &
pids+=($!)
daemon_up munged "${pids[-1]}" munge -S "$T/munge/munge.socket" -n

# Two free TCP ports (another cluster test on the machine has its own).
read -r ctld_port slurmd_port < <("$PY" -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
host=$(hostname -s)
node=$(slurmd -C | head -n 1 | sed -e 's/ RealMemory=[0-9]*//')  # NodeName=<host> CPUs=... as the machine has them
export SLURM_CONF=$T/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=tbtest
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
KillWait=5
$node State=UNKNOWN
PartitionName=tb Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -i -f "$SLURM_CONF" > "$T/slurmctld.out" 2>&1 &
pids+=($!)
daemon_up slurmctld "${pids[-1]}" scontrol ping
slurmd -D -f "$SLURM_CONF" > "$T/slurmd.out" 2>&1 &
pids+=($!)
node_idle() { sinfo -h -n "$host" -o %T | grep -qx idle; }
daemon_up slurmd "${pids[-1]}" node_idle
echo "cluster test: Slurm up on $host ($node), ports $ctld_port $slurmd_port, in $T"

# The array and its merge, as a user would submit them; THROWBENCH reaches the jobs through the environment.
export THROWBENCH=$tb
# A time limit far above any run's time (whatever the matrix says): on a loaded machine (the test suite's
# other half beside it) the quick matrix's 60 s stopped its SLSQP run once, and a time_limit row in one
# folder only would differ.
limit=(--timeout 600)
read -r array merge < <("$src/scripts/slurm/submit.sh" "$matrix" 3 "$T/results" --output="$T/logs/%x-%A_%a.out" \
  --partition=tb -- "${limit[@]}")
[ -n "$array" ] && [ -n "$merge" ] || { logs; fail "submit.sh printed no job ids"; }
echo "cluster test: submitted array $array and merge $merge"

# The single machine's run meanwhile: the reference the merged folder must equal.
"$tb" suite --matrix "$matrix" --out "$T/single" --quiet "${limit[@]}" > "$T/single.out" 2>&1 || { cat "$T/single.out"; fail "the single-machine suite failed"; }

# Wait, bounded: the jobs are gone from the queue when done (MinJobAge keeps their final state readable).
wait_jobs() {  # wait_jobs JOBID...: at most 600 s
  local ids
  ids=$(IFS=,; echo "$*")
  for _ in $(seq 1 600); do
    [ -z "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ] && return 0
    kill -0 "${pids[1]}" 2>/dev/null && kill -0 "${pids[2]}" 2>/dev/null || { logs; fail "a Slurm daemon died while jobs $ids ran"; }
    sleep 1
  done
  squeue
  logs
  fail "jobs $ids did not end within 600 s"
}
state() { scontrol -o show job "$1" | tr ' ' '\n' | sed -n 's/^JobState=//p' | sort -u | tr '\n' ' '; }
expect_state() {  # expect_state JOBID STATE
  [ "$(state "$1")" = "$2 " ] || { logs; fail "job $1 ended $(state "$1")(expected $2)"; }
}
wait_jobs "$array" "$merge"
expect_state "$array" COMPLETED
expect_state "$merge" COMPLETED
[ -s "$T/results/merged/report.md" ] || { logs; fail "the merge job rendered no report.md"; }
"$PY" "$src/tests/cluster/compare_runs.py" "$T/single" "$T/results/merged" 3 || { logs; fail "the merged folder differs from the single machine's"; }

# Faults: a shard that never ran (its folder removed) makes the merge job fail naming each of its runs;
# re-running its array task alone (it sees an array of 1, the script passes K/N) and the merge completes it.
lost=$("$PY" -c 'import json, sys; print(" ".join(json.load(open(sys.argv[1]))["run_ids"]))' "$T/results/shard-2-of-3/meta.json")
[ -n "$lost" ] || fail "shard 2 of 3 had no run to lose (choose a matrix of at least 3 runs)"
rm -rf "$T/results/shard-2-of-3" "$T/results/merged"
sb=(sbatch --parsable --chdir="$src" --partition=tb)
failed=$("${sb[@]}" --output="$T/logs/merge-missing.out" "$src/scripts/slurm/merge.sbatch" "$T/results" 3)
wait_jobs "$failed"
expect_state "$failed" FAILED
for id in $lost; do
  grep -q -- "$id" "$T/logs/merge-missing.out" || { logs; fail "the failed merge does not name the missing run $id"; }
done
rerun=$("${sb[@]}" --array=2 --output="$T/logs/rerun-%A_%a.out" "$src/scripts/slurm/suite.sbatch" "$matrix" "$T/results" 3 "${limit[@]}")
remerge=$("${sb[@]}" --dependency=afterok:"$rerun" --output="$T/logs/remerge.out" "$src/scripts/slurm/merge.sbatch" "$T/results" 3)
wait_jobs "$rerun" "$remerge"
expect_state "$rerun" COMPLETED
expect_state "$remerge" COMPLETED
"$PY" "$src/tests/cluster/compare_runs.py" "$T/single" "$T/results/merged" 3 || { logs; fail "the folder merged after the re-run differs from the single machine's"; }
echo "cluster test: passed"
