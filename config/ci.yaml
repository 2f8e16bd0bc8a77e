# The small CI subset: used with `snakemake --configfile config/ci.yaml`.
# Overrides the embedded default (config/config.yaml) key by key.
data:
  generator:
    synthetic_counts: {healthy: 24, partial_bleaching: 24, severe_bleaching: 24, dead: 24}
    wild_complete_counts: {healthy: 2, partial_bleaching: 2, severe_bleaching: 1, dead: 1}
    wild_indeterminate: 2
    physical_views_per_target: 2
  split:
    per_class: 20

planner:
  # A couple of training steps on a smaller tiny base, one seed, one shuffle.
  tiny: {vocab_size: 512, hidden_size: 64, num_layers: 1, num_heads: 2, num_kv_heads: 1,
         intermediate_size: 128, vision_hidden_size: 32, vision_depth: 1, vision_heads: 2,
         vision_intermediate_size: 64}
  pretrain: {images: 24, texts: 48, epochs: 1, log_every: 1}
  seeds: [42]
  train: {max_steps: 2, log_every: 1}
  shuffle_seeds: [0]
  inference: {max_new_tokens: 48}
sim:
  # 1 target x 1 turbidity x 1 lighting x 3 primitives + 1 unlabelled, small
  # camera, short primitives: the whole sim stage in well under a minute.
  targets: [T1]
  turbidity: [clear]
  lighting: [ambient]
  camera: {width: 80, height: 60, rate_hz: 4.0}
  mapper:
    orbit: {speed_mps: 0.4}
    patch: {hold_s: 3.0}
    survey: {speed_mps: 0.6}
  episode: {tail_s: 0.5, idle_s: 3.0}
  unlabelled: {count: 1}

# Hardware CI subset: 1 target x 3 primitives x 1 repetition (short sim episodes above).
hardware:
  pairs: {targets: [T1], primitives: [orbit, patch, survey], repetitions: 1}

# Assumption sensitivity on the subset (`snakemake --configfile config/ci.yaml
# results/tables/assumptions.csv`): two keys, two values each (the config's own
# value reuses the executor-only cohort), 3 episodes per new value.
assumptions:
  entries:
    - {name: tether_pull, key: tether.pull_n, values: [1.0, 3.0], range: "0-3 N (see config.yaml)", rationale: CI check}
    - {name: nav_latency, key: navigation.latency_s, values: [0.03, 0.1], range: "10-100 ms (see config.yaml)", rationale: CI check}
