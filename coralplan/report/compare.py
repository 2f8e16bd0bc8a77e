"""Reproduced versus published, cell by cell, and the paper's qualitative claims.

Every reproduced number is computed here from the stages' scored outputs
(per-episode scores, planner scores, splits, dHash, the resolved config) by the
`measure` of its entry in resources/paper/published.yaml; nothing is retyped
and nothing is tuned. A number whose input is not part of this run is listed
as "not available", never guessed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coralplan import vocab
from coralplan.data.dhash import pair_distances
from coralplan.io import read_parquet, write_text
from coralplan.planner.data import scorable
from coralplan.planner.scores import aggregate
from coralplan.report.published import format_value, load_published, round_half_up
from coralplan.scoring.metrics import (
    four_way_counts,
    settings_by_tightness,
    verdict_agreement,
    wilson_interval,
)
from coralplan.tables import Row, Table, render_csv, render_md

KC_CELLS = ("both", "keeping_only", "coverage_only", "neither")
PAIR_CELLS = ("both", "sim_only", "hw_only", "neither")
PLANNER_METRICS = ("prim", "exact", "plan_f1", "plan_f1_micro")

MATCH, DIFFERS, UNAVAILABLE, NOT_REPRODUCED = (
    "match",
    "differs",
    "not available",
    "not reproduced",
)
SUPPORTED, NOT_SUPPORTED, NOT_APPLICABLE = "supported", "not supported", "not applicable"


class Unavailable(LookupError):
    """An input a measure needs is not part of this run (the message says which)."""


# What the comparison reads of the config, besides the published `config` measures
# (the thresholds and recipe it ran on) and what its provenance stamp reads.
CONFIG_KEYS = (
    ("scoring", "main_setting"),
    ("scoring", "settings"),
    ("report", "pair_key"),
    ("data", "dhash", "near_duplicate_max_distance"),
)


def config_keys(published_path: str | Path | None = None) -> list[tuple[str, ...]]:
    """Every config key path the comparison reads: its own and the published file's
    `config` measures (so the rule hands the job exactly those)."""
    measured = [
        tuple(entry["measure"]["key"])
        for entry in load_published(published_path)["numbers"].values()
        if (entry.get("measure") or {}).get("source") == "config"
    ]
    return [*CONFIG_KEYS, *measured]


@dataclass
class Inputs:
    """The stage outputs a comparison reads (any of them may be absent)."""

    config: Mapping[str, Any]
    scores: dict[tuple[str, str], pd.DataFrame] = field(default_factory=dict)
    planner: pd.DataFrame | None = None
    splits: dict[str, pd.DataFrame] = field(default_factory=dict)
    records: pd.DataFrame | None = None
    dhash: pd.DataFrame | None = None
    # planner_summary() once a planner frame: dozens of numbers and claims read it.
    _summary: tuple[pd.DataFrame, pd.DataFrame] | None = field(default=None, init=False, repr=False)

    @property
    def main_setting(self) -> str:
        return self.config["scoring"]["main_setting"]

    def cohort(self, cohort: str, setting: str | None = None) -> pd.DataFrame:
        key = (cohort, setting or self.main_setting)
        if key not in self.scores:
            raise Unavailable(f"no scores for cohort '{key[0]}', setting '{key[1]}'")
        return self.scores[key]

    def pairs(self) -> pd.DataFrame:
        """Paired simulation and hardware scores joined pair by pair (suffixes _sim, _hw)."""
        key = self.config.get("report", {}).get("pair_key", "pair_id")
        sim, hw = self.cohort("paired_sim"), self.cohort("paired_hardware")
        for name, frame in (("paired_sim", sim), ("paired_hardware", hw)):
            if key not in frame:
                raise Unavailable(f"{name} scores have no pair key column '{key}'")
        joined = sim.merge(hw, on=key, suffixes=("_sim", "_hw"), validate="one_to_one")
        if len(joined) != len(sim) or len(joined) != len(hw):
            raise ValueError(
                f"paired cohorts do not pair up on '{key}': {len(sim)} simulated, "
                f"{len(hw)} hardware, {len(joined)} matched"
            )
        return joined

    def planner_summary(self) -> pd.DataFrame:
        if self.planner is None:
            raise Unavailable("no planner scores (results/planner/scores.parquet)")
        if self._summary is None or self._summary[0] is not self.planner:
            self._summary = (self.planner, planner_summary(self.planner))
        return self._summary[1]


def split_paired(paired: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The hardware stage's per-pair scores (`sim_*` / `hw_*` columns) as two cohorts.

    Columns without a side prefix (pair_id, target, reference_primitive, ...)
    belong to both sides.
    """
    out = {}
    for cohort, prefix in (("paired_sim", "sim_"), ("paired_hardware", "hw_")):
        other = "hw_" if prefix == "sim_" else "sim_"
        shared = [c for c in paired.columns if not c.startswith((prefix, other))]
        own = {c: c.removeprefix(prefix) for c in paired.columns if c.startswith(prefix)}
        shared = [c for c in shared if c not in own.values()]  # a side's own column wins
        out[cohort] = pd.concat(
            [paired[shared], paired[list(own)].rename(columns=own)], axis=1
        ).reset_index(drop=True)
    return out


