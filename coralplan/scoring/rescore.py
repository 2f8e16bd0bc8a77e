"""Scoring of the frozen simulated episode logs and Tables II/III.

Reads the logs only (never writes into the episode folders). Each named
setting of `config.scoring.settings` gives `results/scoring/<cohort>/<setting>.parquet`
with the contract's columns; thresholds apply by the *executed* primitive and
results are grouped by the *reference* primitive. Unlabelled recordings are
excluded from every score and listed.

Episodes are scored with `coralplan.scoring.metrics`. `EpisodeCache` computes
the per-frame IoUs of an episode once, so that many settings (the grids and the
orbit sweep) rescore cheaply; `score_cached` equals `metrics.score_episode`
(tested).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from coralplan import io, tables, vocab
from coralplan.scoring import metrics
from coralplan.scoring.masks import RunLists, ious_rle

SCORE_COLUMNS = [
    "episode_id", "setting", "reference_primitive", "predicted_primitive", "executed_primitive",
    "executable", "target", "turbidity", "lighting", "K", "keeping_pass", "coverage_measure",
    "coverage_pass", "S", "O", "J", "n_frames", "n_scored",
]  # fmt: skip


# The frame columns scoring reads (metrics.evaluated_frames, frame_ious, coverage).
FRAME_FLAGS = ("valid", "post_transient")
MEASURE_COLUMNS = ("azimuth_deg", "distance_m", "survey_s_m")
MASK_SHAPE = ("mask_h", "mask_w")
RLE_COLUMNS = ("obs_rle", "ref_rle")
SCORED_COLUMNS = (*FRAME_FLAGS, *MEASURE_COLUMNS, *MASK_SHAPE, *RLE_COLUMNS)


@dataclass
class EpisodeCache:
    meta: dict[str, Any]
    # The coverage columns of the evaluated frames (post-transient, valid): arrays
    # (load_episode; a DataFrame a log costs more than scoring it), or a DataFrame.
    scored: pd.DataFrame | Mapping[str, np.ndarray]
    ious: np.ndarray  # IoU_t of each evaluated frame
    n_frames: int


def episode_meta(path: str | Path, schema=None) -> dict[str, Any]:
    """The `coralplan.episode` metadata of a frozen log (from its footer only, or
    from its arrow `schema` when the file is open already)."""
    schema = pq.read_schema(path) if schema is None else schema
    raw = (schema.metadata or {}).get(b"coralplan.episode")
    if raw is None:
        raise ValueError(f"{path}: no 'coralplan.episode' metadata; not an episode log")
    return json.loads(raw)


def load_episode(path: str | Path) -> EpisodeCache:
    path = Path(path)
    # One open for metadata and frames, and only the columns scoring reads: rescoring
    # time is mostly file reading; the RLE runs stay arrow buffers (no object a frame).
    with pq.ParquetFile(path) as parquet:
        schema = parquet.schema_arrow
        meta = episode_meta(path, schema)
        missing = [c for c in SCORED_COLUMNS if c not in schema.names]
        if missing:
            raise ValueError(f"{path}: episode log lacks columns {missing}")
        table = parquet.read(columns=list(SCORED_COLUMNS), use_threads=False)
    column = {
        c: table.column(c).to_numpy(zero_copy_only=False)
        for c in (*FRAME_FLAGS, *MEASURE_COLUMNS, *MASK_SHAPE)
    }
    keep = metrics.evaluated(column["valid"], column["post_transient"])
    scored = {c: column[c][keep] for c in MEASURE_COLUMNS}
    obs = RunLists.from_arrow(table.column("obs_rle").filter(keep))
    ref = RunLists.from_arrow(table.column("ref_rle").filter(keep))
    shapes = metrics.mask_shapes(column["mask_h"][keep], column["mask_w"][keep])
    return EpisodeCache(meta, scored, ious_rle(obs, ref, shapes), table.num_rows)


def score_cached(ep: EpisodeCache, criteria: metrics.Criteria) -> dict[str, Any]:
    """`metrics.score_episode` on a cached episode (same rules, IoUs computed once)."""
    meta = ep.meta
    executed = meta.get("executed_primitive") if meta.get("executable") else None
    n_scored = len(ep.ious)
    k = metrics.target_keeping(ep.ious, criteria.iou_threshold) if n_scored else 0.0
    keeping = k >= criteria.keeping_threshold
    cov_pass, measure = metrics.coverage(executed, ep.scored, criteria)
    predicted = metrics.selected_primitive(meta)
    out = metrics.episode_outcome(
        meta["reference_primitive"],
        predicted,
        bool(meta.get("executable")),
        keeping,
        cov_pass,
    )
    return {
        "episode_id": meta["episode_id"],
        "setting": criteria.name,
        "reference_primitive": meta["reference_primitive"],
        "predicted_primitive": predicted,
        "executed_primitive": executed,
        "executable": bool(meta.get("executable")),
        "target": meta.get("target"),
        "turbidity": meta.get("turbidity"),
        "lighting": meta.get("lighting"),
        "K": k,
        "keeping_pass": bool(keeping),
        "coverage_measure": measure,
        "coverage_pass": bool(cov_pass),
        **out,
        "n_frames": ep.n_frames,
        "n_scored": int(n_scored),
    }


def is_labelled(meta: Mapping[str, Any]) -> bool:
    return bool(meta.get("labelled", True))


def split_labelled(
    episodes: Iterable[EpisodeCache],
) -> tuple[list[EpisodeCache], list[EpisodeCache]]:
    labelled, unlabelled = [], []
    for ep in episodes:
        (labelled if is_labelled(ep.meta) else unlabelled).append(ep)
    return labelled, unlabelled


def score_all(episodes: list[EpisodeCache], criteria: metrics.Criteria) -> pd.DataFrame:
    rows = [score_cached(ep, criteria) for ep in episodes]
    df = pd.DataFrame(rows, columns=SCORE_COLUMNS)
    order = {p: i for i, p in enumerate(vocab.PRIMITIVES)}
    df["_o"] = df["reference_primitive"].map(order)
    return (
        df.sort_values(["_o", "episode_id"], kind="stable")
        .drop(columns="_o")
        .reset_index(drop=True)
    )


def unlabelled_listing(metas: list[Mapping[str, Any]]) -> pd.DataFrame:
    """One row per unlabelled recording (`metas`: their episode metadata)."""
    cols = ["episode_id", "target", "turbidity", "lighting", "task_text", "predicted_primitive",
            "executed_primitive", "executable"]  # fmt: skip
    return pd.DataFrame([{c: meta.get(c) for c in cols} for meta in metas], columns=cols)


# ----------------------------------------------------------------- tables
def groups(scores: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    out = []
    for prim in vocab.PRIMITIVES:
        sel = scores[scores["reference_primitive"] == prim]
        if len(sel):
            out.append((vocab.label("primitive", prim).capitalize(), sel))
    out.append(("Overall", scores))
    return out


def execution_table(
    scores: pd.DataFrame, name: str = "exec", planner: str = "", kind: str = ""
) -> tables.Table:
    """Table II of one cohort. `kind` is the planner's kind; `reference` (the
    executor-only cohort, coralplan.sim.plans) gets its own caption."""
    who = f" Planner: {planner}." if planner else ""
    if kind == "reference":
        caption = (
            "Executor only (reference primitive): simulated outcomes grouped by reference "
            "primitive when every episode executes its reference primitive, so selection "
            "match is 100 by construction and $O\\mid S=1$ and Joint equal observation "
            "completion; observation completion and mean $K$ measure the executor (mapper, "
            "controller, vehicle, tank) apart from selection. Mean $K$ averages episode-level "
            f"target-keeping scores. All rates are percentages.{who}"
        )
    else:
        caption = (
            "Simulated outcomes grouped by reference primitive. Observation completion ignores "
            "selection agreement; Joint requires both. $O\\mid S=1$ is the observation-completion "
            "rate among episodes with reference-matched selections. Mean $K$ averages "
            "episode-level target-keeping scores; the executor-only columns are measured on the "
            f"primitives this planner selected. All rates are percentages.{who}"
        )
    t = tables.Table(
        name=name,
        caption=caption,
        columns=[
            "Reference",
            "Ep.",
            "Obs. compl.",
            "Target (mean K)",
            "Select match",
            "O|S=1",
            "Joint success",
        ],  # fmt: skip
        colspec="@{}lcccccc@{}",
        tex_header=[
            r" & & \multicolumn{2}{c}{Executor only} & \multicolumn{3}{c}{Semantic decomposition} \\",
            r"\cmidrule(lr){3-4}\cmidrule(lr){5-7}",
            r"Reference & Ep. & Obs. & Target & Select & $O\mid S=1$ & Joint \\",
            r" & & compl. & (mean $K$) & match & & success \\",
        ],
    )
    for label, sel in groups(scores):
        s = metrics.summarise_outcomes(sel)
        t.add(
            label,
            s["n"],
            tables.fmt_pct(s["O"]),
            tables.fmt_pct(s["mean_K"]),
            tables.fmt_pct(s["S"]),
            tables.fmt_pct(s["O_given_S"]),
            tables.fmt_pct(s["J"]),
            bold=(6,),
            rule_before=label == "Overall",
        )
    t.notes = [
        "Four-way counts (S=1,O=1), (1,0), (0,1), (0,0): "
        + "; ".join(
            f"{label} {metrics.summarise_outcomes(sel)['four_way']}"
            for label, sel in groups(scores)
        )
    ]
    return t


def counts_frame(scores: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for label, sel in groups(scores):
        s = metrics.summarise_outcomes(sel)
        so, s1, o1, none = s["four_way"]
        k_pass = int(sel["keeping_pass"].sum())
        c_pass = int(sel["coverage_pass"].sum())
        rows.append(dict(group=label, n=s["n"], n_O=s["n_O"], n_S=s["n_S"], n_J=s["n_J"],
                         S1_O1=so, S1_O0=s1, S0_O1=o1, S0_O0=none, keeping_pass=k_pass,
                         coverage_pass=c_pass, mean_K=s["mean_K"],
                         n_non_executable=int((~sel["executable"].astype(bool)).sum())))  # fmt: skip
    return pd.DataFrame(rows)


def sensitivity_table(
    per_setting: Mapping[str, pd.DataFrame], settings: Mapping[str, Any]
) -> tables.Table:
    t = tables.Table(
        name="sensitivity",
        caption=(
            "Observation completion under jointly tightened patch and survey criteria on the same "
            "frozen episodes. Patch standoff remains 0.30 m; $\\epsilon_p$ and $L_s$ are in metres. "
            "Survey uses strict $>L_s$. The orbit criterion and target keeping remain fixed."
        ),
        columns=["Setting", "rho_p", "epsilon_p", "L_s", "Overall O"],
        colspec="@{}lcccc@{}",
        tex_header=[r"Setting & $\rho_p$ & $\epsilon_p$ & $L_s$ & Overall $O$ \\"],
    )
    for name, scores in per_setting.items():
        th = settings[name]
        n, k = len(scores), int(scores["O"].sum())
        t.add(
            name,
            f"{th['patch_min_fraction']:.2f}",
            f"{th['patch_tolerance_m']:.2f}",
            f"{th['survey_min_span_m']:.2f}",
            f"{k}/{n} ({tables.fmt_pct(k / n if n else float('nan'))}%)",
        )
    return t


def group_counts_by_setting(per_setting: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    rows = []
    for name, scores in per_setting.items():
        for label, sel in groups(scores):
            rows.append(dict(setting=name, group=label, n=len(sel), n_O=int(sel["O"].sum())))
    return pd.DataFrame(rows)


def grids(
    episodes: list[EpisodeCache], scoring_cfg: Mapping[str, Any], sens: Mapping[str, Any]
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-parameter grids (one parameter varied, the others at the main setting) and
    the orbit-threshold sweep, as observation-completion counts per reference group."""
    main = metrics.Criteria.from_config(scoring_cfg)
    grid_rows, sweep_rows = [], []
    for param in ("patch_min_fraction", "patch_tolerance_m", "survey_min_span_m"):
        for value in sens[param]:
            crit = dataclasses.replace(main, name=f"{param}={value}", **{param: float(value)})
            scores = score_all(episodes, crit)
            for label, sel in groups(scores):
                grid_rows.append(dict(parameter=param, value=float(value), group=label,
                                      n=len(sel), n_O=int(sel["O"].sum()),
                                      n_J=int(sel["J"].sum())))  # fmt: skip
    for value in sens["orbit_min_span_deg"]:
        crit = dataclasses.replace(main, name=f"orbit={value}", orbit_min_span_deg=float(value))
        scores = score_all(episodes, crit)
        for label, sel in groups(scores):
            sweep_rows.append(dict(orbit_min_span_deg=float(value), group=label, n=len(sel),
                                   n_O=int(sel["O"].sum()), n_J=int(sel["J"].sum())))  # fmt: skip
    return pd.DataFrame(grid_rows), pd.DataFrame(sweep_rows)


