#!/usr/bin/env bash
# A single-node Slurm cluster on this machine for the batch test (docs/batch.md):
#   slurm_cluster.sh start DIR   munged, slurmctld and slurmd from Debian, all state in DIR
#   slurm_cluster.sh stop DIR
# After start, DIR/env holds SLURM_CONF for sbatch, squeue and scontrol. No cgroups
# (proctrack/linuxproc, task/none), no accounting database; memory is a consumable, so that a
# job's --mem is scheduled as on a facility's cluster. Root is needed (slurmd starts the jobs
# as their users; munged runs as munge). Exit status 77 when this machine cannot start it.
set -euo pipefail
action="${1:?start or stop}"
dir="$(mkdir -p "${2:?state folder}" && cd "$2" && pwd)"
skip() { echo "slurm_cluster: cannot start a cluster here: $*" >&2; exit 77; }

# munged's socket and files: in a folder of its own under /tmp, which the munge user can reach
# (DIR may lie in a folder only root may enter) and whose path is short enough for a socket.
munge_dir="$(cat "$dir/munge_dir" 2> /dev/null || true)"

stop() {
  # The jobs first, so that no slurmstepd outlives the daemons.
  if [ -f "$dir/slurm.conf" ] && [ -f "$dir/run/slurmctld.pid" ]; then
    SLURM_CONF="$dir/slurm.conf" scancel --quiet --full --user=root 2> /dev/null || true
    for _ in $(seq 50); do
      [ -z "$(SLURM_CONF="$dir/slurm.conf" squeue -h 2> /dev/null)" ] && break
      sleep 0.2
    done
  fi
  for pidfile in "$dir/run/slurmd.pid" "$dir/run/slurmctld.pid" ${munge_dir:+"$munge_dir/munged.pid"}; do
    [ -f "$pidfile" ] || continue
    pid="$(cat "$pidfile")"
    kill "$pid" 2> /dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null || true
    rm -f "$pidfile"
  done
  if [ -n "$munge_dir" ]; then rm -rf "$munge_dir" "$dir/munge_dir"; munge_dir=""; fi
}

if [ "$action" = stop ]; then
  stop
  exit 0
fi
[ "$action" = start ] || { echo "slurm_cluster: start or stop, not $action" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || skip "it needs root (slurmd, and munged as the munge user)"
for program in munged slurmctld slurmd sbatch scontrol; do
  command -v "$program" > /dev/null || PATH="$PATH:/usr/sbin"
  command -v "$program" > /dev/null || skip "$program is not installed (slurm-wlm, munge)"
done
[ -r /etc/munge/munge.key ] || skip "/etc/munge/munge.key is missing (the munge package makes it)"
getent passwd munge > /dev/null || skip "there is no munge user (the munge package makes it)"

stop
trap 'stop' ERR  # nothing left running if a step below fails
mkdir -p "$dir/run" "$dir/log" "$dir/state" "$dir/spool"
munge_dir="$(mktemp -d /tmp/semfield-munge.XXXXXX)"
echo "$munge_dir" > "$dir/munge_dir"
chmod 755 "$munge_dir"
chown munge:munge "$munge_dir"
# Below 16000, away from the usual 6817-6819, so that a cluster the machine runs is not hit.
port=$((15000 + RANDOM % 900))
socket="$munge_dir/munge.socket.2"
runuser -u munge -- munged --socket="$socket" --pid-file="$munge_dir/munged.pid" \
  --log-file="$munge_dir/munged.log" --seed-file="$munge_dir/seed" \
  || { stop; skip "munged did not start"; }
host="$(hostname -s)"
memory_mb=$(awk '/MemTotal/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
cat > "$dir/slurm.conf" << CONF
ClusterName=semfield-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
# cred_expire also sets how long a requeued job waits before it runs again (120 s by default)
AuthInfo=socket=$socket,cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
JobRequeue=1
KillWait=30
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$memory_mb State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
echo "export SLURM_CONF=$dir/slurm.conf" > "$dir/env"
export SLURM_CONF="$dir/slurm.conf"
last_lines() { tail -n 3 "$dir/log/$1.log" 2> /dev/null | tr '\n' ' '; }
slurmctld -f "$SLURM_CONF" || { stop; skip "slurmctld did not start: $(last_lines slurmctld)"; }
slurmd -f "$SLURM_CONF" || { stop; skip "slurmd did not start: $(last_lines slurmd)"; }
for _ in $(seq 60); do
  if sinfo -h -o %t 2> /dev/null | grep -q idle; then
    echo "slurm_cluster: node $host idle, partition test ($SLURM_CONF)"
    exit 0
  fi
  sleep 0.5
done
stop
skip "the node did not come up within 30 s: $(last_lines slurmctld) $(last_lines slurmd)"
