"""Rule-based references of Table I: the majority class and the keyword rules.

Both answer with the same JSON text as the adapted models, so the same parser
and metrics score them.
"""

from __future__ import annotations

import functools

import pandas as pd
import yaml

from coralplan import vocab
from coralplan.layout import RESOURCES
from coralplan.planner.parser import normalise_token, plan_to_json

KEYWORD_RULES_PATH = RESOURCES / "planner" / "keyword_rules.yaml"


def majority_plan(records: pd.DataFrame) -> dict[str, str]:
    """The most frequent value of each plan slot in `records` (ties: vocabulary order)."""
    plan = {}
    for slot in vocab.PLAN_SLOTS:
        if slot not in records:
            raise KeyError(f"training records have no column '{slot}'")
        counts = records[slot].dropna().value_counts()
        if counts.empty:
            raise ValueError(f"training records have no '{slot}' value to take a majority of")
        order = {v: i for i, v in enumerate(vocab.values(slot))}
        best = max(counts.index, key=lambda v: (counts[v], -order.get(v, len(order))))
        plan[slot] = str(best)
    return plan


@functools.cache
def load_keyword_rules(path: str | None = None) -> dict:
    with open(path or KEYWORD_RULES_PATH, encoding="utf-8") as fh:
        table = yaml.safe_load(fh)
    for rule in table["rules"]:
        if rule["primitive"] not in vocab.PRIMITIVES:
            raise ValueError(f"{path or KEYWORD_RULES_PATH}: unknown primitive {rule['primitive']}")
    for primitive, slots in table["plans"].items():
        for slot, value in slots.items():
            if value not in vocab.values(slot):
                raise ValueError(f"{path or KEYWORD_RULES_PATH}: plans.{primitive}.{slot}={value}")
    return table


def keyword_primitive(instruction: str | None) -> str:
    table = load_keyword_rules()
    text = f" {normalise_token(instruction or '')} "
    for rule in table["rules"]:
        for keyword in rule["keywords"]:
            if f" {normalise_token(keyword)} " in text:
                return rule["primitive"]
    return table["default"]


def keyword_plan(instruction: str | None) -> dict[str, str]:
    primitive = keyword_primitive(instruction)
    return {"primitive": primitive, **load_keyword_rules()["plans"][primitive]}


def keyword_answer(instruction: str | None) -> str:
    return plan_to_json(keyword_plan(instruction))


def majority_answer(plan: dict[str, str]) -> str:
    return plan_to_json(plan)
