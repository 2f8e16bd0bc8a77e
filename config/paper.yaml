# The paper-scale profile: used with `snakemake --configfile config/paper.yaml`
# (and, on a cluster, `--workflow-profile profiles/paper-slurm`). Overrides the
# embedded default key by key. Point data.release.root at a CoralVLM release to
# use the real records instead of the procedural generator.
data:
  source: procedural

planner:
  # A local Qwen2.5-VL-7B-Instruct folder (never downloaded); paper recipe.
  base: /models/Qwen2.5-VL-7B-Instruct # edit: your local folder
  # Numerics on the GPU (coralplan.runtime, the same for every profile): instead of
  # the CPU pin, torch.use_deterministic_algorithms(True, warn_only=True),
  # cudnn.deterministic = True, cudnn.benchmark = False and
  # CUBLAS_WORKSPACE_CONFIG=:4096:8. That repeats a run on the same GPU model,
  # driver, CUDA and library versions; bitwise identity across GPU models (or
  # drivers) is NOT promised: kernels and bf16 reductions differ. The CPU jobs
  # (simulation, scoring, tables) keep the AVX2 pin.
  compute: {device: cuda, dtype: bfloat16}
  train: {lr: 0.0001, epochs: 5, batch_size: 8}
  resources: {train_mem_mb: 64000, train_runtime: 720, predict_mem_mb: 32000, predict_runtime: 240}

# Hardware: the paper's 36 pairs (4 targets x 3 primitives x 3 repetitions). Point
# logs_dir at a folder of real pool logs (resources/hardware/README.md) to use them.
hardware:
  logs_dir: null
  pairs: {targets: [T1, T2, T3, T4], primitives: [orbit, patch, survey], repetitions: 3}

# Simulation: the full 144-episode suite as the default, with a larger camera
# (rendering dominates episode cost; the planner sees the same frame size as
# the default unless planner images are resized by the planner stage).
sim:
  camera: {width: 320, height: 240, rate_hz: 10.0}
