#!/usr/bin/env bash
# Start a single-node SLURM cluster bound to loopback only: munged with its
# own key/socket/pid/log, slurmctld and slurmd on 127.0.0.1, no accounting.
# Waits until the node is idle. Stop it with scripts/slurm/stop.sh (by PIDs).
#
# Environment: CORALPLAN_SLURM_DIR (state folder, default /tmp/coralplan-slurm),
# CORALPLAN_SLURM_CPUS (default: all online CPUs), CORALPLAN_SLURM_TIMEOUT (seconds
# to wait for the idle node, default 60).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=env.sh
source "$here/env.sh"

die() { echo "slurm/start: $*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || die "must run as root (daemons, /etc/slurm/slurm.conf)"
for bin in munged slurmctld slurmd sinfo scontrol; do
    command -v "$bin" >/dev/null 2>&1 || die "$bin not found: run scripts/slurm/install.sh"
done
for pidfile in "$MUNGE_PID" "$SLURMCTLD_PID" "$SLURMD_PID"; do
    if [ -s "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null; then
        die "a daemon from $pidfile is still running (pid $(cat "$pidfile")): run scripts/slurm/stop.sh"
    fi
done
if [ -e "$SLURM_CONF_PATH" ] && ! grep -qxF "$SLURM_CONF_MARKER" "$SLURM_CONF_PATH"; then
    die "$SLURM_CONF_PATH exists and was not written by this script; refusing to overwrite it"
fi

# getconf, not nproc: nproc honours OMP_NUM_THREADS, and a node smaller than
# the machine would leave jobs with threads_per_job threads pending forever.
cpus="${CORALPLAN_SLURM_CPUS:-$(getconf _NPROCESSORS_ONLN)}"
mem_kb=$(awk '/^MemTotal:/ {print $2}' /proc/meminfo)
# 85% of RAM: slurmd drains a node whose RealMemory exceeds what it measures.
mem_mb=$(( mem_kb * 85 / 100 / 1024 ))

rm -rf "$SLURM_STATE_DIR"
mkdir -p "$SLURM_STATE_DIR" "$SLURM_STATE_DIR/ctld" "$SLURM_STATE_DIR/spool" "$SLURM_LOG_DIR" "$MUNGE_DIR"
# munged refuses a socket folder that is not 0755 (or a key readable by others).
chmod 0755 "$SLURM_STATE_DIR" "$MUNGE_DIR"
dd if=/dev/urandom of="$MUNGE_KEY" bs=1024 count=1 status=none
chmod 0600 "$MUNGE_KEY"

mkdir -p "$(dirname "$SLURM_CONF_PATH")"
cat >"$SLURM_CONF_PATH" <<CONF
$SLURM_CONF_MARKER
# Single node, loopback only, no accounting. Written fresh on every start.
ClusterName=coralplan
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=6817
SlurmdPort=6818
# Without these slurmctld/slurmd/srun listen on all addresses.
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$SLURM_STATE_DIR/ctld
SlurmdSpoolDir=$SLURM_STATE_DIR/spool
SlurmctldPidFile=$SLURMCTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$SLURM_LOG_DIR/slurmctld.log
SlurmdLogFile=$SLURM_LOG_DIR/slurmd.log
# No cgroups needed (containers often have none).
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# Finished jobs stay visible to squeue for an hour: the executor plugin polls
# squeue (no sacct without accounting) and must see the final state, and the
# cluster test asks SLURM for the state of every job after the whole run.
MinJobAge=3600
ReturnToService=2
InactiveLimit=0
KillWait=10
NodeName=$SLURM_NODE NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=$SLURM_PARTITION Nodes=$SLURM_NODE Default=YES MaxTime=INFINITE State=UP
CONF

munged --key-file="$MUNGE_KEY" --socket="$MUNGE_SOCKET" --pid-file="$MUNGE_PID" \
    --log-file="$SLURM_LOG_DIR/munged.log" --seed-file="$MUNGE_DIR/munged.seed" --force \
    || die "munged failed to start (see $SLURM_LOG_DIR/munged.log)"
# slurmctld and slurmd daemonise and write their pid files.
slurmctld -f "$SLURM_CONF_PATH" || die "slurmctld failed (see $SLURM_LOG_DIR/slurmctld.log)"
slurmd -f "$SLURM_CONF_PATH" -N "$SLURM_NODE" || die "slurmd failed (see $SLURM_LOG_DIR/slurmd.log)"

timeout_s="${CORALPLAN_SLURM_TIMEOUT:-60}"
t0=$SECONDS
state=""
while (( SECONDS - t0 < timeout_s )); do
    state=$(sinfo -h -n "$SLURM_NODE" -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.5
done
if [ "$state" != idle ]; then
    tail -n 20 "$SLURM_LOG_DIR"/*.log >&2 || true
    die "node $SLURM_NODE not idle after ${timeout_s}s (state: '${state:-none}')"
fi
# Loopback only: no TCP socket of our daemons may listen on another address.
if command -v ss >/dev/null 2>&1; then
    pids="$(cat "$SLURMCTLD_PID" "$SLURMD_PID" "$MUNGE_PID" | paste -sd '|')"
    exposed=$(ss -H -ltnp 2>/dev/null | grep -E "pid=($pids)," | awk '{print $4}' \
        | grep -v -E '^(127\.[0-9.]+|\[::1\]):[0-9]+$' || true)
    if [ -n "$exposed" ]; then
        bash "$here/stop.sh" >&2 || true
        die "a daemon listens beyond loopback ($exposed); stopped the cluster"
    fi
fi
echo "slurm/start: node $SLURM_NODE idle after $(( SECONDS - t0 ))s ($cpus CPUs, ${mem_mb} MB); state in $SLURM_STATE_DIR"
