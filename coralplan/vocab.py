"""The fixed plan vocabulary (resources/vocab.yaml), loaded once."""

from __future__ import annotations

import functools
from pathlib import Path

import yaml

from coralplan.layout import RESOURCES

PLAN_SLOTS = ("primitive", "view", "priority", "task_type")


@functools.cache
def load_vocab(path: str | Path | None = None) -> dict[str, dict[str, dict]]:
    with open(path or RESOURCES / "vocab.yaml", encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def values(field: str) -> list[str]:
    """Canonical identifiers of one vocabulary field, in their fixed order."""
    return list(load_vocab()[field])


def label(field: str, value: str) -> str:
    return load_vocab()[field][value]["label"]


def supported_primitives() -> list[str]:
    return [p for p, spec in load_vocab()["primitive"].items() if spec.get("supported")]


HEALTH = tuple(values("health"))
PRIMITIVES = tuple(values("primitive"))
SUPPORTED_PRIMITIVES = tuple(supported_primitives())
