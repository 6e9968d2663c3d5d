#!/usr/bin/env bash
# A real Slurm job array runs the study's --quick sweep in 4 shards; `pcmm merge` must give
# exactly the files of an unsharded run. Starts a one-node cluster on this machine (Debian's
# slurm-wlm and munge, installed when missing; needs root), and stops every daemon it started
# by the pid in its pid file.
#
#   tools/slurm_test.sh [PCMM_BINARY] [SCENARIO]
#
# Defaults: $CARGO_TARGET_DIR/release/pcmm (or ~/.cache/pcmm/target) and
# scenarios/backlash_study.toml.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
target="${CARGO_TARGET_DIR:-$HOME/.cache/pcmm/target}"
pcmm="$(realpath "${1:-$target/release/pcmm}")"
scenario="$(realpath "${2:-$root/scenarios/backlash_study.toml}")"
test -x "$pcmm" || { echo "slurm test: no pcmm binary at $pcmm (cargo build --release)"; exit 1; }
t_start=$(date +%s)

if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  echo "slurm test: installing slurm-wlm and munge"
  (apt-get install -y slurm-wlm munge >/dev/null 2>&1) || (apt-get update >/dev/null && apt-get install -y slurm-wlm munge >/dev/null)
fi

scratch="$(mktemp -d /tmp/pcmm-slurm.XXXXXX)"
started_munged=""
stop() {
  # Each daemon by the pid in its pid file, then wait for it to exit.
  for pidfile in "$scratch/slurmd.pid" "$scratch/slurmctld.pid" $started_munged; do
    if [ -s "$pidfile" ]; then
      pid="$(cat "$pidfile")"
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    fi
  done
  rm -rf "$scratch"
}
trap stop EXIT

# munge: reuse a running munged, else start one.
mkdir -p /run/munge
chown -R munge:munge /etc/munge /var/log/munge /var/lib/munge /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  su -s /bin/sh munge -c munged
  started_munged=/run/munge/munged.pid
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n | unmunge >/dev/null

host="$(hostname -s)"
cpus="$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' | head -1)"
mkdir -p "$scratch/spool" "$scratch/state"
cat > "$scratch/slurm.conf" <<EOF
ClusterName=local
SlurmctldHost=$host
AuthType=auth/munge
SlurmUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPidFile=$scratch/slurmctld.pid
SlurmdPidFile=$scratch/slurmd.pid
SlurmdSpoolDir=$scratch/spool
StateSaveLocation=$scratch/state
SlurmctldLogFile=$scratch/slurmctld.log
SlurmdLogFile=$scratch/slurmd.log
NodeName=$host CPUs=${cpus:-1} State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$scratch/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o "%P %t %D" | grep -q idle || { echo "slurm test: the node did not come up"; cat "$scratch"/*.log; exit 1; }
echo "slurm test: one-node cluster up on $host ($cpus CPUs) in $(( $(date +%s) - t_start )) s"

# The job array: each task runs its shard (K, N from SLURM_ARRAY_TASK_ID/COUNT).
out="$scratch/out"
cat > "$scratch/job.sh" <<EOF
#!/bin/bash
cd "$root"
exec "$pcmm" sweep "$scenario" --quick --out "$out"
EOF
chmod +x "$scratch/job.sh"
(cd "$scratch" && sbatch --array=0-3 --wait -o "$scratch/log.%a" "$scratch/job.sh") || {
  echo "slurm test: the job array failed"; cat "$scratch"/log.* || true; exit 1
}
for k in 0 1 2 3; do
  grep -q "shard $k/4 done" "$scratch/log.$k" || { echo "slurm test: task $k did not run its shard"; cat "$scratch/log.$k"; exit 1; }
done
echo "slurm test: 4 array tasks ran their shards"

(cd "$root" && "$pcmm" merge "$out"/shard-*-of-4 --out "$scratch/merged" >/dev/null)
(cd "$root" && "$pcmm" sweep "$scenario" --quick --out "$scratch/whole" >/dev/null 2>&1)
n=0
for f in "$scratch/whole"/*; do
  name="$(basename "$f")"
  case "$name" in records.jsonl|manifest.json|timing.json) continue ;; esac
  cmp -s "$f" "$scratch/merged/$name" || { echo "slurm test: $name differs between the merged shards and the unsharded run"; exit 1; }
  n=$((n + 1))
done
[ "$n" -ge 4 ] || { echo "slurm test: only $n files compared"; exit 1; }
echo "slurm test: merged shards = unsharded run ($n files identical) in $(( $(date +%s) - t_start )) s"
