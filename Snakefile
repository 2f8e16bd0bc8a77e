# CoralPlan reproduction workflow. Thin on purpose: configuration and helpers
# live in workflow/common.smk, rules in workflow/rules/<stage>.smk, logic in the
# `coralplan` package. See README.md and config/README.md.


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/common.smk"


rule all:
    default_target: True
    input:
        all_targets,


include: "workflow/rules/data.smk"
include: "workflow/rules/planner.smk"
include: "workflow/rules/sim.smk"
include: "workflow/rules/hardware.smk"
include: "workflow/rules/scoring.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/assumptions.smk"