# ----------------------------------------------------------------- per target and condition
CONDITION_TITLES = (("target", "By target"), ("turbidity", "By turbidity"),
                    ("lighting", "By lighting"))  # fmt: skip


def cohort_label(planner: str, kind: str) -> str:
    return f"Executor only ({planner})" if kind == "reference" else f"Planner {planner}"


def targets_table(
    cohorts: Sequence[tuple[str, str, pd.DataFrame]],
    orders: Mapping[str, Sequence[str]],
) -> tables.Table:
    """Observation completion per target, turbidity and lighting level (Table II's
    companion): for each cohort (planner name, kind, scores of the main setting), the
    completed episodes of each reference group and overall. Executor-only cohorts
    (kind reference) come first; levels follow `orders` (the config's), not the
    alphabet. Every cohort must hold the same episodes."""
    if not cohorts:
        raise ValueError("execution_targets: no cohort given")
    cohorts = sorted(cohorts, key=lambda c: c[1] != "reference")  # stable: config order
    ids = None
    for planner, _, scores in cohorts:
        got = sorted(scores["episode_id"])
        if ids is not None and got != ids:
            raise ValueError(f"execution_targets: cohort {planner!r} holds other episodes")
        ids = got
    first = cohorts[0][2]
    prims = [p for p in vocab.PRIMITIVES if p in set(first["reference_primitive"])]
    labels = [vocab.label("primitive", p).capitalize() for p in prims]
    columns = ["Level", "Ep."]
    header_top, rules = [], []
    for i, (planner, kind, _) in enumerate(cohorts):
        columns += [f"{cohort_label(planner, kind)}: {g}" for g in [*labels, "Overall"]]
        start = 3 + i * (len(prims) + 1)
        header_top.append(
            f"\\multicolumn{{{len(prims) + 1}}}{{c}}"
            f"{{{tables.tex_escape(cohort_label(planner, kind))}}}"
        )
        rules.append(f"\\cmidrule(lr){{{start}-{start + len(prims)}}}")
    sub = " & ".join(["Level", "Ep.", *([*labels, "Overall"] * len(cohorts))])
    t = tables.Table(
        name="execution_targets",
        caption=(
            "Observation completion per target, turbidity and lighting level, per reference "
            "group (completed/episodes) and overall (percentage, completed/episodes), "
            "for the executor-only cohort (every episode executes its reference "
            "primitive) and each planner (main setting)."
        ),
        columns=columns,
        colspec="@{}lc" + "c" * (len(columns) - 2) + "@{}",
        tex_header=[
            "& & " + " & ".join(header_top) + r" \\",
            "".join(rules),
            sub + r" \\",
        ],  # fmt: skip
    )

    def cells(sel_by_cohort: list[pd.DataFrame]) -> list[str]:
        out = [str(len(sel_by_cohort[0]))]
        for sel in sel_by_cohort:
            for prim in prims:
                grp = sel[sel["reference_primitive"] == prim]
                out.append(f"{int(grp['O'].sum())}/{len(grp)}")
            out.append(tables.fmt_count(int(sel["O"].sum()), len(sel)))
        return out

    for cond, title in CONDITION_TITLES:
        t.section(title)
        for level in tables.ordered_levels(first[cond], orders.get(cond, ())):
            sels = [scores[scores[cond].astype(str) == level] for _, _, scores in cohorts]
            t.add(level, *cells(sels))
    t.section("All episodes")
    t.add("All", *cells([scores for _, _, scores in cohorts]))
    return t


