"""Offline planning metrics of Table I (pure functions).

A prediction whose parse was not accepted (fewer than three recovered slots)
counts as wrong on every slot, whatever fields it did recover: the parser
rejects it as a plan. For macro-F1 its slots become the label `NO_PLAN`,
which is never a reference value; the macro average runs over the vocabulary
values present in the references or the accepted predictions (scikit-learn's
default label set, minus `NO_PLAN`), so a rejected prediction is a false
negative of its reference class without adding a class of its own.

Plan-F1 (Table I) is the mean of the four slots' macro-F1 (health excluded), as
the paper defines it. `plan_f1_micro` is the micro-averaged variant: one F1 over
the pooled slot decisions of all four slots (each (slot, value) pair a label,
NO_PLAN again only a miss); with every parse accepted it equals the mean
per-slot accuracy.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from coralplan import vocab

NO_PLAN = "__no_plan__"


def predicted_slots(pred: pd.DataFrame) -> pd.DataFrame:
    """Per-slot predicted values with non-accepted parses (and unknown slots) as NO_PLAN."""
    out = pred[list(vocab.PLAN_SLOTS)].astype(object).copy()
    accepted = pred["accepted"].astype(bool).to_numpy()
    for slot in vocab.PLAN_SLOTS:
        values = out[slot].where(out[slot].notna(), NO_PLAN).to_numpy(dtype=object).copy()
        values[~accepted] = NO_PLAN
        out[slot] = values
    return out


def align(references: pd.DataFrame, predictions: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """References and predictions in the same record order; raise on any mismatch."""
    ref = references.set_index("record_id")
    pred = predictions.set_index("record_id")
    missing = ref.index.difference(pred.index)
    if len(missing):
        raise KeyError(f"no prediction for records {list(missing[:5])} ({len(missing)} missing)")
    if pred.index.duplicated().any():
        raise ValueError(
            f"duplicate predictions for {list(pred.index[pred.index.duplicated()][:5])}"
        )
    return ref.reset_index(), pred.loc[ref.index].reset_index()


def slot_macro_f1(truth, predicted) -> float:
    truth = list(truth)
    predicted = list(predicted)
    labels = sorted(set(truth).union(predicted) - {NO_PLAN})
    if not labels:
        return math.nan
    from sklearn.metrics import f1_score  # slow to import; most planner commands never score

    return float(f1_score(truth, predicted, labels=labels, average="macro", zero_division=0.0))


def plan_metrics(references: pd.DataFrame, predictions: pd.DataFrame) -> dict[str, float]:
    """Prim, Exact and Plan-F1 (fractions, 0-1) of one model on one split."""
    ref, pred = align(references, predictions)
    slots = predicted_slots(pred)
    match = np.column_stack(
        [ref[s].to_numpy(dtype=object) == slots[s].to_numpy(dtype=object) for s in vocab.PLAN_SLOTS]
    )
    out = {
        "n": int(len(ref)),
        "prim": float(match[:, 0].mean()) if len(ref) else math.nan,
        "exact": float(match.all(axis=1).mean()) if len(ref) else math.nan,
        "accepted": float(pred["accepted"].astype(bool).mean()) if len(ref) else math.nan,
        "executable": float(pred["executable"].astype(bool).mean()) if len(ref) else math.nan,
    }
    for i, slot in enumerate(vocab.PLAN_SLOTS):
        out[f"acc_{slot}"] = float(match[:, i].mean()) if len(ref) else math.nan
    f1s = []
    for slot in vocab.PLAN_SLOTS:
        value = slot_macro_f1(ref[slot], slots[slot])
        out[f"f1_{slot}"] = value
        f1s.append(value)
    out["plan_f1"] = float(np.mean(f1s))
    out["plan_f1_micro"] = pooled_micro_f1(ref, slots)
    return out


def pooled_micro_f1(ref: pd.DataFrame, slots: pd.DataFrame) -> float:
    """Micro-F1 over the decisions of all four slots pooled ((slot, value) labels)."""
    truth = [f"{s}={v}" for s in vocab.PLAN_SLOTS for v in ref[s]]
    pred = [NO_PLAN if v == NO_PLAN else f"{s}={v}" for s in vocab.PLAN_SLOTS for v in slots[s]]
    labels = sorted(set(truth).union(pred) - {NO_PLAN})
    if not labels:
        return math.nan
    from sklearn.metrics import f1_score  # slow to import; most planner commands never score

    return float(f1_score(truth, pred, labels=labels, average="micro", zero_division=0.0))


def seed_aggregate(scores: pd.DataFrame, metric: str) -> tuple[float, float, int]:
    """Mean and sample SD across training seeds, computed from unrounded scores.

    Rows with several evaluations per seed (the three image shuffles) are first
    averaged within each seed; the SD is over the seed-level means (ddof=1;
    NaN with a single seed).
    """
    per_seed = scores.groupby("seed", sort=True)[metric].mean()
    n = int(len(per_seed))
    mean = float(per_seed.mean()) if n else math.nan
    sd = float(per_seed.std(ddof=1)) if n > 1 else math.nan
    return mean, sd, n
