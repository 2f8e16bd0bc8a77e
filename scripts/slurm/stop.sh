#!/usr/bin/env bash
# Stop the loopback test cluster started by start.sh: cancel its jobs, then
# stop slurmd, slurmctld and munged by the PIDs in their pid files (never by
# name), and remove our /etc/slurm/slurm.conf. Safe to call twice.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=env.sh
source "$here/env.sh"
# Keep going when stdout is a closed pipe: the daemons must be stopped.
trap '' PIPE

# Jobs still running would outlive slurmd in their slurmstepd processes.
if [ -s "$SLURMCTLD_PID" ] && kill -0 "$(cat "$SLURMCTLD_PID")" 2>/dev/null; then
    jobs=$(squeue -h -o %i 2>/dev/null | tr '\n' ' ')
    if [ -n "${jobs// /}" ]; then
        # shellcheck disable=SC2086
        scancel $jobs 2>/dev/null || true
        sleep 1
    fi
fi

stop_pid() {  # name pidfile
    local name="$1" pidfile="$2" pid
    [ -s "$pidfile" ] || return 0
    pid=$(cat "$pidfile")
    if ! kill -0 "$pid" 2>/dev/null; then
        rm -f "$pidfile"; return 0
    fi
    # Guard against a recycled pid: only signal the daemon we started.
    if ! tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "$name"; then
        echo "slurm/stop: pid $pid from $pidfile is not $name; leaving it" >&2
        rm -f "$pidfile"; return 0
    fi
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.2
    done
    if kill -0 "$pid" 2>/dev/null; then
        echo "slurm/stop: $name (pid $pid) ignored SIGTERM for 20 s; sending SIGKILL" >&2
        kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$pidfile"
    echo "slurm/stop: stopped $name (pid $pid)"
}

stop_pid slurmd "$SLURMD_PID"
stop_pid slurmctld "$SLURMCTLD_PID"
stop_pid munged "$MUNGE_PID"
if [ -e "$SLURM_CONF_PATH" ] && grep -qxF "$SLURM_CONF_MARKER" "$SLURM_CONF_PATH"; then
    rm -f "$SLURM_CONF_PATH"
fi
exit 0
