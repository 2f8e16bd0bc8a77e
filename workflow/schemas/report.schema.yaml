$schema: "https://json-schema.org/draft/2020-12/schema"
description: The report stage (figures, the comparison with the published paper, snakemake --report).
type: object
additionalProperties: false
properties:
  stages:
    type: array
    items: {type: string, enum: [data, planner, sim, hardware]}
    default: [data, planner, sim, hardware]
    description: stages whose outputs the comparison and the figures read (each only while its config section is present and enabled)
  figures:
    type: array
    items: {type: string, enum: [orbit_sweep, trajectories, kc_panel, sensitivity, completion_by_condition, confusion_seed42, failures]}
    default: [orbit_sweep, trajectories, kc_panel, sensitivity, completion_by_condition, confusion_seed42, failures]
    description: figures to build under results/figures/ (PNG + PDF each)
  dpi:
    type: integer
    minimum: 50
    default: 200
    description: resolution of the PNG figures
  sim_planner:
    type: [string, "null"]
    pattern: "^[A-Za-z0-9_-]+$"
    default: null
    description: sim planner (a sim.planners name) whose factorial episodes and scores the figures and the comparison read; null = the default planner (the first of sim.planners, the seed-42 CoralPlan checkpoint)
  paired_scores:
    type: string
    default: results/hardware/paired_scores.parquet
    description: the hardware stage's per-pair scores (sim_*/hw_* columns), read for Table IV numbers and the K/C panel
  pair_key:
    type: string
    default: pair_id
    description: column identifying a simulation-hardware pair in the paired scores
  trajectories:
    type: object
    additionalProperties: false
    default: {}
    properties:
      planner:
        type: [string, "null"]
        default: null
        description: "sim planner whose episodes the trajectories figure draws; null = the executor-only cohort (first sim planner of kind reference) if there is one, else report.sim_planner"
      episode_ids:
        type: [array, "null"]
        items: {type: string}
        minItems: 1
        default: null
        description: "episodes of report.trajectories.planner drawn top-down in results/figures/trajectories.png; null = by rule: for each executed primitive, the episode with the smallest coverage measure (ties: smaller id)"
  failures:
    type: object
    additionalProperties: false
    default: {}
    properties:
      planners:
        type: [array, "null"]
        items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
        minItems: 1
        default: null
        description: "sim planners whose failed episodes results/figures/failures.png draws from; null = the executor-only cohort (first sim planner of kind reference) and report.sim_planner"
      per_kind:
        type: integer
        minimum: 1
        maximum: 4
        default: 2
        description: "failed episodes drawn per failure kind (keeping, sweep, hold, span, non-executable), picked by rule evenly from the worst to the nearest miss"
  orbit_sweep:
    type: object
    additionalProperties: false
    default: {}
    properties:
      episode_id:
        type: [string, "null"]
        default: null
        description: episode shown in the orbit-sweep figure; null picks by rule (an executed orbit that keeps the target with the sweep closest below the criterion, else the smallest sweep)
  confusion:
    type: object
    additionalProperties: false
    default: {}
    properties:
      model:
        type: string
        default: full-seed42
        description: prediction folder (results/planner/predictions/<model>/) of the confusion-matrix figure; the seed-42 CoralPlan adapter
      splits:
        type: array
        items: {type: string}
        minItems: 1
        default: [test, wild]
        description: splits drawn, one panel each
