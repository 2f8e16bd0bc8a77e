$schema: "https://json-schema.org/draft/2020-12/schema"
description: Top level of the CoralPlan configuration. Each section has its own schema file.
type: object
additionalProperties: false
properties:
  threads_per_job:
    type: integer
    minimum: 1
    default: 1
    description: threads of the sim and hardware planner-inference jobs (sim_plans, hardware_plans)
  data: {type: object}
  planner: {type: object}
  sim: {type: object}
  hardware: {type: object}
  scoring: {type: object}
  report: {type: object}
  assumptions: {type: object}
required: [data, scoring]
