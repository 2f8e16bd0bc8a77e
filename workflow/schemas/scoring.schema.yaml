$schema: "https://json-schema.org/draft/2020-12/schema"
description: Episode scoring criteria (shared by simulation and hardware) and the named sensitivity settings.
type: object
additionalProperties: false
properties:
  iou_threshold: {type: number, minimum: 0, maximum: 1, default: 0.5, description: a frame keeps the target when IoU >= this}
  keeping_threshold: {type: number, minimum: 0, maximum: 1, default: 0.8, description: target keeping passes when K >= this}
  orbit_min_span_deg: {type: number, minimum: 0, default: 150.0, description: orbit coverage needs an azimuth span >= this}
  patch_standoff_m: {type: number, exclusiveMinimum: 0, default: 0.30, description: patch target standoff d_p*}
  main_setting: {type: string, default: Main, description: the setting of Tables II and IV}
  settings:
    description: named patch/survey thresholds; each adds only rescoring and table jobs
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_-]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [patch_min_fraction, patch_tolerance_m, survey_min_span_m]
      properties:
        patch_min_fraction: {type: number, minimum: 0, maximum: 1}
        patch_tolerance_m: {type: number, minimum: 0}
        survey_min_span_m: {type: number, minimum: 0}
required: [settings]
