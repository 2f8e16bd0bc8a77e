"""A small default config for twin tests: keyword planner, small camera, short patch hold."""

from __future__ import annotations

import yaml

from coralplan.layout import REPO_ROOT
from coralplan.workflow import validate_config


def small_twin_config(repetitions: int) -> dict:
    """The default config with a cheap sim and `repetitions` T1 patch pairs."""
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        cfg = yaml.safe_load(fh)
    cfg["sim"].update(
        planners=[{"name": "keyword", "kind": "keyword"}],
        camera={"width": 80, "height": 60, "rate_hz": 4.0},
        mapper={"patch": {"hold_s": 2.0}},
        episode={"tail_s": 0.5, "idle_s": 2.0},
    )
    cfg["hardware"]["pairs"] = {
        "targets": ["T1"],
        "primitives": ["patch"],
        "repetitions": repetitions,
    }
    return validate_config(cfg)
