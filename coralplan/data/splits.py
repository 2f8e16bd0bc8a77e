"""Wild screening, the class-balanced subset and its stratified split.

Balanced subset: `per_class` synthetic records of each health class drawn with
seed `split.seed`; each class is then split by the fractions, with counts
rounded by largest remainder so they add up (448 -> 358/45/45). The whole
procedure uses one generator, so the partition is fixed by the seed alone and
does not depend on training seeds.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from coralplan import vocab

SPLITS = ("train", "val", "test")


class SplitError(ValueError):
    pass


def stratum_sizes(n: int, fractions: Mapping[str, float]) -> dict[str, int]:
    """Split n into parts proportional to `fractions` (largest remainder, ties in split order)."""
    raw = {name: n * fractions[name] for name in SPLITS}
    sizes = {name: int(np.floor(value)) for name, value in raw.items()}
    leftover = n - sum(sizes.values())
    order = sorted(SPLITS, key=lambda name: (-(raw[name] - sizes[name]), SPLITS.index(name)))
    for name in order[:leftover]:
        sizes[name] += 1
    return sizes


def screen_wild(records: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(complete wild records, indeterminate ones with the reason they are excluded)."""
    wild = records[records["source"] == "wild"]
    complete = wild[wild["complete"].astype(bool)].copy()
    excluded = wild[~wild["complete"].astype(bool)][["record_id", "image"]].copy()
    excluded["reason"] = "indeterminate: no complete, reliable reference record"
    return complete.reset_index(drop=True), excluded.reset_index(drop=True)


def balanced_split(
    records: pd.DataFrame, per_class: int, fractions: Mapping[str, float], seed: int
) -> dict[str, pd.DataFrame]:
    """The balanced synthetic subset split into train/val/test, stratified by health."""
    synthetic = records[records["source"] == "synthetic"].sort_values("record_id", kind="stable")
    rng = np.random.default_rng(seed)
    parts: dict[str, list[pd.DataFrame]] = {name: [] for name in SPLITS}
    sizes = stratum_sizes(per_class, fractions)
    for health in vocab.HEALTH:
        stratum = synthetic[synthetic["health"] == health]
        if len(stratum) < per_class:
            raise SplitError(
                f"health class '{health}' has {len(stratum)} synthetic records, "
                f"fewer than data.split.per_class = {per_class}"
            )
        chosen = stratum.iloc[rng.permutation(len(stratum))[:per_class]]
        start = 0
        for name in SPLITS:
            parts[name].append(chosen.iloc[start : start + sizes[name]])
            start += sizes[name]
    out = {}
    for name in SPLITS:
        frame = pd.concat(parts[name]).sort_values("record_id", kind="stable")
        out[name] = frame.assign(split=name).reset_index(drop=True)
    return out


def make_splits(
    records: pd.DataFrame, split_cfg: Mapping
) -> tuple[dict[str, pd.DataFrame], pd.DataFrame]:
    """All splits (train/val/test/wild/physical) and the excluded wild records."""
    splits = balanced_split(
        records, split_cfg["per_class"], split_cfg["fractions"], split_cfg["seed"]
    )
    wild, excluded = screen_wild(records)
    splits["wild"] = wild.assign(split="wild")
    physical = records[records["source"] == "physical_target"]
    splits["physical"] = physical.assign(split="physical").reset_index(drop=True)
    return splits, excluded


def split_summary(splits: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Counts per health class and primitive shares per split (one row per split)."""
    rows = []
    for name, frame in splits.items():
        row = {"split": name, "n": len(frame)}
        for health in vocab.HEALTH:
            row[f"n_{health}"] = int((frame["health"] == health).sum())
        for primitive in vocab.PRIMITIVES:
            share = (frame["primitive"] == primitive).mean() if len(frame) else float("nan")
            row[f"share_{primitive}"] = float(share)
        rows.append(row)
    return pd.DataFrame(rows)