# ----------------------------------------------------------------- assumptions


def _label(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_label(v) for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


def assumptions_table(
    entries: Sequence[Mapping[str, Any]],
    scores: Mapping[tuple[str, str, str], pd.DataFrame],
    labels: Mapping[str, Sequence[str]],
    settings_order: Sequence[str],
    main: str,
    current: Mapping[str, Any],
    decides_pp: float,
) -> tuple[tables.Table, pd.DataFrame]:
    """Executor-only observation completion under each value of each assumption.

    `scores[(name, value label, setting)]`: the cohort's scores; `labels[name]`: the
    value labels in the order of `entry['values']`; `current[name]`: the config's own
    value. Per value: completion per reference group and overall at the main setting
    (Table II) and overall at every other setting, loosest to tightest (Table III). The
    last section gives each assumption's range across its values (max - min, percentage
    points); a range over `decides_pp` is starred: that assumption decides that number.
    Returns the table and its long form (one row per assumption, value, setting, group).
    """
    others = [s for s in settings_order if s != main]
    long_rows = []
    for entry in entries:
        for value, label in zip(entry["values"], labels[entry["name"]], strict=True):
            for setting in settings_order:
                sc = scores[(entry["name"], label, setting)]
                for group, sel in groups(sc):
                    long_rows.append(dict(
                        assumption=entry["name"], key=f"sim.{entry['key']}", value=label,
                        config_value=bool(value == current.get(entry["name"])),
                        setting=setting, group=group, n=len(sel), n_O=int(sel["O"].sum()),
                    ))  # fmt: skip
    long = pd.DataFrame(long_rows)
    group_names = [g for g, _ in groups(next(iter(scores.values())))]
    columns = ["Assumption", "Value", *group_names, *(f"Overall {s}" for s in others)]
    t = tables.Table(
        name="assumptions",
        caption=(
            "Assumption sensitivity (beyond the paper): executor-only observation completion "
            "(every episode executes its reference primitive) when one assumed sim value is "
            f"set across its plausible range, the rest as configured. Groups at the {main} "
            "setting (Table II); the overall completion at the other acceptance settings "
            "(Table III). The last section gives each assumption's range across its values "
            f"in percentage points; * marks a range over {decides_pp:g} points: that "
            "assumption decides the number."
        ),
        columns=columns,
        colspec="@{}ll" + "c" * (len(columns) - 2) + "@{}",
    )
    ranges = []
    for entry in entries:
        name = entry["name"]
        t.section(f"{name}: sim.{entry['key']}; range: {entry['range']}")
        mine = long[long["assumption"] == name]
        for value, label in zip(entry["values"], labels[name], strict=True):
            rows = mine[mine["value"] == label].set_index(["setting", "group"])
            cells = [rows.loc[(main, g)] for g in group_names]
            cells += [rows.loc[(s, "Overall")] for s in others]
            mark = " (config)" if value == current.get(name) else ""
            t.add(name, _label(value) + mark, *(tables.fmt_count(c.n_O, c.n) for c in cells))
        spans, decided = [], []
        for col, (setting, group) in zip(
            columns[2:], [(main, g) for g in group_names] + [(s, "Overall") for s in others],
            strict=True,
        ):  # fmt: skip
            sel = mine[(mine["setting"] == setting) & (mine["group"] == group)]
            rate = 100.0 * sel["n_O"] / sel["n"].where(sel["n"] > 0)
            span = float(rate.max() - rate.min())
            spans.append(span)
            if span > decides_pp:
                decided.append(col)
        ranges.append((name, spans, decided))
    t.section(f"Range across values (percentage points); * over {decides_pp:g}")
    for name, spans, decided in ranges:
        verdict = "decides " + ", ".join(decided) if decided else "decides nothing"
        t.add(name, verdict, *(tables.fmt_num(v) + (" *" if v > decides_pp else "")
                               for v in spans))  # fmt: skip
    t.notes = [
        "Decides Table II (a group at the main setting) or Table III (overall at a "
        "setting): "
        + (
            "; ".join(f"{n} ({', '.join(d)})" for n, _, d in ranges if d)
            or f"none (no range over {decides_pp:g} points)"
        )
    ]
    return t, long


def write_csv(path: str | Path, df: pd.DataFrame, prov: Mapping[str, Any]) -> None:
    io.write_text(
        path,
        tables.csv_provenance_header(prov)
        + df.to_csv(index=False, lineterminator="\n", float_format="%.6g"),
    )


# ----------------------------------------------------------------- margins
MARGIN_COLUMNS = [
    "cohort", "group", "measure", "setting", "threshold", "n", "min", "median", "max",
    "n_pass", "n_within_10pct",
]  # fmt: skip
NEAR_FRACTION = 0.10  # "within 10 % of the threshold": |measure - threshold| <= 0.1 threshold


def _margin_row(cohort, group, measure, setting, op, threshold, values) -> dict[str, Any]:
    v = np.asarray(values, dtype=float)
    passed = v >= threshold if op == ">=" else v > threshold
    near = np.abs(v - threshold) <= NEAR_FRACTION * abs(threshold)
    empty = v.size == 0
    return dict(
        cohort=cohort, group=group, measure=measure, setting=setting,
        threshold=f"{op} {threshold:g}", n=int(v.size),
        min=float("nan") if empty else float(v.min()),
        median=float("nan") if empty else float(np.median(v)),
        max=float("nan") if empty else float(v.max()),
        n_pass=int(passed.sum()), n_within_10pct=int(near.sum()),
    )  # fmt: skip


def margins(
    episodes: list[EpisodeCache], scoring_cfg: Mapping[str, Any], cohort: str
) -> pd.DataFrame:
    """How far one cohort's labelled episodes lie from each acceptance threshold.

    Per reference group (and Overall): K of every episode against the keeping
    threshold; and each coverage measure over the episodes that *executed* that
    primitive (thresholds apply by executed primitive, as in scoring): orbit
    sweep against `orbit_min_span_deg`, and for every named setting the patch
    hold ratio at that setting's tolerance against its rho_p and the survey span
    against its L_s (strict). Every number comes from `score_all` under the
    setting's `Criteria`, so it is the value the tables score.
    """
    main = metrics.Criteria.from_config(scoring_cfg)
    # Loosest to tightest (the config reaches jobs as key-sorted JSON).
    per_setting = {
        name: score_all(episodes, metrics.Criteria.from_config(scoring_cfg, name))
        for name in metrics.settings_by_tightness(scoring_cfg["settings"])
    }
    rows = []
    for label, sel in groups(per_setting[main.name]):
        ids = set(sel["episode_id"])
        rows.append(_margin_row(cohort, label, "K", main.name, ">=", main.keeping_threshold,
                                sel["K"]))  # fmt: skip
        orbit = sel[sel["executed_primitive"] == "orbit"]["coverage_measure"]
        rows.append(_margin_row(cohort, label, "orbit sweep (deg)", main.name, ">=",
                                main.orbit_min_span_deg, orbit))  # fmt: skip
        for name, scores in per_setting.items():
            crit = metrics.Criteria.from_config(scoring_cfg, name)
            mine = scores[scores["episode_id"].isin(ids)]
            hold = mine[mine["executed_primitive"] == "patch"]["coverage_measure"]
            rows.append(_margin_row(
                cohort, label, f"patch hold at {crit.patch_tolerance_m:g} m", name, ">=",
                crit.patch_min_fraction, hold))  # fmt: skip
        for name, scores in per_setting.items():
            crit = metrics.Criteria.from_config(scoring_cfg, name)
            mine = scores[scores["episode_id"].isin(ids)]
            span = mine[mine["executed_primitive"] == "survey"]["coverage_measure"]
            rows.append(_margin_row(cohort, label, "survey span (m)", name, ">",
                                    crit.survey_min_span_m, span))  # fmt: skip
    return pd.DataFrame(rows, columns=MARGIN_COLUMNS)


_MARGIN_DIGITS = {"K": 3, "orbit sweep (deg)": 1, "survey span (m)": 3}


def margins_table(frame: pd.DataFrame) -> tables.Table:
    """The margins of `margins` (one or more cohorts) as one table."""
    t = tables.Table(
        name="execution_margins",
        caption=(
            "Execution margins per cohort (planner) and reference group: minimum, median and "
            "maximum of each measure, how many episodes pass its threshold and how many lie "
            "within 10 percent of it ($|m - \\theta| \\le 0.1\\,\\theta$). K is taken over every "
            "labelled episode of the group; each coverage measure over the episodes that "
            "executed that primitive (n), the patch hold ratio at each setting's tolerance "
            "against its $\\rho_p$, the survey span against its $L_s$ (strict)."
        ),
        columns=[
            "Cohort",
            "Reference",
            "Measure",
            "Setting",
            "Threshold",
            "n",
            "Min",
            "Median",
            "Max",
            "Pass",
            "Within 10%",
        ],  # fmt: skip
        colspec="@{}lllllcccccc@{}",
    )
    previous = None
    for row in frame.itertuples(index=False):
        digits = _MARGIN_DIGITS.get(row.measure, 3)
        t.add(
            row.cohort, row.group, row.measure, row.setting, row.threshold, row.n,
            tables.fmt_num(row.min, digits), tables.fmt_num(row.median, digits),
            tables.fmt_num(row.max, digits), row.n_pass, row.n_within_10pct,
            rule_before=previous is not None and (row.cohort, row.group) != previous,
        )  # fmt: skip
        previous = (row.cohort, row.group)
    return t