def load_inputs(
    config: Mapping[str, Any],
    scores: Mapping[tuple[str, str], str | Path] | None = None,
    paired: str | Path | None = None,
    planner: str | Path | None = None,
    splits_dir: str | Path | None = None,
    records: str | Path | None = None,
    dhash: str | Path | None = None,
) -> Inputs:
    """Read whichever stage outputs are given (scores keyed by (cohort, setting))."""
    inputs = Inputs(config=config)
    for key, path in (scores or {}).items():
        inputs.scores[key] = read_parquet(path)
    if paired:
        main = config["scoring"]["main_setting"]
        for cohort, frame in split_paired(read_parquet(paired)).items():
            inputs.scores[(cohort, main)] = frame
    if planner:
        inputs.planner = read_parquet(planner)
    if splits_dir:
        for path in sorted(Path(splits_dir).glob("*.parquet")):
            inputs.splits[path.stem] = read_parquet(path)
    if records:
        inputs.records = read_parquet(records)
    if dhash:
        inputs.dhash = read_parquet(dhash)
    return inputs


# ----------------------------------------------------------------- planner scores


def planner_summary(frame: pd.DataFrame) -> pd.DataFrame:
    """Mean and sample sd per (setting, split, metric) on the 0-100 scale.

    `frame` is results/planner/scores.parquet (one row per scored model and
    split); the aggregation is the planner stage's own
    (`coralplan.planner.scores.aggregate`: shuffles averaged within a seed,
    then mean and sample sd across seeds), so Table I and this comparison
    cannot disagree. `setting` is the Table I family (`full` = CoralPlan).
    """
    missing = {"family", "split", "seed", *PLANNER_METRICS} - set(frame.columns)
    if missing:
        raise Unavailable(f"planner scores lack columns {sorted(missing)}")
    rows = []
    for rec in aggregate(frame).to_dict("records"):
        for metric in PLANNER_METRICS:
            rows.append(
                {
                    "setting": rec["family"],
                    "split": rec["split"],
                    "metric": metric,
                    "mean": rec[f"{metric}_mean"],
                    "sd": rec[f"{metric}_sd"],
                }
            )
    return pd.DataFrame(rows, columns=["setting", "split", "metric", "mean", "sd"])


def _planner_value(inputs: Inputs, setting: str, split: str, metric: str) -> tuple[float, float]:
    summary = inputs.planner_summary()
    row = summary[
        (summary["setting"] == setting)
        & (summary["split"] == split)
        & (summary["metric"] == metric)
    ]
    if row.empty:
        raise Unavailable(f"planner scores have no {setting}/{split}/{metric}")
    return float(row["mean"].iloc[0]), float(row["sd"].iloc[0])


# ----------------------------------------------------------------- measures


@dataclass
class Value:
    value: float | None
    sd: float | None = None
    k: int | None = None
    n: int | None = None


def _filter(frame: pd.DataFrame, where: Mapping[str, Any] | None, name: str) -> pd.DataFrame:
    for column, wanted in (where or {}).items():
        if column not in frame:
            raise Unavailable(f"{name} has no column '{column}'")
        values = wanted if isinstance(wanted, list) else [wanted]
        frame = frame[frame[column].isin(values)]
    return frame


def _column(frame: pd.DataFrame, column: str, name: str) -> pd.Series:
    if column not in frame:
        raise Unavailable(f"{name} has no column '{column}'")
    return frame[column]


def _rate(k: int, n: int) -> Value:
    return Value(100.0 * k / n if n else float("nan"), k=int(k), n=int(n))


