"""Scoring every planner prediction file, Table I and the counterfactual table."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd

from coralplan import layout
from coralplan.io import read_parquet, write_parquet
from coralplan.planner import targets
from coralplan.planner.data import read_split, scorable
from coralplan.planner.metrics import plan_metrics, seed_aggregate
from coralplan.provenance import provenance
from coralplan.tables import Table, fmt_mean_sd, write_table

SPLIT_LABELS = {"test": "Synth", "wild": "Wild"}
# Table I layout as printed in the paper: (family, label, section, shaded, bold,
# reported metrics). Cells the paper leaves unreported are '--' here too; the
# scored Parquet keeps every number.
LAYOUT = [
    ("majority", "Majority class", "Class-frequency references", True, False, ("prim", "plan_f1")),
    ("keyword", "Keyword-rule", "Single-modality and shortcut controls", False, False, ("prim",)),
    ("instruction_only", "Instruction-only", None, False, False, ("prim", "exact", "plan_f1")),
    ("image_only", "Image-only ref.", None, False, False, ("prim", "plan_f1")),
    ("shuffled", "Shuffled image†", None, False, False, ("prim", "exact", "plan_f1")),
    ("full", "CoralPlan", "Full model", False, True, ("prim", "exact", "plan_f1")),
]
METRICS = ("prim", "exact", "plan_f1", "plan_f1_micro")
# The micro-averaged Plan-F1 (beyond the paper) is shown wherever Plan-F1 is.
SHOWN_WITH = {"plan_f1_micro": "plan_f1"}
ADAPTED = {"instruction_only", "image_only", "shuffled", "full"}


def score_all(config: dict[str, Any], splits_dir, out_root, out) -> pd.DataFrame:
    rows = []
    splits = config["planner"]["eval_splits"]
    refs = {s: scorable(read_split(layout.split_file(s, splits_dir))) for s in splits}
    for model in targets.models(config):
        for split in splits:
            path = Path(layout.prediction_file(model["model"], split, out_root))
            if not path.exists():
                raise FileNotFoundError(f"missing prediction file {path}")
            metrics = plan_metrics(refs[split], read_parquet(path))
            rows.append({**model, "split": split, **metrics})
    frame = pd.DataFrame(rows)
    frame["seed"] = frame["seed"].astype("Int64")
    frame["shuffle_seed"] = frame["shuffle_seed"].astype("Int64")
    write_parquet(out, frame, metadata={"provenance": provenance(config)})
    return frame


def aggregate(scores: pd.DataFrame) -> pd.DataFrame:
    """One row per (family, split): mean and SD (percent scale) of each metric.

    Adapted settings: shuffles averaged within each seed first, then mean and
    sample SD across seeds, all before rounding. Rule references are single runs.
    """
    rows = []
    for (family, split), group in scores.groupby(["family", "split"], sort=False):
        row: dict[str, Any] = {"family": family, "split": split, "n": int(group["n"].iloc[0])}
        for metric in METRICS:
            if family in ADAPTED:
                mean, sd, n_seeds = seed_aggregate(group, metric)
            else:
                mean, sd, n_seeds = float(group[metric].iloc[0]), math.nan, 0
            row[f"{metric}_mean"] = 100.0 * mean
            row[f"{metric}_sd"] = 100.0 * sd
            row["n_seeds"] = n_seeds
        rows.append(row)
    return pd.DataFrame(rows)


def planning_table(agg: pd.DataFrame, n_by_split: dict[str, int], seeds: list[int]) -> Table:
    ns = "; ".join(f"{'synthetic' if s == 'test' else s} $n={n}$" for s, n in n_by_split.items())
    table = Table(
        name="coralplan",
        caption=(
            "Planning results and modality controls. Shaded rows show class-frequency "
            f"references. {ns}. Prim and Exact are percentage accuracies. Plan-F1 is on a "
            "0--100 scale. Adapted settings report mean $\\pm$ sample standard deviation over "
            f"{len(seeds)} training seed(s) ({', '.join(map(str, seeds))}); rules are single-run "
            "results. For shuffled images$^{\\dagger}$, each seed's score first averages the "
            "shuffles. ``--'' denotes unreported metrics."
        ),
        columns=["Setting", "Split", "Prim", "Exact", "Plan-F1", "Plan-F1 (micro)"],
        colspec="@{}llcccc@{}",
        notes=[
            "A prediction whose parse is not accepted (fewer than three recovered plan slots) "
            "counts as wrong on every slot. Plan-F1 is the mean of the four slots' macro-F1 "
            "(primitive, view, priority, task type; health excluded): per slot, the unweighted "
            "mean F1 over the vocabulary values present in the references or the accepted "
            "predictions. Plan-F1 (micro), beyond the paper, is the micro-averaged variant: one "
            "F1 over the pooled decisions of the four slots (equal to the mean per-slot "
            "accuracy when every parse is accepted)."
        ],
    )
    index = {(r.family, r.split): r for r in agg.itertuples()}
    for family, label, section, shade, bold, reported in LAYOUT:
        if section:
            table.section(section)
        for split in n_by_split:
            row = index.get((family, split))
            if row is None:
                continue
            cells = [label, SPLIT_LABELS.get(split, split)]
            for metric in METRICS:
                if SHOWN_WITH.get(metric, metric) not in reported:
                    cells.append("--")
                    continue
                mean = getattr(row, f"{metric}_mean")
                sd = getattr(row, f"{metric}_sd") if family in ADAPTED else None
                cells.append(fmt_mean_sd(mean, sd))
            table.add(*cells, bold=(0, 2, 3, 4, 5) if bold else (), shade=shade)
    return table


def write_planning_table(scores_path, stem, config: dict[str, Any]) -> None:
    scores = read_parquet(scores_path)
    agg = aggregate(scores)
    n_by_split = {
        s: int(scores.loc[scores["split"] == s, "n"].iloc[0])
        for s in config["planner"]["eval_splits"]
    }
    table = planning_table(agg, n_by_split, list(config["planner"]["seeds"]))
    write_table(stem, table, provenance(config))


def follow_rates(probes: pd.DataFrame) -> pd.DataFrame:
    """Share of probe predictions whose primitive follows the instruction, the image, or
    neither (a non-accepted parse follows neither)."""
    pred = probes["primitive"].where(probes["accepted"].astype(bool))
    follows = pd.Series("neither", index=probes.index)
    follows[pred == probes["image_primitive"]] = "image"
    follows[pred == probes["instruction_primitive"]] = "instruction"
    out = probes.assign(follows=follows)
    rows = []
    for probe, group in out.groupby("probe", sort=True):
        counts = group["follows"].value_counts()
        n = len(group)
        rows.append(
            {
                "probe": probe,
                "n": n,
                **{f"{k}_pct": 100.0 * counts.get(k, 0) / n for k in ("instruction", "image")},
                "neither_pct": 100.0 * counts.get("neither", 0) / n,
            }
        )
    return pd.DataFrame(rows)


def write_counterfactual_table(inputs: list[str], stem, config: dict[str, Any]) -> None:
    table = Table(
        name="counterfactual",
        caption=(
            "Counterfactual probes on the synthetic test split (beyond the paper). "
            "swap instruction: each image with the instruction of a record of another "
            "primitive; swap image: each instruction with the image of a record of another "
            "primitive. Share (%) of predictions whose primitive follows the instruction, "
            "the image, or neither (non-accepted parses follow neither)."
        ),
        columns=["Setting", "Seed", "Probe", "n", "Instruction", "Image", "Neither"],
    )
    for path in sorted(inputs):
        meta = read_parquet(path)
        name = Path(path).stem
        setting, seed = name.rsplit("-seed", 1)
        for r in follow_rates(meta).itertuples():
            table.add(
                setting,
                seed,
                r.probe.replace("_", " "),
                r.n,
                f"{r.instruction_pct:.1f}",
                f"{r.image_pct:.1f}",
                f"{r.neither_pct:.1f}",
            )
    prov = provenance(config)
    write_table(stem, table, prov)
    # The issue asks only md and csv; the writer also produces .tex, which is harmless.
