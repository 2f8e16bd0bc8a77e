# Embedded default: procedural CoralVLM data, the tiny Qwen2.5-VL base, the
# MuJoCo pool and an emulated pool twin for hardware. Every key is documented
# in config/README.md and validated against workflow/schemas/ when the
# Snakefile is parsed.

# Threads of the sim and hardware stages' planner-inference jobs (sim_plans,
# hardware_plans); every other job of those stages runs one thread. 1: on two
# cores a 2-thread job holds the whole machine, so the executor-only cohort's
# plans waited for one (measured 2026-12-17, docs/running.md).
threads_per_job: 1

data:
  source: procedural # procedural | release
  release:
    root: null # folder holding the manifest and images (source: release)
    manifest: manifest.jsonl # relative to root: .jsonl, .csv or .parquet
  generator:
    seed: 2025
    image_size: 112
    synthetic_counts:
      healthy: 460
      partial_bleaching: 928
      severe_bleaching: 494
      dead: 596
    wild_complete_counts:
      healthy: 40
      partial_bleaching: 36
      severe_bleaching: 2
      dead: 9
    wild_indeterminate: 13
    physical_views_per_target: 24
    # Share of each primitive among generated synthetic records.
    primitive_mix:
      orbit: 0.26
      patch: 0.17
      survey: 0.31
      top_view: 0.26
    # The wild split is class-concentrated, as in the paper.
    wild_primitive_mix:
      orbit: 0.06
      patch: 0.05
      survey: 0.84
      top_view: 0.05
  split:
    seed: 42
    per_class: 448
    fractions:
      train: 0.8
      val: 0.1
      test: 0.1
  dhash:
    hash_size: 8
    near_duplicate_max_distance: 5
    fail_on_near_duplicate: false

scoring:
  iou_threshold: 0.5
  keeping_threshold: 0.8
  orbit_min_span_deg: 150.0
  patch_standoff_m: 0.30
  # Named acceptance settings for patch and survey (Table III). `main_setting`
  # names the one used for Tables II and IV.
  main_setting: Main
  settings:
    Main: {patch_min_fraction: 0.80, patch_tolerance_m: 0.05, survey_min_span_m: 3.50}
    Mild: {patch_min_fraction: 0.90, patch_tolerance_m: 0.04, survey_min_span_m: 3.70}
    Medium: {patch_min_fraction: 0.90, patch_tolerance_m: 0.03, survey_min_span_m: 3.80}
    Strict: {patch_min_fraction: 0.95, patch_tolerance_m: 0.02, survey_min_span_m: 4.00}

