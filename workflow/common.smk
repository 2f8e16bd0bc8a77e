# Shared helpers of the workflow: configuration validation, resource
# defaults and the target list of `rule all`. Input functions live here (lint
# wants no `def` in rule files) or in the `coralplan` package.

import importlib

from snakemake.utils import min_version, validate

from coralplan.workflow import config_hash, validate_config

min_version("9.0")


# Validation raises before any job runs, naming the offending key; defaults
# from the schemas are filled in so rules can index config directly.
validate_config(config, workflow.basedir)

CONFIG_HASH = config_hash(config)
THREADS = config["threads_per_job"]
PY = "python -m"

# Stages whose `coralplan.<stage>.targets.final_targets(config)` feed `rule all`.
STAGES = ["data"]


def all_targets(wildcards):
    targets = []
    for stage in STAGES:
        module = importlib.import_module(f"coralplan.{stage}.targets")
        targets.extend(module.final_targets(config))
    return targets