def _scores_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    name = f"scores of {m['cohort']}/{m.get('setting') or inputs.main_setting}"
    frame = _filter(inputs.cohort(m["cohort"], m.get("setting")), m.get("where"), name)
    stat, metric = m["stat"], m.get("metric")
    if stat == "count":
        if metric is None:
            return Value(float(len(frame)))
        return Value(float(_column(frame, metric, name).astype(int).sum()))
    if stat in ("rate", "wilson_low", "wilson_high"):
        col = _column(frame, metric, name) if metric else pd.Series(1, index=frame.index)
        k, n = int(col.astype(int).sum()), len(frame)
        if stat == "rate" and m.get("where") and metric is None:
            # a rate of matching rows within the whole cohort (e.g. the O-J gap)
            n = len(inputs.cohort(m["cohort"], m.get("setting")))
        if stat == "rate":
            return _rate(k, n)
        low, high = wilson_interval(k, n) if n else (float("nan"), float("nan"))
        return Value(100.0 * (low if stat == "wilson_low" else high), k=k, n=n)
    if stat == "rate_given":
        given = frame[_column(frame, m["given"], name).astype(int) == 1]
        return _rate(int(given[metric].astype(int).sum()), len(given))
    if stat == "mean_pct":
        col = _column(frame, metric, name).astype(float)
        return Value(100.0 * col.mean() if len(col) else float("nan"))
    if stat in ("min", "max", "median"):
        col = _column(frame, metric, name).astype(float)
        if col.empty:
            return Value(float("nan"))
        return Value(float(getattr(col, stat)()))
    if stat in ("group_min", "group_max"):
        by = _column(frame, m["by"], name)
        counts = _column(frame, metric, name).astype(int).groupby(by).sum()
        if counts.empty:
            return Value(float("nan"))
        return Value(float(counts.min() if stat == "group_min" else counts.max()))
    if stat == "kc":
        counts = four_way_counts(
            _column(frame, "keeping_pass", name).astype(int),
            _column(frame, "coverage_pass", name).astype(int),
        )
        return Value(float(counts[KC_CELLS.index(m["cell"])]))
    raise ValueError(f"unknown scores stat '{stat}'")


def _same(a: pd.Series, b: pd.Series) -> pd.Series:
    """Element-wise equality that treats two missing values as equal."""
    return (a == b) | (a.isna() & b.isna())


def _paired_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    pairs = _filter(inputs.pairs(), m.get("pair_where"), "paired scores")
    if m.get("stat") == "count" and "metric" not in m:
        return Value(float(len(pairs)))
    if m.get("where") == "action_matched":
        pairs = pairs[_same(pairs["executed_primitive_sim"], pairs["executed_primitive_hw"])]
    metric = m["metric"]
    a, b = pairs[f"{metric}_sim"], pairs[f"{metric}_hw"]
    if m["stat"] == "agreement":
        k, n = verdict_agreement(
            a.astype(object).where(a.notna(), None), b.astype(object).where(b.notna(), None)
        )
        return _rate(k, n)
    if m["stat"] == "count":
        if m["cell"] == "both_equal":
            return Value(float(_same(a, b).sum()))
        counts = four_way_counts(a.astype(int), b.astype(int))
        return Value(float(counts[PAIR_CELLS.index(m["cell"])]))
    raise ValueError(f"unknown paired stat '{m['stat']}'")


def _planner_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    if m.get("stat") == "difference":
        a, _ = _planner_value(inputs, **m["a"])
        b, _ = _planner_value(inputs, **m["b"])
        return Value(a - b)
    mean, sd = _planner_value(inputs, m["setting"], m["split"], m["metric"])
    return Value(mean, sd=None if m.get("stat") == "mean" else sd)


def _split_frame(inputs: Inputs, split: str | list[str]) -> pd.DataFrame:
    names = split if isinstance(split, list) else [split]
    missing = [n for n in names if n not in inputs.splits]
    if missing:
        raise Unavailable(f"no split file for {missing} (results/data/splits/)")
    return pd.concat([inputs.splits[n] for n in names], ignore_index=True)


def _splits_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    frame = _split_frame(inputs, m["split"])
    name = f"split {m['split']}"
    if m["stat"] == "count":
        return Value(float(len(_filter(frame, m.get("where"), name))))
    if m["stat"] == "share":
        k = len(_filter(frame, m.get("where"), name))
        return _rate(k, len(frame))
    if m["stat"] == "group_min_max":
        counts = _column(frame, m["by"], name).value_counts()
        # the paper prints one per-class count; unequal classes cannot match it
        return Value(float(counts.iloc[0]) if counts.nunique() == 1 else float("nan"))
    raise ValueError(f"unknown splits stat '{m['stat']}'")


