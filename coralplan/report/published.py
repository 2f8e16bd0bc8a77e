"""The paper's printed numbers and claims (resources/paper/published.yaml).

The YAML file is the only place a published number is typed. This module
loads and checks it, and rounds reproduced values the way the paper prints
them (half up, to the printed number of decimals).
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import yaml

from coralplan.layout import RESOURCES
from coralplan.tables import round_half_up as tables_round_half_up

PUBLISHED_PATH = RESOURCES / "paper" / "published.yaml"
_NUMBER_KEYS = {"id", "where", "value", "unit", "digits", "measure"}
_OPTIONAL_KEYS = {"sd", "k", "n", "counts_from", "note"}
_CLAIM_KEYS = {"id", "where", "claim", "check"}


class PublishedError(ValueError):
    """resources/paper/published.yaml is malformed (names the entry)."""


def load_published(path: str | Path | None = None) -> dict[str, Any]:
    """{'numbers': {id: entry}, 'claims': {id: entry}} in file order."""
    return _load_published(Path(path or PUBLISHED_PATH).resolve())


# libyaml's parser when PyYAML has it (the same safe constructor; ten times faster).
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@functools.cache  # one read a process, whichever name the path is given by
def _load_published(path: Path) -> dict[str, Any]:
    with open(path, encoding="utf-8") as fh:
        raw = yaml.load(fh, Loader=_SAFE_LOADER)  # noqa: S506 - a safe loader
    numbers: dict[str, dict] = {}
    for i, entry in enumerate(raw.get("numbers") or []):
        where = f"{path}: numbers[{i}] ({entry.get('id', '?')})"
        missing = _NUMBER_KEYS - entry.keys()
        unknown = entry.keys() - _NUMBER_KEYS - _OPTIONAL_KEYS
        if missing or unknown:
            raise PublishedError(f"{where}: missing {sorted(missing)}, unknown {sorted(unknown)}")
        # an unquoted comma in a YAML flow mapping silently splits a value
        if set(entry["where"]) - {"table", "row", "column", "split"}:
            raise PublishedError(f"{where}: unknown keys in 'where' {sorted(entry['where'])}")
        if entry["id"] in numbers:
            raise PublishedError(f"{where}: duplicate id")
        if ("k" in entry) != ("n" in entry):
            raise PublishedError(f"{where}: give both k and n or neither")
        stat = (entry["measure"] or {}).get("stat")
        # k/n of a Wilson bound are the counts of the proportion, not the bound.
        if (
            "k" in entry
            and entry["unit"] in ("percent", "pp")
            and not str(stat).startswith("wilson")
        ):
            printed = round_half_up(Fraction(entry["k"], entry["n"]) * 100, entry["digits"])
            if printed != format_value(entry["value"], entry["digits"]):
                raise PublishedError(f"{where}: {entry['k']}/{entry['n']} does not print as value")
        if entry["measure"] is None and "note" not in entry:
            raise PublishedError(f"{where}: an entry without a measure needs a note saying why")
        numbers[entry["id"]] = entry
    claims: dict[str, dict] = {}
    for i, entry in enumerate(raw.get("claims") or []):
        if set(entry) != _CLAIM_KEYS:
            raise PublishedError(f"{path}: claims[{i}] needs exactly {sorted(_CLAIM_KEYS)}")
        if entry["id"] in claims:
            raise PublishedError(f"{path}: claims[{i}]: duplicate id {entry['id']}")
        claims[entry["id"]] = entry
    return {"numbers": numbers, "claims": claims, "paper": raw.get("paper", "")}


def round_half_up(value: float | Fraction | int | None, digits: int) -> str:
    """`value` printed with `digits` decimals, halves rounded up (39/48 -> '81.3'), '--' if undefined.

    The rounding itself is the table writer's (`coralplan.tables.round_half_up`),
    so tables and the comparison round alike; exact fractions k/n are accepted.
    """
    if value is None or not math.isfinite(float(value)):
        return "--"
    return tables_round_half_up(float(value), digits)


def format_value(value: float | int, digits: int) -> str:
    """A published value as the paper prints it."""
    return round_half_up(value, digits)
