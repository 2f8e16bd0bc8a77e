"""The CoralPlan output parser, exactly as the paper's "Output Parsing" section.

Order of attempts: (1) a fenced JSON block (```json ... ``` or ``` ... ```),
(2) else the first bare JSON object in the text, (3) else per-field regular
expressions over the whole text. Values (and slot names) are normalised with
the fixed synonym map `resources/planner/synonyms.yaml`. A plan is accepted
when at least three of the four slots are recovered, where a slot counts as
recovered only when its value is in the map: the value as extracted, after
case-folding and trimming surrounding whitespace only (`fold_value`), must be
listed there ("Top-View" matches the entry "top-view", not "top view"); an
unknown value is as good as a missing one and is never guessed. Execution additionally
requires a supported primitive; an unsupported primitive (top-view) or an
unknown one is never remapped, the plan is simply non-executable.

`parse_plan` never raises, whatever the text (fuzzed in tests/planner). What
its catch-all catches is counted in `CAUGHT` and logged: an exception there is
a parser bug, never a plan the model failed to write (the tests assert that
nothing is caught).
"""

from __future__ import annotations

import collections
import functools
import json
import logging
import re
from dataclasses import asdict, dataclass
from typing import Any

import yaml

from coralplan import vocab
from coralplan.layout import RESOURCES

SYNONYMS_PATH = RESOURCES / "planner" / "synonyms.yaml"
MIN_ACCEPTED_FIELDS = 3
# Bound the work on pathological inputs (the parser must never hang either).
MAX_TEXT_CHARS = 20_000
# Exceptions the catch-all of `parse_plan` caught, by type name (see the module doc).
CAUGHT: collections.Counter[str] = collections.Counter()
_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ParsedPlan:
    primitive: str | None
    view: str | None
    priority: str | None
    task_type: str | None
    n_fields: int
    accepted: bool
    executable: bool
    method: str  # "fenced", "bare", "regex" or "none": which attempt produced the fields

    def slots(self) -> dict[str, str | None]:
        return {slot: getattr(self, slot) for slot in vocab.PLAN_SLOTS}

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def normalise_token(text: Any) -> str:
    """Lower-case; every run of non-alphanumerics -> one space; strip. Used for slot
    names (JSON keys, regex labels) and the keyword rules, never for values."""
    return re.sub(r"[^0-9a-z]+", " ", str(text).lower()).strip()


def fold_value(text: Any) -> str:
    """What the synonym map is looked up with: the value case-folded, ends trimmed."""
    return str(text).casefold().strip()


@functools.cache
def load_synonyms(path: str | None = None) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """(key map, per-slot value map), both from normalised text to canonical ids."""
    with open(path or SYNONYMS_PATH, encoding="utf-8") as fh:
        raw = yaml.safe_load(fh)
    keys: dict[str, str] = {}
    for slot in vocab.PLAN_SLOTS:
        for name in [slot, *raw["keys"].get(slot, [])]:
            keys[normalise_token(name)] = slot
    values: dict[str, dict[str, str]] = {}
    for slot in vocab.PLAN_SLOTS:
        table: dict[str, str] = {}
        spec = raw["values"].get(slot, {})
        unknown = set(spec) - set(vocab.values(slot))
        if unknown:
            raise ValueError(
                f"{path or SYNONYMS_PATH}: values.{slot} names {sorted(unknown)}, "
                f"not in the vocabulary {vocab.values(slot)}"
            )
        for canonical in vocab.values(slot):
            names = [canonical, vocab.label(slot, canonical), *spec.get(canonical, [])]
            for name in names:
                norm = fold_value(name)
                if table.get(norm, canonical) != canonical:
                    raise ValueError(
                        f"{path or SYNONYMS_PATH}: '{name}' maps to both "
                        f"{table[norm]} and {canonical} in values.{slot}"
                    )
                table[norm] = canonical
        values[slot] = table
    return keys, values


def normalise_value(slot: str, value: Any) -> str | None:
    """Canonical vocabulary id of `value` for `slot`, or None if unknown."""
    if value is None or isinstance(value, (dict, list, bool)):
        return None
    return load_synonyms()[1][slot].get(fold_value(value))


def _slot_of_key(key: Any) -> str | None:
    return load_synonyms()[0].get(normalise_token(key))


_FENCE = re.compile(r"```[ \t]*(?:json|JSON)?[ \t]*\r?\n?(.*?)```", re.DOTALL)


def _fenced_object(text: str) -> dict | None:
    for match in _FENCE.finditer(text):
        obj = _loads_object(match.group(1).strip())
        if obj is not None:
            return obj
    return None