def _records_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    if inputs.records is None:
        raise Unavailable("no records (results/data/records.parquet)")
    return Value(float(len(_filter(inputs.records, m.get("where"), "records"))))


def _dhash_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    if inputs.dhash is None:
        raise Unavailable("no dHash table (results/data/dhash.parquet)")

    dist = pair_distances(inputs.dhash, [("train", "test"), ("val", "test")])
    stat = m["stat"]
    if stat == "pairs_train_test":
        return Value(float(dist["train-test"].size))
    if stat == "pairs_val_test":
        return Value(float(dist["val-test"].size))
    all_d = np.concatenate([d.ravel() for d in dist.values()])
    if stat == "pairs_total":
        return Value(float(all_d.size))
    if stat == "min_distance":
        return Value(float(all_d.min()))
    if stat == "n_near_duplicates":
        limit = inputs.config["data"]["dhash"]["near_duplicate_max_distance"]
        return Value(float((all_d <= limit).sum()))
    raise ValueError(f"unknown dhash stat '{stat}'")


def _config_measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    node: Any = inputs.config
    for part in m["key"]:
        if not isinstance(node, Mapping) or part not in node:
            raise Unavailable(f"config has no key {'.'.join(map(str, m['key']))}")
        node = node[part]
    if m.get("stat") == "length":
        return Value(float(len(node)))
    return Value(float(node))


MEASURES: dict[str, Callable[[Mapping[str, Any], Inputs], Value]] = {
    "scores": _scores_measure,
    "paired": _paired_measure,
    "planner": _planner_measure,
    "splits": _splits_measure,
    "records": _records_measure,
    "dhash": _dhash_measure,
    "config": _config_measure,
}


def measure(m: Mapping[str, Any], inputs: Inputs) -> Value:
    return MEASURES[m["source"]](m, inputs)


# ----------------------------------------------------------------- numbers


def _finite(x: float | None) -> bool:
    return x is not None and not (isinstance(x, float) and math.isnan(x))


def compare_numbers(published: Mapping[str, Any], inputs: Inputs) -> pd.DataFrame:
    """One row per published number: published, reproduced, difference, status."""
    rows = []
    for entry in published["numbers"].values():
        where = entry["where"]
        digits = entry["digits"]
        row = {
            "id": entry["id"],
            "table": str(where.get("table", "")),
            "row": str(where.get("row", "")),
            "column": str(where.get("column", "")),
            "split": str(where.get("split") or ""),
            "unit": entry["unit"],
            "published": _printed(entry["value"], entry.get("sd"), digits),
            "published_counts": f"{entry['k']}/{entry['n']}" if "k" in entry else "",
            "reproduced": "",
            "reproduced_counts": "",
            "difference": "",
            "status": "",
            "note": entry.get("note", ""),
        }
        if entry["measure"] is None:
            row["status"] = NOT_REPRODUCED
            rows.append(row)
            continue
        try:
            got = measure(entry["measure"], inputs)
        except Unavailable as exc:
            row["status"] = UNAVAILABLE
            row["note"] = str(exc)
            rows.append(row)
            continue
        if not _finite(got.value):
            row["status"] = UNAVAILABLE
            row["note"] = "no matching episodes or records in this run"
            if got.k is not None:
                row["reproduced_counts"] = f"{got.k}/{got.n}"
            rows.append(row)
            continue
        sd = got.sd if "sd" in entry else None
        row["reproduced"] = _printed(got.value, sd, digits)
        if got.k is not None:
            row["reproduced_counts"] = f"{got.k}/{got.n}"
        row["difference"] = round_half_up(got.value - float(entry["value"]), digits)
        row["status"] = MATCH if row["reproduced"] == row["published"] else DIFFERS
        rows.append(row)
    return pd.DataFrame(rows)


def _printed(value: float | None, sd: float | None, digits: int) -> str:
    text = round_half_up(value, digits) if _finite(value) else "--"
    if sd is not None:
        text += " ± " + (round_half_up(sd, digits) if _finite(sd) else "--")
    return text


# ----------------------------------------------------------------- claims


def _count(frame: pd.DataFrame, **where: Any) -> int:
    return len(_filter(frame, where, "scores"))


def _o_given_s(frame: pd.DataFrame) -> float:
    matched = frame[frame["S"].astype(int) == 1]
    return float(matched["O"].mean()) if len(matched) else float("nan")


