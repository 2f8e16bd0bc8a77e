"""Resolved configs for the sim tests: the embedded default and the CI subset."""

from __future__ import annotations

import copy
import functools

import yaml

from coralplan.paths import REPO_ROOT
from coralplan.workflow import validate_config


def _merge(base: dict, over: dict) -> dict:
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _merge(base[key], value)
        else:
            base[key] = value
    return base


@functools.cache
def _load(ci: bool) -> dict:
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        cfg = yaml.safe_load(fh)
    if ci:
        with open(REPO_ROOT / "config" / "ci.yaml", encoding="utf-8") as fh:
            _merge(cfg, yaml.safe_load(fh))
    return validate_config(cfg)


def config(ci: bool = False, **sim_overrides) -> dict:
    cfg = copy.deepcopy(_load(ci))
    if sim_overrides:
        _merge(cfg["sim"], copy.deepcopy(sim_overrides))
        validate_config(cfg)
    return cfg
