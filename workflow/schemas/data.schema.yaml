$schema: "https://json-schema.org/draft/2020-12/schema"
description: The CoralVLM data stage (records, wild screening, balanced splits, dHash).
type: object
additionalProperties: false
definitions:
  health_counts:
    type: object
    additionalProperties: false
    required: [healthy, partial_bleaching, severe_bleaching, dead]
    properties:
      healthy: {type: integer, minimum: 0}
      partial_bleaching: {type: integer, minimum: 0}
      severe_bleaching: {type: integer, minimum: 0}
      dead: {type: integer, minimum: 0}
  primitive_mix:
    type: object
    additionalProperties: false
    required: [orbit, patch, survey, top_view]
    properties:
      orbit: {type: number, minimum: 0}
      patch: {type: number, minimum: 0}
      survey: {type: number, minimum: 0}
      top_view: {type: number, minimum: 0}
properties:
  source:
    description: procedural (embedded generator) or release (a folder with a manifest and images)
    enum: [procedural, release]
    default: procedural
  release:
    type: object
    additionalProperties: false
    default: {root: null, manifest: manifest.jsonl}
    properties:
      root:
        description: folder of a CoralVLM release; required when source is release
        type: [string, "null"]
        default: null
      manifest:
        description: manifest file relative to root (.jsonl, .csv or .parquet)
        type: string
        default: manifest.jsonl
  generator:
    type: object
    additionalProperties: false
    default: {}
    properties:
      seed: {type: integer, default: 2025, description: seed of the procedural generator}
      image_size: {type: integer, minimum: 16, maximum: 1024, default: 112, description: rendered image side in pixels}
      synthetic_counts:
        $ref: "#/definitions/health_counts"
        default: {healthy: 460, partial_bleaching: 928, severe_bleaching: 494, dead: 596}
      wild_complete_counts:
        $ref: "#/definitions/health_counts"
        default: {healthy: 40, partial_bleaching: 36, severe_bleaching: 2, dead: 9}
      wild_indeterminate: {type: integer, minimum: 0, default: 13}
      physical_views_per_target: {type: integer, minimum: 0, default: 24}
      primitive_mix:
        $ref: "#/definitions/primitive_mix"
        default: {orbit: 0.26, patch: 0.17, survey: 0.31, top_view: 0.26}
      wild_primitive_mix:
        $ref: "#/definitions/primitive_mix"
        default: {orbit: 0.06, patch: 0.05, survey: 0.84, top_view: 0.05}
  split:
    type: object
    additionalProperties: false
    default: {}
    properties:
      seed: {type: integer, default: 42, description: seed of the balanced subset and the stratified split}
      per_class: {type: integer, minimum: 1, default: 448, description: records per health class in the balanced subset}
      fractions:
        type: object
        additionalProperties: false
        required: [train, val, test]
        default: {train: 0.8, val: 0.1, test: 0.1}
        properties:
          train: {type: number, exclusiveMinimum: 0, maximum: 1}
          val: {type: number, minimum: 0, maximum: 1}
          test: {type: number, exclusiveMinimum: 0, maximum: 1}
  dhash:
    type: object
    additionalProperties: false
    default: {}
    properties:
      hash_size: {type: integer, enum: [8], default: 8, description: 8 gives the 64-bit dHash}
      near_duplicate_max_distance: {type: integer, minimum: 0, maximum: 64, default: 5}
      fail_on_near_duplicate: {type: boolean, default: false, description: a near-duplicate train/val-test pair fails the run}