# Simulation: the MuJoCo pool, the shared motion interface and the factorial
# suite (targets x turbidity x lighting x reference primitives = 144 episodes,
# plus unlabelled recordings). Unlisted keys take the defaults of
# workflow/schemas/sim.schema.yaml (all documented in config/README.md).
sim:
  seed: 7
  pool: {length_m: 10.0, width_m: 6.0, depth_m: 2.0}
  # A deck-side row of colonies, as a team sets one up in a 10 m x 6 m test
  # pool (fixed from this reasoning before any table was read): the colonies
  # are lowered in from the long deck side (y = -3 m), where the tether and the
  # operators are, so each sits within pole reach of that wall, at 1.0-2.2 m
  # from it (spread on purpose: a tank test varies the geometry per colony);
  # all stay inside the central ~7 m x 4 m that wall-mounted motion-capture
  # cameras cover well (|x| <= 3.5 m, |y| <= 2 m); neighbours are 1.9-2.0 m
  # apart centre to centre, the least that lets the vehicle hold the 1.0 m orbit
  # standoff around one colony (its centre ~1.17 m out, hull half-diagonal
  # 0.31 m) and still clear the next colony's footprint (~0.23 m) by ~0.2 m
  # (reasoned with the standard frame; the Heavy's 0.575 m width makes the
  # half-diagonal 0.39 m, which cuts some orbits: docs/vehicle_model.md);
  # the spacing is irregular, not a grid, and yaws are arbitrary, as placed.
  layout:
    id: pool-b
    rationale: >-
      deck-side row in a 10 x 6 m pool: lowered in from the y = -3 m deck wall,
      1.0-2.2 m from it, inside the motion-capture volume, neighbours 1.9-2.0 m
      apart so an orbit at 1.0 m standoff around one clears the next
    targets:
      T1: [-2.6, -2.0, 15.0]
      T2: [-0.7, -1.4, -40.0]
      T3: [1.2, -1.7, 70.0]
      T4: [3.0, -0.8, 135.0]
  # BlueROV2 Heavy from von Benzon et al. (2022); every value and its source in
  # docs/vehicle_model.md. The controller has its own nominal model (controller.nominal).
  vehicle:
    mass_kg: 13.5
    inertia_kgm2: [0.26, 0.23, 0.37]
    added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]
    damping_linear: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]
    damping_quadratic: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]
    displaced_volume_m3: 0.0134
    cob_above_com_m: 0.01
    supply_voltage_v: 12.0
    thruster_tau_s: 0.076
  # Navigation in the loop: the pool's motion capture (marked values are assumptions).
  navigation: {rate_hz: 100.0, latency_s: 0.03, pos_sd_m: 0.0005, rot_sd_deg: 0.15,
               dropout_per_s: 0.1, dropout_s: [0.02, 0.3]}
  current: {mean_mps: [0.0, 0.0, 0.0], mu_per_s: 0.05, noise_amp_mps: 0.002, limit_mps: 0.03}
  # The tether's pull is an ASSUMPTION (no published figure): see benchmarks/sim.py --tether-sweep.
  # Anchored on the deck side (y = -3 m), where the layout puts operators and tether.
  tether: {enabled: true, anchor_m: [0.0, -3.0, 2.0], pull_n: 1.0}
  # Mission runner and controller: every value's reasoning in docs/vehicle_model.md.
  mission:
    tracking_tolerance_m: 0.10
    acceptance_radius_m: 0.05
    heading_tolerance_deg: 10.0
    budget_factor: 2.0
    budget_margin_s: 5.0
  controller:
    bandwidth_hz: 0.17 # the controller bandwidth (45 deg phase-margin rule)
    damping: 1.0
    reference: {accel_mps2: 0.2, jerk_mps3: 0.4}
  camera: {width: 160, height: 120, fovy_deg: 64.0, rate_hz: 5.0, tilt_deg: 20.0}
  targets: [T1, T2, T3, T4]
  turbidity: [clear, low, medium, high]
  lighting: [ambient, headlight, lamps]
  primitives: [orbit, patch, survey]
  mapper:
    orbit: {standoff_m: 1.0, arc_deg: 180.0, speed_mps: 0.2}
    patch: {standoff_m: 0.30, hold_s: 10.0}
    survey: {length_m: 4.4, speed_mps: 0.3, lateral_offset_m: 0.9, height_m: 0.6}
  unlabelled: {count: 3}
  # Planners whose predictions are executed; the first is the default (Tables
  # II and III). Add e.g. {name: keyword, kind: keyword} for its own Table II.
  # `reference` is the executor-only cohort: every episode executes its
  # reference primitive (Table II: results/tables/execution_reference.*).
  planners:
    - {name: coralplan_seed42, kind: adapter, setting: full, seed: 42}
    - {name: reference, kind: reference}

