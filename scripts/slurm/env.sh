# Paths of the loopback test cluster, sourced by start.sh / stop.sh /
# ci_cluster_test.sh. Everything the daemons write lives under one state
# folder; only slurm.conf must sit at /etc/slurm/slurm.conf, because
# snakemake-executor-plugin-slurm 2.8.0 strips SLURM_CONF (with every other
# SLURM_* variable) before its inner srun, which then reads the default path.
SLURM_STATE_DIR="${CORALPLAN_SLURM_DIR:-/tmp/coralplan-slurm}"
SLURM_CONF_PATH=/etc/slurm/slurm.conf
# Marks a slurm.conf as ours: start.sh never overwrites and stop.sh never
# removes a slurm.conf without it.
SLURM_CONF_MARKER="# coralplan loopback test cluster (scripts/slurm/start.sh)"
MUNGE_DIR="$SLURM_STATE_DIR/munge"
MUNGE_KEY="$MUNGE_DIR/munge.key"
MUNGE_SOCKET="$MUNGE_DIR/munge.socket"
MUNGE_PID="$SLURM_STATE_DIR/munged.pid"
SLURMCTLD_PID="$SLURM_STATE_DIR/slurmctld.pid"
SLURMD_PID="$SLURM_STATE_DIR/slurmd.pid"
SLURM_LOG_DIR="$SLURM_STATE_DIR/log"
SLURM_NODE=localhost
SLURM_PARTITION=debug
