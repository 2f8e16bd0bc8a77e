# Shared helpers of the workflow: configuration validation, resource
# defaults and the target list of `rule all`. Input functions live here (lint
# wants no `def` in rule files) or in the `coralplan` package.

import importlib
import json
import os
import sys
from pathlib import Path

from snakemake.utils import min_version

from coralplan.workflow import (
    provenance_keys,
    refuse_unless,
    scoring_with,
    validate_config,
)

min_version("9.0")


# Validation raises before any job runs, naming the offending key; defaults
# from the schemas are filled in so rules can index config directly.
validate_config(config, Path(workflow.basedir) / "workflow")

THREADS = config["threads_per_job"]


envvars:
    "PATH",


# Jobs call `python -m coralplan...`: put the interpreter that runs Snakemake
# first on PATH, so a virtual environment works without being activated.
os.environ["PATH"] = os.pathsep.join(
    [str(Path(sys.executable).parent), os.environ["PATH"]]
)

# Stages whose `coralplan.<stage>.targets.final_targets(config)` feed `rule all`.
STAGES = ["data", "sim", "hardware", "planner", "report"]


def all_targets(wildcards):
    targets = []
    for stage in STAGES:
        stage_targets = importlib.import_module(f"coralplan.{stage}.targets")
        targets.extend(stage_targets.final_targets(config))
    return targets


# Job-scoped configuration: a job gets only the keys it reads, so a change
# elsewhere (a new scoring setting, say) does not rerun it through its params.
def scoring_job_json(config, *settings):
    """A scoring job's config: the named settings (default: the main one) and what
    its provenance stamp reads."""
    return json.dumps(
        {
            "scoring": scoring_with(config, *settings),
            **provenance_keys(config),
        },
        sort_keys=True,
    )