def _loads_object(blob: str) -> dict | None:
    try:
        obj = json.loads(blob)
    except (ValueError, RecursionError):
        return None
    return obj if isinstance(obj, dict) else None


def _bare_object(text: str) -> dict | None:
    decoder = json.JSONDecoder()
    for match in re.finditer(r"\{", text):
        try:
            obj, _ = decoder.raw_decode(text, match.start())
        except (ValueError, RecursionError):
            continue
        if isinstance(obj, dict):
            return obj
    return None


def _fields_from_object(obj: dict) -> dict[str, Any]:
    """Slot -> raw value from the object itself or one dict nested in it ({"plan": {...}}),
    whichever names more slots (the outer one on a tie)."""
    best: dict[str, Any] = {}
    for candidate in [obj, *(v for v in obj.values() if isinstance(v, dict))]:
        found: dict[str, Any] = {}
        for key, value in candidate.items():
            slot = _slot_of_key(key)
            if slot is not None and slot not in found:
                found[slot] = value
        if len(found) > len(best):
            best = found
    return best


@functools.cache
def _field_regexes() -> dict[str, re.Pattern]:
    keys, _ = load_synonyms()
    out = {}
    for slot in vocab.PLAN_SLOTS:
        names = sorted((k for k, s in keys.items() if s == slot), key=len, reverse=True)
        # A slot name written with any separators ("task_type", "Task-Type", "task type").
        alts = "|".join(r"[\W_]*".join(map(re.escape, n.split(" "))) for n in names)
        out[slot] = re.compile(
            rf"(?<![0-9A-Za-z])[\"']?(?:{alts})[\"']?\s*[:=]\s*[\"']?([0-9A-Za-z][0-9A-Za-z _\-]{{0,40}})",
            re.IGNORECASE,
        )
    return out


def _fields_from_regex(text: str) -> dict[str, Any]:
    found = {}
    for slot, pattern in _field_regexes().items():
        for match in pattern.finditer(text):
            candidate = match.group(1)
            # The value ends at a word end: take the longest such prefix, as written,
            # that is in the map ("survey, view: wide" captures "survey" only thanks to
            # the class; "close-up view is best" -> "close-up view").
            ends = sorted({m.end() for m in re.finditer(r"[0-9A-Za-z](?![0-9A-Za-z])", candidate)})
            for end in reversed(ends):
                value = normalise_value(slot, candidate[:end])
                if value is not None:
                    found[slot] = value
                    break
            if slot in found:
                break
    return found


def parse_plan(text: Any) -> ParsedPlan:
    """Parse raw model text into a plan. Never raises."""
    try:
        return _parse(text)
    except Exception as exc:  # noqa: BLE001 - the contract is "never raises"; counted and logged
        CAUGHT[type(exc).__name__] += 1
        _log.warning("parse_plan: _parse raised %r; the text counts as an empty plan", exc)
        return ParsedPlan(None, None, None, None, 0, False, False, "none")


def _parse(text: Any) -> ParsedPlan:
    if not isinstance(text, str):
        text = "" if text is None else str(text)
    text = text[:MAX_TEXT_CHARS]
    method = "none"
    fields: dict[str, Any] = {}
    obj = _fenced_object(text)
    if obj is not None:
        method, fields = "fenced", _fields_from_object(obj)
    else:
        obj = _bare_object(text)
        if obj is not None:
            method, fields = "bare", _fields_from_object(obj)
    if not fields:
        # No JSON object, or one without any slot name: per-field expressions.
        fields = _fields_from_regex(text)
        if fields:
            method = "regex"
    slots = {slot: normalise_value(slot, fields.get(slot)) for slot in vocab.PLAN_SLOTS}
    n_fields = sum(v is not None for v in slots.values())
    accepted = n_fields >= MIN_ACCEPTED_FIELDS
    executable = accepted and slots["primitive"] in vocab.SUPPORTED_PRIMITIVES
    return ParsedPlan(
        **slots, n_fields=n_fields, accepted=accepted, executable=executable, method=method
    )


def plan_to_json(plan: dict[str, str | None]) -> str:
    """The canonical serialisation of a plan: the training target and constrained output."""
    return json.dumps({slot: plan[slot] for slot in vocab.PLAN_SLOTS}, separators=(", ", ": "))


def parse_many(texts: list[str]) -> list[ParsedPlan]:
    return [parse_plan(t) for t in texts]


__all__ = [
    "CAUGHT",
    "MIN_ACCEPTED_FIELDS",
    "ParsedPlan",
    "SYNONYMS_PATH",
    "load_synonyms",
    "normalise_value",
    "parse_plan",
    "plan_to_json",
    "parse_many",
]