def _claim_orbit_bottleneck(inputs: Inputs) -> tuple[str, str]:
    f = inputs.cohort("factorial")
    rates = {p: _o_given_s(f[f["reference_primitive"] == p]) for p in ("orbit", "patch", "survey")}
    text = ", ".join(f"{p} {round_half_up(100 * r, 1)}%" for p, r in rates.items())
    if any(math.isnan(r) for r in rates.values()):
        return NOT_APPLICABLE, f"a group has no reference-matched selection (O|S=1: {text})"
    ok = rates["orbit"] < rates["patch"] and rates["orbit"] < rates["survey"]
    return (SUPPORTED if ok else NOT_SUPPORTED), f"O|S=1: {text}"


def _claim_matched_incomplete_all_orbit(inputs: Inputs) -> tuple[str, str]:
    f = inputs.cohort("factorial")
    fails = f[(f["S"].astype(int) == 1) & (f["O"].astype(int) == 0)]
    if fails.empty:
        return NOT_APPLICABLE, "no reference-matched incomplete episode"
    executed = fails["executed_primitive"].fillna("none").value_counts().to_dict()
    ok = set(executed) == {"orbit"}
    return (
        SUPPORTED if ok else NOT_SUPPORTED
    ), f"S=1, O=0 episodes by executed primitive: {executed}"


def _claim_patch_survey_saturate(inputs: Inputs) -> tuple[str, str]:
    f = inputs.cohort("factorial")
    rates = {p: _o_given_s(f[f["reference_primitive"] == p]) for p in ("patch", "survey")}
    text = ", ".join(f"{p} {round_half_up(100 * r, 1)}%" for p, r in rates.items())
    if any(math.isnan(r) for r in rates.values()):
        return NOT_APPLICABLE, f"a group has no reference-matched selection ({text})"
    ok = all(r == 1.0 for r in rates.values())
    return (SUPPORTED if ok else NOT_SUPPORTED), f"O|S=1: {text}"


def _claim_oj_gap(inputs: Inputs) -> tuple[str, str]:
    parts, ok = [], True
    for cohort in ("factorial", "paired_hardware"):
        f = inputs.cohort(cohort)
        gap = int(f["O"].astype(int).sum() - f["J"].astype(int).sum())
        mismatched = _count(f, S=0, O=1)
        parts.append(f"{cohort}: O-J = {gap}, (S=0,O=1) = {mismatched}")
        ok = ok and gap == mismatched and mismatched > 0
    return (SUPPORTED if ok else NOT_SUPPORTED), "; ".join(parts)


def _claim_sensitivity(inputs: Inputs) -> tuple[str, str]:
    settings = settings_by_tightness(inputs.config["scoring"]["settings"])
    overall, orbit = [], []
    for s in settings:
        f = inputs.cohort("factorial", s)
        overall.append(int(f["O"].astype(int).sum()))
        orbit.append(int(f[f["reference_primitive"] == "orbit"]["O"].astype(int).sum()))
    monotone = all(a >= b for a, b in zip(overall, overall[1:], strict=False))
    ok = monotone and overall[-1] < overall[0] and len(set(orbit)) == 1
    text = ", ".join(
        f"{s} {o} (orbit {b})" for s, o, b in zip(settings, overall, orbit, strict=True)
    )
    return (SUPPORTED if ok else NOT_SUPPORTED), f"overall O: {text}"


def _claim_target_variation(inputs: Inputs) -> tuple[str, str]:
    f = inputs.cohort("factorial")
    orbit = f[f["reference_primitive"] == "orbit"]
    if orbit.empty:
        return NOT_APPLICABLE, "no orbit-group episode"
    ranges = {}
    for by in ("target", "turbidity", "lighting"):
        rates = orbit.groupby(by)["O"].mean()
        ranges[by] = float(rates.max() - rates.min())
    ok = ranges["target"] > ranges["turbidity"] and ranges["target"] > ranges["lighting"]
    text = ", ".join(f"{k} {round_half_up(100 * v, 1)} pp" for k, v in ranges.items())
    return (SUPPORTED if ok else NOT_SUPPORTED), f"range of orbit-group O across {text}"


