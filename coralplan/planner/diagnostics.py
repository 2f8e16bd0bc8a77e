"""Planner diagnostics (beyond the paper): `results/tables/planner_diagnostics.{md,csv,tex}`.

Three parts, one table:

per-slot accuracy   every Table I family and split, mean over seeds (shuffles averaged
                    within a seed first, as Table I), from `scores.parquet`'s `acc_{slot}`;
Exact ceiling       what the generator's own plan model allows (`coralplan.data.grammar`):
                    given the record's primitive and health, view, priority and task type
                    are independent draws, each replaced by a uniform other value with
                    probability SLOT_NOISE; the best any planner can do is the mode of each
                    slot's distribution. With the instruction's cues (a priority cue with
                    probability PRIORITY_CUE_PROB and a purpose clause, i.e. a task-type
                    cue, with PURPOSE_PROB, each naming the record's own value with
                    probability CUE_FIDELITY) the Bayes decision reads the cue when present.
                    Both ceilings assume the primitive is known; averaged over the split's
                    (primitive, health) records;
linear probe        logistic regression (scikit-learn, fixed seed) on the frozen vision
                    tower's mean-pooled features, fit on the training split and scored on
                    the synthetic test split, for health and primitive, for the base and
                    (tiny base) the random initialisation it started from.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from coralplan import layout, vocab
from coralplan.data import grammar
from coralplan.io import read_parquet
from coralplan.planner import model as M
from coralplan.planner.data import load_images, read_split, scorable
from coralplan.planner.metrics import seed_aggregate
from coralplan.planner.scores import LAYOUT, SPLIT_LABELS
from coralplan.provenance import provenance
from coralplan.tables import Table, fmt_num, write_table

PROBE_TARGETS = ("health", "primitive")


# ------------------------------------------------------------ Exact ceiling


def _noisy(dist: dict[str, float], slot: str, noise: float) -> dict[str, float]:
    """The slot's distribution after `grammar._noisy`: keep w.p. 1-noise, else a uniform
    other value."""
    values = vocab.values(slot)
    k = len(values)
    return {
        v: (1 - noise) * dist.get(v, 0.0)
        + noise * sum(p for u, p in dist.items() if u != v) / (k - 1)
        for v in values
    }


def slot_distributions(primitive: str, health: str) -> dict[str, dict[str, float]]:
    """P(slot value | primitive, health) of `grammar.sample_plan`, noise included."""
    task = dict(grammar._TASK[primitive])
    if health in ("partial_bleaching", "severe_bleaching"):
        # sample_plan overrides the task with condition assessment w.p. 0.3 here.
        override = grammar.BLEACHED_CONDITION_PROB
        task = {k: (1 - override) * v for k, v in task.items()}
        task["condition_assessment"] = task.get("condition_assessment", 0.0) + override
    noise = grammar.SLOT_NOISE
    return {
        "view": _noisy(grammar._VIEW[primitive], "view", noise),
        "priority": _noisy(grammar._PRIORITY_GIVEN_HEALTH[health], "priority", noise),
        "task_type": _noisy(task, "task_type", noise),
    }


def _with_cue(dist: dict[str, float], cue_prob: float, fidelity: float) -> float:
    """Best accuracy when a cue (the true value w.p. fidelity, else a uniform other) is
    seen with probability cue_prob."""
    values = list(dist)
    k = len(values)
    seen = sum(
        max(dist[v] * (fidelity if c == v else (1 - fidelity) / (k - 1)) for v in values)
        for c in values
    )
    return cue_prob * seen + (1 - cue_prob) * max(dist.values())


def slot_ceilings(primitive: str, health: str, with_cues: bool) -> dict[str, float]:
    dists = slot_distributions(primitive, health)
    out = {slot: max(d.values()) for slot, d in dists.items()}
    if with_cues:
        fid = grammar.CUE_FIDELITY
        out["priority"] = _with_cue(dists["priority"], grammar.PRIORITY_CUE_PROB, fid)
        out["task_type"] = _with_cue(dists["task_type"], grammar.PURPOSE_PROB, fid)
    return out


def exact_ceiling(references: pd.DataFrame, with_cues: bool) -> dict[str, float]:
    """Mean per-slot and Exact ceilings over the records' (primitive, health)."""
    rows = []
    for prim, health in zip(references["primitive"], references["health"], strict=True):
        c = slot_ceilings(prim, health, with_cues)
        rows.append({**c, "exact": math.prod(c.values())})
    return pd.DataFrame(rows).mean().to_dict()


# ------------------------------------------------------------- linear probe


def vision_features(model, processor, images: list[np.ndarray]) -> np.ndarray:
    """Mean over image tokens of the vision tower's (merged) output, one row per image."""
    import torch

    feats = []
    with torch.no_grad():
        for first in range(0, len(images), 64):
            vis = processor.pixels(images[first : first + 64])
            pixels = vis["pixel_values"].to(model.device, model.dtype)
            out = model.get_image_features(pixels, vis["image_grid_thw"], return_dict=True)
            feats += [f.float().mean(dim=0).cpu().numpy() for f in out.pooler_output]
    return np.stack(feats)


def probe_accuracy(train_x, train_y, test_x, test_y, seed: int = 0) -> float:
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000, random_state=seed))
    clf.fit(train_x, train_y)
    return float((clf.predict(test_x) == np.asarray(test_y)).mean())


