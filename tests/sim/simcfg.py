"""Resolved configs for the sim tests: the embedded default and the CI subset."""

from __future__ import annotations

import copy
import functools

from coralplan.layout import REPO_ROOT
from coralplan.workflow import load_config, merge_config, validate_config


@functools.cache
def _load(ci: bool) -> dict:
    return load_config(REPO_ROOT / "config" / "ci.yaml" if ci else None)


def config(ci: bool = False, **sim_overrides) -> dict:
    cfg = copy.deepcopy(_load(ci))
    if sim_overrides:
        merge_config(cfg["sim"], copy.deepcopy(sim_overrides))
        validate_config(cfg)
    return cfg