# Assumption sensitivity (beyond the paper; not in the default target):
# `snakemake results/tables/assumptions.csv` reruns the executor-only suite
# (144 episodes) once per value below with that one sim key set, the rest as
# configured; a value equal to the config's reuses the default run's cohort. Each
# entry: the dotted sim key, three or more values across the plausible range, where
# the range comes from. Cost: see README.md ("Assumption sensitivity").
assumptions:
  decides_pp: 10.0
  entries:
    - name: tether_pull
      key: tether.pull_n
      values: [0.0, 1.0, 3.0]
      range: "0-3 N, ASSUMPTION: a slack, neutrally buoyant Fathom tether pulls ~0; a handler keeping it taut from the deck a few newtons (no published figure; benchmarks/sim.py --tether-sweep)"
      rationale: the pull is constant in size and points at the anchor, so it decides which approaches it helps or hinders
    - name: tether_anchor
      key: tether.anchor_m
      values: [[0.0, -3.0, 2.0], [-3.0, -3.0, 2.0], [-5.0, 0.0, 2.0]]
      range: "ASSUMPTION: where the tether leaves the deck: mid deck side (config), the deck side near T1, the end wall (x = -5 m, the earlier default)"
      rationale: the anchor sets the pull's direction on every approach and hold
    - name: tether_length
      key: tether.length_m
      values: [4.5, 6.5, 9.0]
      range: "4.5-9 m paid out, ASSUMPTION: from shorter than the work area's 5.3 m reach from the anchor (the line goes taut and its stop binds) through the config's 6.5 m to generous slack (drag grows with length)"
      rationale: a short line stops the vehicle short of far waypoints, a long one adds drag
    - name: current_mean
      key: current.mean_mps
      values: [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.03, 0.0, 0.0]]
      range: "0-3 cm/s along the colony row: indoor pool circulation (shared/notes: about 3 cm/s); the config assumes none"
      rationale: a steady current loads the integrator as the tether does
    - name: approach_speed
      key: mapper.approach_speed_mps
      values: [0.15, 0.25, 0.4]
      range: "0.15-0.4 m/s, ASSUMPTION: a cautious approach near a colony up to a usual BlueROV2 cruising speed"
      rationale: a faster approach lags more and winds the integral up before the hold
    - name: orbit_arc
      key: mapper.orbit.arc_deg
      values: [165.0, 180.0, 210.0]
      range: "165-210 deg commanded, ASSUMPTION: the margin an operator commands over the 150 deg criterion"
      rationale: orbit passes are decided by the commanded arc less the wall cut and the unscored transient
    - name: survey_length
      key: mapper.survey.length_m
      values: [3.8, 4.4, 5.0]
      range: "3.8-5.0 m commanded, ASSUMPTION: around the 3.5-4.0 m span criteria of Table III in a 10 m pool"
      rationale: the measured span follows the commanded length, so it decides Table III's survey rows
    - name: controller_bandwidth
      key: controller.bandwidth_hz
      values: [0.1, 0.17, 0.3]
      range: "0.1-0.3 Hz closed-loop position bandwidth, ASSUMPTION: from well below the design value (0.17 Hz, the largest that keeps a 45 deg phase margin on sway) to where the phase margin falls to about 25 deg (docs/vehicle_model.md, benchmarks/controller.py)"
      rationale: the bandwidth sets the lag on the approach and the hold error under the tether and current
    - name: nav_latency
      key: navigation.latency_s
      values: [0.01, 0.03, 0.1]
      range: "10-100 ms capture to controller, ASSUMPTION: motion capture and wired network (10 ms) up to a loaded middleware or serial link (100 ms)"
      rationale: latency erodes the phase margin of the position loop

# Hardware: the 36 matched simulation-hardware pairs (Table IV). With logs_dir
# null an emulated pool twin writes the logs; its results are labelled
# "emulated hardware (pool twin)" everywhere, never as a physical ROV.
hardware:
  logs_dir: null # folder of real pool logs (resources/hardware/README.md)
  planner: null # a sim.planners name; null = the default planner
  turbidity: clear
  lighting: ambient
  pairs: {targets: [T1, T2, T3, T4], primitives: [orbit, patch, survey], repetitions: 3, seed: 7}
  sync: {tolerance_s: 0.010, max_spread_s: 0.005}
  # A recording whose mocap streams span less of its frames, or with fewer valid
  # post-transient frames, stops the merge (never scored as a failed trial).
  merge: {min_stream_coverage: 0.9, min_valid_fraction: 0.5}
  # Recordings in logs_dir may be ROS 2 bags: which topic carries what.
  bag:
    topics:
      camera: /camera/image_raw/compressed # Image or CompressedImage
      camera_info: /camera/camera_info
      tf_static: /tf_static
      vehicle_pose: "/mocap/<rigid_body>/pose" # <rigid_body>: episode.json's name
      target_pose: "/mocap/<rigid_body>/pose"
      planner_output: /coralplan/planner_output
      sync: /sync/strobe # TimeReference events
    vehicle_frame: base_link
  twin: {format: folder} # folder | bag: how the twin writes its recordings

