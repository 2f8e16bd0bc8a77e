# Paper-scale SLURM profile (snakemake-executor-plugin-slurm 2.8.0):
#
#   snakemake --workflow-profile profiles/paper-slurm --configfile config/paper.yaml
#
# GPU numerics: deterministic kernels, no bitwise promise across GPU models
# (config/paper.yaml, README "Did my run reproduce?"); use gres "gpu:<type>:1"
# to keep one model. Self-contained (replaces profiles/default, like profiles/slurm). Every rule
# that loads the Qwen2.5-VL-7B planner asks for one GPU here; all other rules
# keep the threads, mem_mb and runtime they declare (or default-resources
# below gives them). Fill in what is marked
# SITE (README.md, "Running on a SLURM cluster").
executor: slurm
jobs: 200
local-cores: 1
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
latency-wait: 60
# Status command: auto-detected (sacct where accounting runs). Without
# accounting: `slurm-status-command: squeue` (MinJobAge >= 120 s).
# slurm-status-command: squeue
slurm-keep-successful-logs: true

default-resources:
  # SITE: the CPU partition and the account.
  # slurm_partition: "<cpu partition>"
  # slurm_account: "<account>"
  # What a rule without a `resources:` block asks for: as in profiles/default
  # (larger values are fine, smaller ones would starve those rules).
  mem_mb: 1000
  runtime: 5

# The planner-loading rules: training (planner_train, 12-h limit and 64 GB from
# planner.resources in config/paper.yaml), inference (planner_predict_full,
# planner_predict; 4 h, 32 GB) and the two batched planning passes, over the
# simulation suite (sim_plans) and over the 36 hardware pairs (hardware_plans),
# the linear probes, which run the base's vision tower over the splits
# (planner_probes), and the diagnostics' held-out phrasings (planner_diagnostics).
# Episode, twin and merge jobs only read the plans: CPU, as declared.
# Qwen2.5-VL-7B has about 8 B parameters, ~17 GB of weights in bf16; LoRA training at batch 8 adds
# activations on top (not measured here: a 40 GB card may need a smaller
# planner.train.batch_size, an 80 GB card leaves room).
# `gres: "gpu:1"` -> sbatch --gres=gpu:1 (use "gpu:<type>:1" to pin a model);
# `gpu: 1` + `gpu_model: "<type>"` -> --gpus=<type>:1 is the alternative.
# Do NOT put --gres/--gpus in slurm_extra: the plugin refuses it.
set-resources:
  planner_train:
    gres: "gpu:1"
    # slurm_partition: "<gpu partition>"   # SITE
  planner_predict_full:
    gres: "gpu:1"
    # slurm_partition: "<gpu partition>"   # SITE
  planner_predict:
    gres: "gpu:1"
    # slurm_partition: "<gpu partition>"   # SITE
  sim_plans:
    gres: "gpu:1"
    mem_mb: 32000
    runtime: 240
    # slurm_partition: "<gpu partition>"   # SITE
  hardware_plans:
    gres: "gpu:1"
    mem_mb: 32000
    runtime: 120
    # slurm_partition: "<gpu partition>"   # SITE
  planner_probes:
    gres: "gpu:1"
    mem_mb: 32000
    runtime: 120
    # slurm_partition: "<gpu partition>"   # SITE
  planner_diagnostics:
    gres: "gpu:1"
    mem_mb: 32000
    runtime: 120
    # slurm_partition: "<gpu partition>"   # SITE
