#!/usr/bin/env bash
# Install Debian's SLURM (22.05 on bookworm) and munge for the loopback test
# cluster. Idempotent: skips apt when the binaries are already there. Only the
# packages are installed; no service is enabled or started (policy-rc.d keeps
# the packages' own init scripts from starting daemons on default paths).
set -euo pipefail

need=(slurmctld slurmd sbatch squeue sinfo munged)
missing=0
for bin in "${need[@]}"; do
    if ! command -v "$bin" >/dev/null 2>&1 && [ ! -x "/usr/sbin/$bin" ]; then
        missing=1
    fi
done
if [ "$missing" = 0 ]; then
    echo "slurm/install: SLURM and munge already installed"
    exit 0
fi

if [ "$(id -u)" != 0 ]; then
    echo "slurm/install: must run as root (apt-get)" >&2
    exit 1
fi

# Keep dpkg from starting the packaged services on their default paths; the
# test cluster starts its own daemons with its own key, socket and pid files.
policy=/usr/sbin/policy-rc.d
created_policy=0
if [ ! -e "$policy" ]; then
    printf '#!/bin/sh\nexit 101\n' >"$policy"
    chmod 0755 "$policy"
    created_policy=1
fi
cleanup() { if [ "$created_policy" = 1 ]; then rm -f "$policy"; fi; }
trap cleanup EXIT

export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
echo "slurm/install: installed $(dpkg-query -W -f='${Version}' slurmctld) (slurm), $(dpkg-query -W -f='${Version}' munge) (munge)"