def _claim_instructions(inputs: Inputs) -> tuple[str, str]:
    ins, _ = _planner_value(inputs, "instruction_only", "test", "prim")
    img, _ = _planner_value(inputs, "image_only", "test", "prim")
    maj, _ = _planner_value(inputs, "majority", "test", "prim")
    ok = ins > img and ins > maj
    text = f"synth Prim: instruction-only {ins:.1f}, image-only {img:.1f}, majority {maj:.1f}"
    return (SUPPORTED if ok else NOT_SUPPORTED), text


def _claim_matched_shuffled(inputs: Inputs) -> tuple[str, str]:
    parts, ok = [], True
    for metric in PLANNER_METRICS:
        a, _ = _planner_value(inputs, "full", "test", metric)
        b, _ = _planner_value(inputs, "shuffled", "test", metric)
        parts.append(f"{metric} {a:.1f} vs {b:.1f}")
        ok = ok and a > b
    return (SUPPORTED if ok else NOT_SUPPORTED), "synth CoralPlan vs shuffled: " + ", ".join(parts)


def _claim_best_synth(inputs: Inputs) -> tuple[str, str]:
    s = inputs.planner_summary()
    prim = s[(s["split"] == "test") & (s["metric"] == "prim")].set_index("setting")["mean"]
    if "full" not in prim:
        raise Unavailable("planner scores have no full/test/prim")
    best = prim.idxmax()
    ok = prim["full"] >= prim.max()
    return (SUPPORTED if ok else NOT_SUPPORTED), f"highest synth Prim: {best} {prim.max():.1f}"


def _claim_wild(inputs: Inputs) -> tuple[str, str]:
    s = inputs.planner_summary()
    prim = s[(s["split"] == "wild") & (s["metric"] == "prim")].set_index("setting")["mean"]
    if "majority" not in prim:
        raise Unavailable("planner scores have no majority/wild/prim")
    f1_cp, _ = _planner_value(inputs, "full", "wild", "plan_f1")
    f1_maj, _ = _planner_value(inputs, "majority", "wild", "plan_f1")
    ok = prim["majority"] >= prim.max() and f1_cp > f1_maj
    text = (
        f"wild Prim: best {prim.idxmax()} {prim.max():.1f}, majority {prim['majority']:.1f}; "
        f"Plan-F1 CoralPlan {f1_cp:.1f} vs majority {f1_maj:.1f}"
    )
    return (SUPPORTED if ok else NOT_SUPPORTED), text


def constant_macro_f1_bound(references: pd.DataFrame) -> float:
    """Highest Plan-F1 (mean per-slot macro-F1) any constant plan can reach on these
    references: a constant answer c scores F1 = 2p/(1+p) on c (p its share) and 0 on
    the other K-1 present values, so a slot's macro-F1 is at most max_c 2p_c/(1+p_c)/K."""
    bounds = []
    for slot in vocab.PLAN_SLOTS:
        shares = references[slot].value_counts(normalize=True)
        bounds.append(float((2 * shares / (1 + shares)).max()) / len(shares))
    return 100.0 * float(np.mean(bounds))


def _claim_majority_plan_f1(inputs: Inputs) -> tuple[str, str]:
    """Which Plan-F1 variant, if either, gives the paper's majority-class row."""
    published = {
        n["measure"]["split"]: float(n["value"])
        for n in load_published()["numbers"].values()
        if (n.get("measure") or {}).get("setting") == "majority"
        and n["measure"].get("metric") == "plan_f1"
    }
    parts, matches = [], {"macro": True, "micro": True}
    for split, paper in sorted(published.items()):
        macro, _ = _planner_value(inputs, "majority", split, "plan_f1")
        micro, _ = _planner_value(inputs, "majority", split, "plan_f1_micro")
        for name, value in (("macro", macro), ("micro", micro)):
            matches[name] &= round_half_up(value, 1) == f"{paper:.1f}"
        text = f"{split}: paper {paper:.1f}, macro {macro:.1f}, micro {micro:.1f}"
        if split in inputs.splits:
            bound = constant_macro_f1_bound(scorable(inputs.splits[split]))
            text += f" (no constant plan exceeds macro {bound:.1f} here)"
        parts.append(text)
    which = [k for k, v in matches.items() if v]
    verdict = (
        f"reproduced by the {' and '.join(which)} variant"
        if which
        else "reproduced by neither variant on these splits"
    )
    return (SUPPORTED if "macro" in which else NOT_SUPPORTED), "; ".join(parts) + f": {verdict}"


