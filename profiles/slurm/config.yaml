# SLURM site template for snakemake-executor-plugin-slurm 2.8.0.
#
#   snakemake --workflow-profile profiles/slurm [--configfile config/ci.yaml]
#
# `--workflow-profile` replaces profiles/default (same run behaviour is
# repeated below). Every rule declares its threads; mem_mb and runtime
# (minutes) come from its `resources:` block or from default-resources below.
# The plugin turns them into --cpus-per-task, --mem and -t.
# What your site must fill in is marked SITE; see "Running on a SLURM cluster"
# in README.md.
executor: slurm
# Jobs queued or running at once on the cluster.
jobs: 100
# Rules listed in `localrules` (tiny aggregation steps) run on the submitting
# host with at most this many cores.
local-cores: 1
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
# Shared file systems can show a finished job's outputs late.
latency-wait: 60
# Leave the status command to auto-detection (sacct where accounting runs).
# A cluster without accounting needs `slurm-status-command: squeue` and a
# MinJobAge of at least 3x slurm-init-seconds-before-status-checks.
# slurm-status-command: squeue
slurm-keep-successful-logs: true

default-resources:
  # SITE: the partition and account every job is submitted to. Without them
  # the plugin uses the partition sinfo marks as default and tries to guess
  # an account (or pass `slurm-no-account: true` where none is needed).
  # slurm_partition: "<partition>"
  # slurm_account: "<account>"
  # What a rule without a `resources:` block asks for: as in profiles/default
  # (larger values are fine, smaller ones would starve those rules).
  mem_mb: 1000
  runtime: 5

# SITE: GPU requests. The default config (tiny planner) needs no GPU; the
# paper-scale profile (profiles/paper-slurm) asks for one in the planner
# rules. Resource keys the plugin understands: `gres: "gpu:1"` (or
# "gpu:<model>:1") -> --gres, `gpu: 1` with optional `gpu_model: "a100"`
# -> --gpus, `cpus_per_gpu`, `constraint`, `slurm_partition`. `slurm_extra`
# must NOT carry --gres/--gpus/--mem/--time/-p/-A (the plugin refuses them).
# set-resources:
#   <rule>:
#     slurm_partition: "<gpu partition>"
#     gres: "gpu:1"