def linear_probes(
    bases: dict[str, Any], processor, train: pd.DataFrame, test: pd.DataFrame, data_root
) -> list[dict[str, Any]]:
    train_images, test_images = load_images(train, data_root), load_images(test, data_root)
    rows = []
    for name, model in bases.items():
        tr, te = (vision_features(model, processor, x) for x in (train_images, test_images))
        for target in PROBE_TARGETS:
            acc = probe_accuracy(tr, train[target], te, test[target])
            majority = float((test[target] == train[target].mode().iloc[0]).mean())
            rows.append({"base": name, "target": target, "accuracy": acc, "majority": majority})
    return rows


# -------------------------------------------------------------------- table


def slot_accuracy(scores: pd.DataFrame) -> pd.DataFrame:
    """Per family and split: mean over seeds of each slot's accuracy (percent)."""
    rows = []
    for (family, split), group in scores.groupby(["family", "split"], sort=False):
        row = {"family": family, "split": split}
        for slot in vocab.PLAN_SLOTS:
            if group["seed"].notna().any():
                mean, _, _ = seed_aggregate(group, f"acc_{slot}")
            else:
                mean = float(group[f"acc_{slot}"].iloc[0])
            row[slot] = 100.0 * mean
        rows.append(row)
    return pd.DataFrame(rows)


def diagnostics_table(
    acc: pd.DataFrame, ceilings: dict[str, dict[str, dict[str, float]]], probes: list[dict]
):
    labels = {family: label for family, label, *_ in LAYOUT}
    table = Table(
        name="planner_diagnostics",
        caption=(
            "Planner diagnostics (beyond the paper). Per-slot accuracy (%) of every setting "
            "and split (mean over seeds; a rejected parse is wrong on every slot); the Exact "
            "ceiling (%) the CoralVLM generator's own plan model allows when the primitive "
            "is known (mode of each slot given primitive and health, slot noise "
            f"{grammar.SLOT_NOISE}; with cues: the instruction's priority and purpose cues "
            "read when present); linear probes (%) of the frozen vision features, fit on "
            "train, scored on the synthetic test split."
        ),
        columns=[
            "Part",
            "Row",
            "Split",
            "Primitive",
            "View",
            "Priority",
            "Task type",
            "Exact",
            "Health",
        ],
    )
    table.section("Per-slot accuracy", rule_before=False)
    for r in acc.itertuples():
        cells = [fmt_num(getattr(r, s)) for s in vocab.PLAN_SLOTS]
        split = SPLIT_LABELS.get(r.split, r.split)
        table.add("accuracy", labels.get(r.family, r.family), split, *cells, "", "")
    table.section("Exact ceiling of the generator's slot-noise model (primitive known)")
    for variant, by_split in ceilings.items():
        for split, c in by_split.items():
            cells = [fmt_num(100 * c[s]) for s in ("view", "priority", "task_type")]
            split = SPLIT_LABELS.get(split, split)
            table.add("ceiling", variant, split, "100.0", *cells, fmt_num(100 * c["exact"]), "")
    table.section("Linear probe of the frozen vision features")
    for name in dict.fromkeys(p["base"] for p in [*probes, {"base": "majority answer"}]):
        got = {p["target"]: p for p in probes if p["base"] == name}
        if name == "majority answer":
            got = {p["target"]: {"accuracy": p["majority"]} for p in probes}
        prim = fmt_num(100 * got["primitive"]["accuracy"]) if "primitive" in got else ""
        health = fmt_num(100 * got["health"]["accuracy"]) if "health" in got else ""
        label = name if name == "majority answer" else f"{name} base"
        table.add("probe", label, "Synth", prim, "", "", "", "", health)
    table.notes = [
        "Probe rows: accuracy of a logistic regression on the mean-pooled frozen vision "
        "features for the primitive and for health; 'majority answer' always answers the "
        "training split's most frequent value."
    ]
    return table


def write_diagnostics(
    *,
    scores_path,
    splits_dir,
    data_root,
    base_dir,
    tiny_seed: int | None,
    stem,
    config: dict[str, Any],
) -> None:
    scores = read_parquet(scores_path)
    splits = config["planner"]["eval_splits"]
    refs = {s: scorable(read_split(layout.split_file(s, splits_dir))) for s in splits}
    ceilings = {
        name: {s: exact_ceiling(refs[s], with_cues) for s in splits}
        for name, with_cues in (("no cues", False), ("with cues", True))
    }
    device, dtype = M.resolve_compute(config["planner"].get("compute"))
    base, processor = M.load_base(base_dir, dtype=dtype, device=device)
    bases = {"pretrained" if tiny_seed is not None else "given": base}
    if tiny_seed is not None:
        bases = {"random-init": M.random_init_like(base_dir, tiny_seed).to(device), **bases}
    train = scorable(read_split(layout.split_file("train", splits_dir)))
    test = scorable(read_split(layout.split_file("test", splits_dir)))
    probes = linear_probes(bases, processor, train, test, data_root)
    table = diagnostics_table(slot_accuracy(scores), ceilings, probes)
    write_table(stem, table, provenance(config))


__all__ = ["exact_ceiling", "linear_probes", "slot_ceilings", "write_diagnostics"]
