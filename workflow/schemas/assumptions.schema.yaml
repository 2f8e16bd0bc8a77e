$schema: "https://json-schema.org/draft/2020-12/schema"
description: "Assumption sensitivity beyond the paper (results/tables/assumptions.*, not part of the default target): each entry reruns the executor-only (reference) cohort with one sim key set to each of its values."
type: object
additionalProperties: false
properties:
  decides_pp:
    type: number
    exclusiveMinimum: 0
    default: 10.0
    description: "an assumption decides a Table II group (or a Table III setting's overall completion) when its completion ranges over more than this many percentage points across the assumption's values"
  entries:
    type: array
    default: []
    description: "one assumption each; every value is one executor-only cohort of the whole factorial suite"
    items:
      type: object
      additionalProperties: false
      required: [name, key, values, range, rationale]
      properties:
        name: {type: string, pattern: "^[A-Za-z0-9_]+$", description: "the assumption's name (a folder under results/sim/assumptions/)"}
        key: {type: string, pattern: "^[A-Za-z_][A-Za-z0-9_]*([.][A-Za-z_][A-Za-z0-9_]*)*$", description: "dotted path of the sim key it sets (under sim, e.g. tether.pull_n); it must exist in the sim config and may not be a suite key (targets, turbidity, lighting, primitives, unlabelled, task_texts, planners, sensitivity)"}
        values:
          type: array
          minItems: 2
          items:
            anyOf:
              - {type: [number, boolean]}
              - {type: array, items: {type: number}}
          description: "values across the plausible range (three or more in the default config); each must give a valid sim config; a value equal to the config's reuses the executor-only cohort of the default run"
        range: {type: string, description: "the plausible range and where it comes from (a source or an ASSUMPTION with its reasoning)"}
        rationale: {type: string, description: "why this assumption may decide an outcome"}
