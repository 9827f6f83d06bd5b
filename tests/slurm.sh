#!/usr/bin/env bash
# Runs a 4-task Slurm job array on a one-node cluster on localhost and checks that its parts equal a
# single run, bit for bit. Needs root (apt-get, munge, slurmctld). Usage: tests/slurm.sh RPOD_BINARY
set -euo pipefail
rpod=$(realpath "${1:?usage: tests/slurm.sh RPOD_BINARY}")
top=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d /tmp/rpod-slurm.XXXXXX)
host=$(hostname -s)

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi

# munge
mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
if [[ ! -s /etc/munge/munge.key ]]; then
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
fi
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
chmod 400 /etc/munge/munge.key
pgrep -x munged >/dev/null || munged --force

# slurm
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=rpodci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
started=()
if ! pgrep -x slurmctld >/dev/null; then slurmctld; started+=(slurmctld); fi
if ! pgrep -x slurmd >/dev/null; then slurmd; started+=(slurmd); fi
cleanup() {
  for d in "${started[@]}"; do pkill -x "$d" || true; done
  rm -rf "$work"
}
trap cleanup EXIT
for _ in $(seq 1 60); do
  sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)' && break
  sleep 1
done
sinfo

# An experiment of four parts, run once whole and once as a 4-task array.
sed -e 's/samples = 4000/samples = 14000/' "$top/tests/data/sharded.toml" > "$work/m.toml"
"$rpod" run "$work/m.toml" --out "$work/whole" --quiet
cd "$work"
status=0
# A failed task makes sbatch --wait fail: its log is what tells why, so go on to print the logs.
sbatch --wait --array=1-4 "$top/scripts/slurm/rpod-array.sbatch" "$work/m.toml" "$work/array" "$rpod" ||
  { echo "FAIL: a task of the array failed"; status=1; }
for f in rpod-*.log; do [[ -s $f ]] && { echo "--- $f"; cat "$f"; }; done

[[ -f array/COMPLETE ]] || { echo "FAIL: the array did not complete the dataset"; status=1; }
n=$(ls whole/runs | wc -l)
[[ $n -ge 4 ]] || { echo "FAIL: expected at least 4 parts, got $n"; status=1; }
for f in whole/runs/part-*.parquet; do
  cmp "$f" "array/runs/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs"; status=1; }
done
cmp whole/summary.parquet array/summary.parquet || { echo "FAIL: summaries differ"; status=1; }
if [[ $status -eq 0 ]]; then
  echo "slurm: a 4-task job array wrote $n parts equal to a single run, bit for bit"
  echo "1 passed, 0 failed"
else
  echo "0 passed, 1 failed"
fi
exit $status