def _claim_no_near_duplicates(inputs: Inputs) -> tuple[str, str]:
    n = measure({"source": "dhash", "stat": "n_near_duplicates"}, inputs).value
    d = measure({"source": "dhash", "stat": "min_distance"}, inputs).value
    return (
        SUPPORTED if n == 0 else NOT_SUPPORTED
    ), f"{int(n)} pairs within the limit; min {int(d)}"


def _claim_hardware_below_sim(inputs: Inputs) -> tuple[str, str]:
    sim, hw = inputs.cohort("paired_sim"), inputs.cohort("paired_hardware")
    vals = {m: (sim[m].astype(int).mean(), hw[m].astype(int).mean()) for m in ("O", "J")}
    ok = all(h <= s for s, h in vals.values())
    text = ", ".join(
        f"{m}: sim {round_half_up(100 * s, 1)}%, hardware {round_half_up(100 * h, 1)}%"
        for m, (s, h) in vals.items()
    )
    return (SUPPORTED if ok else NOT_SUPPORTED), text


def _claim_target_ordering(inputs: Inputs) -> tuple[str, str]:
    sim = inputs.cohort("paired_sim").groupby("target")["O"].mean()
    hw = inputs.cohort("paired_hardware").groupby("target")["O"].mean()
    targets = sorted(set(sim.index) & set(hw.index))
    if len(targets) < 2:
        return NOT_APPLICABLE, "fewer than two targets on both platforms"
    opposite = [
        (a, b)
        for i, a in enumerate(targets)
        for b in targets[i + 1 :]
        if (sim[a] - sim[b]) * (hw[a] - hw[b]) < 0
    ]
    text = "; ".join(
        f"{t} {round_half_up(100 * sim[t], 1)}/{round_half_up(100 * hw[t], 1)}" for t in targets
    )
    verdict = SUPPORTED if not opposite else NOT_SUPPORTED
    return verdict, f"O sim/hardware by target: {text}; opposite orderings: {opposite or 'none'}"


def _claim_criteria_separate(inputs: Inputs) -> tuple[str, str]:
    counts = np.zeros(4, dtype=int)
    for cohort in ("paired_sim", "paired_hardware"):
        f = inputs.cohort(cohort)
        counts += four_way_counts(f["keeping_pass"].astype(int), f["coverage_pass"].astype(int))
    ok = counts[1] > 0 and counts[2] > 0
    text = "pooled (both, keeping only, coverage only, neither) = " + str(
        tuple(int(c) for c in counts)
    )
    return (SUPPORTED if ok else NOT_SUPPORTED), text


def _claim_execution_follows(inputs: Inputs) -> tuple[str, str]:
    parts, ok, seen = [], True, False
    for cohort in ("factorial", "paired_sim", "paired_hardware"):
        try:
            f = inputs.cohort(cohort)
        except Unavailable:
            continue
        seen = True
        ex = f[f["executable"].astype(bool)]
        bad = int((~_same(ex["executed_primitive"], ex["predicted_primitive"])).sum())
        parts.append(f"{cohort}: {bad}/{len(ex)} executable episodes deviate")
        ok = ok and bad == 0
    if not seen:
        raise Unavailable("no execution scores")
    return (SUPPORTED if ok else NOT_SUPPORTED), "; ".join(parts)


def _claim_action_disagreements(inputs: Inputs) -> tuple[str, str]:
    pairs = inputs.pairs()
    differ = pairs[~_same(pairs["executed_primitive_sim"], pairs["executed_primitive_hw"])]
    if differ.empty:
        return NOT_APPLICABLE, "no pair executes different actions"
    same_o = int((differ["O_sim"].astype(int) == differ["O_hw"].astype(int)).sum())
    ok = same_o == len(differ)
    return (
        SUPPORTED if ok else NOT_SUPPORTED
    ), f"{same_o}/{len(differ)} action-differing pairs share O"


CLAIM_CHECKS: dict[str, Callable[[Inputs], tuple[str, str]]] = {
    "orbit_bottleneck": _claim_orbit_bottleneck,
    "matched_incomplete_all_orbit": _claim_matched_incomplete_all_orbit,
    "patch_survey_saturate": _claim_patch_survey_saturate,
    "oj_gap_is_mismatched_completions": _claim_oj_gap,
    "sensitivity_monotone": _claim_sensitivity,
    "target_variation_dominates": _claim_target_variation,
    "instructions_informative": _claim_instructions,
    "matched_beats_shuffled": _claim_matched_shuffled,
    "coralplan_best_synth": _claim_best_synth,
    "wild_majority_prim_coralplan_f1": _claim_wild,
    "majority_plan_f1_definition": _claim_majority_plan_f1,
    "no_near_duplicates": _claim_no_near_duplicates,
    "hardware_below_sim": _claim_hardware_below_sim,
    "target_ordering_shared": _claim_target_ordering,
    "criteria_separate_failures": _claim_criteria_separate,
    "execution_follows_prediction": _claim_execution_follows,
    "action_disagreements_same_O": _claim_action_disagreements,
}