planner:
  # 'tiny' builds a small Qwen2.5-VL and pretrains it (rules planner_pretrain_data,
  # planner_pretrain); the paper profile points this at a local
  # Qwen2.5-VL-7B-Instruct folder (it must hold config.json).
  base: tiny
  tiny:
    seed: 0
    vocab_size: 1024
    hidden_size: 128
    num_layers: 2
    num_heads: 4
    num_kv_heads: 2
    intermediate_size: 256
    vision_hidden_size: 64
    vision_depth: 2
    vision_heads: 4
    vision_intermediate_size: 128
    image_size: 112
    initializer_range: 0.1 # 0.02 does not learn under LoRA alone
  # Pretraining of the tiny base on a corpus of its own (captioned renders from
  # its own seed, inspection text from resources/pretrain/lexicon.yaml; no
  # CoralVLM record). Budget: 4 minutes of job time for the stage. vision_epochs
  # 15 was chosen on the VALIDATION split over 6, 10, 15 and 25
  # (benchmarks/vision_probe.py, config/README.md). lr is an assumption (a
  # common value for small transformers trained from scratch).
  pretrain:
    seed: 4242
    images: 800
    texts: 2400
    pool_share: 0.2
    vision_epochs: 15
    vision_lr: 0.002
    # Health, the plan slot read from the image alone, weighs 6 of the vision stage's
    # loss terms (the others 1); chosen on train-CV over 1, 3, 6 and 12 (config/README.md).
    attribute_weights: {health: 6}
    epochs: 5
    lr: 0.002
    batch_size: 16
    log_every: 50
    threads: 1
  # Threads per planner job: two 1-thread jobs side by side train ~1.6x faster
  # than one 2-thread job on 2 cores (the tiny base's matrices are small).
  threads: 1
  seeds: [42, 43, 44]
  settings: [full, instruction_only, image_only]
  lora: {r: 16, alpha: 32, dropout: 0.0}
  # Tiny profile: lr 3e-3, re-measured on the pretrained base with the tokenizer
  # that drops whitespace (benchmarks/planner_lr_sweep.py, seed 42 full model,
  # 5 epochs, scored on the VALIDATION split, 2026-12-17): val Prim / Exact /
  # Plan-F1 = 49.4/21.7/42.3 at 3e-4, 71.7/33.9/63.6 at 1e-3, 79.4/48.3/71.3 at
  # 3e-3, 37.8/7.2/17.3 at 1e-2 (2026-12-15, the earlier base: best also 3e-3).
  # The paper's 5 epochs (2 left the random-init base undertrained); paper: 1e-4, 5.
  train: {lr: 0.003, epochs: 5, batch_size: 8, max_steps: null, log_every: 20}
  compute: {device: auto, dtype: float32}
  constrained: true
  inference: {batch_size: 32, max_new_tokens: 64}
  eval_splits: [test, wild]
  shuffle_seeds: [0, 1, 2]
  counterfactual: {split: test, seed: 7}
  resources: {train_mem_mb: 3000, train_runtime: 60, predict_mem_mb: 3000, predict_runtime: 60}

report:
  # Stages whose outputs the comparison and figures read.
  stages: [data, planner, sim, hardware]
  figures: [orbit_sweep, trajectories, kc_panel, sensitivity, completion_by_condition, confusion_seed42,
            failures]
  dpi: 200
  sim_planner: null # null: the default sim planner (first of sim.planners)
  paired_scores: results/hardware/paired_scores.parquet
  pair_key: pair_id
  orbit_sweep: {episode_id: null}
  trajectories: {planner: null, episode_ids: null}
  confusion: {model: full-seed42, splits: [test, wild]}