def check_claims(published: Mapping[str, Any], inputs: Inputs) -> pd.DataFrame:
    rows = []
    for claim in published["claims"].values():
        check = CLAIM_CHECKS.get(claim["id"])
        if check is None:
            raise KeyError(f"claim '{claim['id']}' in published.yaml has no check in CLAIM_CHECKS")
        try:
            status, evidence = check(inputs)
        except Unavailable as exc:
            status, evidence = NOT_APPLICABLE, f"not evaluable in this run: {exc}"
        rows.append(
            {
                "id": claim["id"],
                "claim": claim["claim"],
                "check": claim["check"],
                "status": status,
                "evidence": evidence,
                "where": claim["where"],
            }
        )
    return pd.DataFrame(rows)


# ----------------------------------------------------------------- rendering

NUMBER_COLUMNS = (
    "id",
    "table",
    "row",
    "column",
    "split",
    "published",
    "published_counts",
    "reproduced",
    "reproduced_counts",
    "difference",
    "status",
    "note",
)


def render(
    numbers: pd.DataFrame, claims: pd.DataFrame, provenance: Mapping[str, Any], paper: str
) -> tuple[str, str]:
    """(Markdown, CSV) of the comparison."""
    tally = numbers["status"].value_counts().to_dict()
    claim_tally = claims["status"].value_counts().to_dict()
    num_table = Table(
        name="compare_to_paper",
        caption="Reproduced versus published numbers",
        columns=list(NUMBER_COLUMNS),
        rows=[Row([str(r[c]) for c in NUMBER_COLUMNS]) for r in numbers.to_dict("records")],
    )
    claim_cols = ["id", "status", "claim", "check", "evidence"]
    claim_table = Table(
        name="compare_to_paper_claims",
        caption="Qualitative claims of the paper, checked on the reproduction's own numbers",
        columns=claim_cols,
        rows=[Row([str(r[c]) for c in claim_cols]) for r in claims.to_dict("records")],
    )
    head = [
        "# Reproduction compared with the published paper",
        "",
        f"Paper: *{paper}*. Published numbers: `resources/paper/published.yaml`;"
        " reproduced numbers are computed from this run's scored outputs, rounded half up"
        " to the printed decimals. Difference = reproduced - published.",
        "",
        f"Data source: {provenance.get('data_source', 'unknown')}.",
        "",
        "Numbers: " + ", ".join(f"{n} {s}" for s, n in sorted(tally.items())) + ".",
        "Claims: " + ", ".join(f"{n} {s}" for s, n in sorted(claim_tally.items())) + ".",
        "",
    ]
    md = "\n".join(head) + render_md(num_table, provenance) + "\n" + render_md(claim_table, {})
    csv_claims = claims.rename(columns={"claim": "row", "evidence": "note"}).assign(
        table="claim",
        column="",
        split="",
        published="",
        published_counts="",
        reproduced="",
        reproduced_counts="",
        difference="",
    )
    all_rows = pd.concat([numbers, csv_claims], ignore_index=True)
    csv_table = Table(
        name="compare_to_paper",
        caption=num_table.caption,
        columns=list(NUMBER_COLUMNS),
        rows=[
            Row([str(r.get(c, "")) for c in NUMBER_COLUMNS]) for r in all_rows.to_dict("records")
        ],
    )
    return md, render_csv(csv_table, provenance)


def write_comparison(
    inputs: Inputs,
    out_md: str | Path,
    out_csv: str | Path,
    provenance: Mapping[str, Any],
    published_path: str | Path | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    published = load_published(published_path)
    numbers = compare_numbers(published, inputs)
    claims = check_claims(published, inputs)
    md, csv = render(numbers, claims, provenance, published["paper"])
    write_text(out_md, md)
    write_text(out_csv, csv)
    return numbers, claims


__all__ = [
    "CLAIM_CHECKS",
    "Inputs",
    "Unavailable",
    "check_claims",
    "compare_numbers",
    "format_value",
    "load_inputs",
    "measure",
    "planner_summary",
    "split_paired",
    "write_comparison",
]
