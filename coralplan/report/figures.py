"""The paper's figures, drawn from the stages' scored outputs (matplotlib, Agg).

Every function takes DataFrames and returns a Figure; `save_figure` writes PNG
and PDF byte-reproducibly (no timestamps, fixed SVG hash salt). Nothing here
reads a file; the command in `coralplan.report.__main__` does.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from coralplan import vocab
from coralplan.io import atomic_path
from coralplan.scoring.masks import rle_decode
from coralplan.scoring.metrics import (
    evaluated_frames,
    four_way_counts,
    frame_ious,
    orbit_span_deg,
)
from coralplan.tables import ordered_levels

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# The paper's palette (coralplan.tex \definecolor).
TEAL, BLUE, SAND, GREY = "#1d9e75", "#3465a4", "#d69840", "#5a6068"
GROUP_COLOURS = {"orbit": TEAL, "patch": SAND, "survey": BLUE, "overall": GREY}
FORMATS = ("png", "pdf")

PLATFORM_LABELS = {
    "sim": "simulation",
    "hardware_emulated": "emulated hardware (pool twin)",
    "hardware": "physical ROV",
}


@functools.cache
def pyplot():
    """matplotlib.pyplot on the Agg backend, in the figures' style. Imported on first
    use: the report's other commands (compare, verify, ...) draw nothing, and
    matplotlib is most of their start-up."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matplotlib.rcParams.update(
        {
            "svg.hashsalt": "coralplan",  # fixed ids, so SVG output is reproducible too
            "pdf.fonttype": 42,
            "font.size": 8,
            "axes.titlesize": 9,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "savefig.bbox": "tight",
        }
    )
    return plt


class FigureInputError(ValueError):
    """A figure's input lacks what it needs (names the frame and the column)."""


def _need(frame: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise FigureInputError(f"{what}: missing columns {missing}")
    if frame.empty:
        raise FigureInputError(f"{what}: no rows")


def save_figure(
    fig: Figure, paths: Sequence[str | Path], dpi: int = 200, description: str | None = None
) -> list[Path]:
    """Write the figure to each path (format from the suffix: .png or .pdf), atomically.

    `description` (provenance: config hash, data source) goes into the PNG
    `Description` and the PDF `Subject` field.
    """
    out = []
    for path in map(Path, paths):
        fmt = path.suffix.lstrip(".")
        if fmt not in FORMATS:
            raise ValueError(f"{path}: figure format must be one of {FORMATS}")
        # No wall-clock metadata: the same figure gives the same bytes.
        meta = {"Software": None} if fmt == "png" else {"CreationDate": None, "ModDate": None}
        if description:
            meta["Description" if fmt == "png" else "Subject"] = description
        with atomic_path(path, suffix=f".{fmt}") as tmp:
            fig.savefig(tmp, format=fmt, dpi=dpi, metadata=meta)
        out.append(path)
    pyplot().close(fig)
    return out


def hardware_label(platforms: Sequence[str] | None = None, label: str | None = None) -> str:
    """How the hardware side is named: 'emulated hardware (pool twin)' unless every
    episode is from the physical ROV. `label` (the hardware stage's own, from its
    output metadata) wins when given."""
    if label:
        return label
    if not platforms:
        raise FigureInputError("hardware data source unknown: no platform recorded")
    if all(p == "hardware" for p in platforms):
        return PLATFORM_LABELS["hardware"]
    return PLATFORM_LABELS["hardware_emulated"]


# ----------------------------------------------------------------- orbit sweep


def choose_orbit_episode(scores: pd.DataFrame, min_span_deg: float) -> str:
    """The episode the orbit-sweep figure shows, chosen by rule, not by eye.

    Like the paper's Fig. 1: an executed orbit that keeps the target, with the
    sweep closest below the criterion; if every such orbit meets it, the one
    with the smallest sweep. Ties go to the smaller episode id. When no episode
    executed orbit (a planner that never selects it), the first orbit-reference
    episode is shown with what it executed, so the figure still says how far
    the executed motion is from a multi-angle sweep.
    """
    _need(
        scores,
        ["episode_id", "reference_primitive", "executed_primitive", "keeping_pass"],
        "scores",
    )
    orbits = scores[scores["executed_primitive"] == "orbit"]
    if orbits.empty:
        fallback = scores[scores["reference_primitive"] == "orbit"]
        if fallback.empty:
            raise FigureInputError("scores: no episode executed orbit or has orbit as reference")
        return str(fallback["episode_id"].sort_values().iloc[0])
    _need(orbits, ["coverage_measure"], "scores")
    kept = orbits[orbits["keeping_pass"].astype(bool)]
    pool = kept if not kept.empty else orbits
    short = pool[pool["coverage_measure"] < min_span_deg]
    if not short.empty:
        pick = short.sort_values(["coverage_measure", "episode_id"], ascending=[False, True])
    else:
        pick = pool.sort_values(["coverage_measure", "episode_id"])
    return str(pick["episode_id"].iloc[0])


def orbit_sweep(
    frames: pd.DataFrame, episode: Mapping[str, Any], min_span_deg: float = 150.0
) -> Figure:
    """Target-relative azimuth against time of one episode, its span against the criterion."""
    _need(frames, ["t", "azimuth_deg", "valid", "post_transient"], "episode frames")
    scored = evaluated_frames(frames)
    if scored.empty and episode.get("executable") is False:
        # The fallback of choose_orbit_episode when no episode executed anything to
        # sweep: the figure says so instead of failing the run.
        return _not_executed_panel(episode)
    if scored.empty:
        raise FigureInputError(f"episode {episode.get('episode_id')}: no evaluated frames")
    # The span is the scoring's own number; the curve is the azimuth unwrapped
    # over all frames, with the evaluated frames drawn on top of it.
    span = orbit_span_deg(scored["azimuth_deg"])
    passed = span >= min_span_deg
    unwrapped = pd.Series(
        np.degrees(np.unwrap(np.radians(frames["azimuth_deg"].to_numpy(float)))),
        index=frames.index,
    )
    lo = float(unwrapped.loc[scored.index].min())
    hi = lo + span
    fig, ax = pyplot().subplots(figsize=(4.0, 2.8), layout="constrained")
    ax.plot(frames["t"], unwrapped, color=GREY, lw=0.8, alpha=0.5, label="all frames")
    ax.plot(scored["t"], unwrapped.loc[scored.index], color=TEAL, lw=1.4, label="evaluated frames")
    ax.axhspan(lo, hi, color=TEAL, alpha=0.10, lw=0, label="achieved span")
    ax.axhline(
        lo + min_span_deg, color=SAND, lw=1.2, label=f"criterion: lowest + {min_span_deg:g}°"
    )
    t_end = float(scored["t"].max())
    ax.annotate(
        "",
        xy=(t_end, hi),
        xytext=(t_end, lo),
        arrowprops={"arrowstyle": "<->", "color": TEAL, "lw": 0.9},
    )
    verdict = "meets" if passed else f"{min_span_deg - span:.1f}° short of"
    ax.text(
        0.02,
        0.97,
        f"span {span:.1f}° ({verdict} {min_span_deg:g}°)",
        transform=ax.transAxes,
        va="top",
        fontsize=8,
    )
    top = max(hi, lo + min_span_deg)
    bottom = float(unwrapped.min())
    ax.set_ylim(bottom - 0.05 * (top - bottom), top + 0.22 * (top - bottom))  # room for the text
    ax.set_xlabel("time since execution start (s)")
    ax.set_ylabel("target-relative azimuth (°, unwrapped)")
    executed = episode.get("executed_primitive") or "nothing (not executable)"
    if executed != "orbit":
        ax.text(0.02, 0.88, f"executed: {executed}", transform=ax.transAxes, va="top", fontsize=7)
    ax.set_title(
        f"Orbit sweep, episode {episode.get('episode_id', '?')}\n"
        f"({episode.get('target', '?')}, {PLATFORM_LABELS.get(episode.get('platform'), 'simulation')})"
    )
    ax.legend(loc="lower right", fontsize=6, frameon=False)
    return fig


def _not_executed_panel(episode: Mapping[str, Any]) -> Figure:
    """The orbit-sweep panel of an episode whose plan was not executable: no motion."""
    fig, ax = pyplot().subplots(figsize=(4.0, 2.8), layout="constrained")
    ax.set_axis_off()
    predicted = episode.get("predicted_primitive") or "no parseable primitive"
    ax.text(
        0.5,
        0.5,
        f"plan not executable (predicted: {predicted}):\n"
        "nothing was executed, so there is no sweep (O = 0).\n"
        "No episode of this cohort executed an orbit.",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=8,
    )
    ax.set_title(
        f"Orbit sweep, episode {episode.get('episode_id', '?')}\n"
        f"({episode.get('target', '?')}, {PLATFORM_LABELS.get(episode.get('platform'), 'simulation')})"
    )
    return fig


# ----------------------------------------------------------------- K/C panel

KC_CELLS = (
    ("K pass, C pass", "Observation complete", TEAL),
    ("K pass, C fail", "Insufficient coverage", SAND),
    ("K fail, C pass", "Target-keeping failure", BLUE),
    ("K fail, C fail", "Both criteria fail", GREY),
)


def kc_counts(scores: pd.DataFrame) -> tuple[int, int, int, int]:
    _need(scores, ["keeping_pass", "coverage_pass"], "scores")
    return four_way_counts(scores["keeping_pass"].astype(int), scores["coverage_pass"].astype(int))


def kc_panel(sim: pd.DataFrame, hw: pd.DataFrame, hw_label: str) -> Figure:
    """2x2 target-keeping / coverage verdict counts for simulation and hardware."""
    panels = (("simulation", kc_counts(sim), len(sim)), (hw_label, kc_counts(hw), len(hw)))
    fig, axes = pyplot().subplots(1, 2, figsize=(6.0, 2.8), layout="constrained")
    for ax, (title, counts, n) in zip(axes, panels, strict=True):
        for i, ((cell, meaning, colour), count) in enumerate(zip(KC_CELLS, counts, strict=True)):
            r, c = divmod(i, 2)
            ax.add_patch(pyplot().Rectangle((c, 1 - r), 1, 1, color=colour, alpha=0.18, lw=0))
            ax.text(c + 0.5, 1.5 - r + 0.2, cell, ha="center", va="center", fontsize=7)
            ax.text(
                c + 0.5, 1.5 - r, str(count), ha="center", va="center", fontsize=13, weight="bold"
            )
            ax.text(c + 0.5, 1.5 - r - 0.22, meaning, ha="center", va="center", fontsize=6.5)
        ax.set_xlim(0, 2)
        ax.set_ylim(0, 2)
        ax.set_xticks([0.5, 1.5], ["C pass", "C fail"])
        ax.set_yticks([1.5, 0.5], ["K pass", "K fail"])
        ax.tick_params(length=0)
        for spine in ax.spines.values():
            spine.set_visible(False)
        ax.set_title(f"{title} (n={n})")
    fig.suptitle("Target keeping and coverage verdicts, paired cohort", fontsize=9)
    return fig


# ----------------------------------------------------------------- sensitivity


def completion_table(scores_by_setting: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Observation completion (count, n, rate) per setting and reference group."""
    rows = []
    for setting, scores in scores_by_setting.items():
        _need(scores, ["reference_primitive", "O"], f"scores of setting {setting}")
        groups = [(g, f) for g, f in scores.groupby("reference_primitive", sort=False)]
        groups.sort(key=lambda gf: vocab.PRIMITIVES.index(gf[0]))
        for group, frame in [*groups, ("overall", scores)]:
            k, n = int(frame["O"].astype(int).sum()), len(frame)
            rows.append({"setting": setting, "group": group, "k": k, "n": n, "rate": k / n})
    return pd.DataFrame(rows)


def sensitivity(
    scores_by_setting: Mapping[str, pd.DataFrame], thresholds: Mapping[str, Any]
) -> Figure:
    """Observation completion under each acceptance setting (settings in the given order)."""
    table = completion_table(scores_by_setting)
    settings = list(scores_by_setting)
    groups = list(dict.fromkeys(table["group"]))
    fig, ax = pyplot().subplots(figsize=(4.6, 2.6))
    width = 0.8 / len(groups)
    x = np.arange(len(settings))
    for i, group in enumerate(groups):
        sub = table[table["group"] == group].set_index("setting").loc[settings]
        bars = ax.bar(
            x + (i - (len(groups) - 1) / 2) * width,
            100 * sub["rate"],
            width,
            color=GROUP_COLOURS.get(group, GREY),
            label=f"{group} (n={int(sub['n'].iloc[0])})",
        )
        for bar, k in zip(bars, sub["k"], strict=True):
            ax.text(
                bar.get_x() + bar.get_width() / 2,
                bar.get_height() + 1,
                str(k),
                ha="center",
                va="bottom",
                fontsize=5.5,
            )
    labels = []
    for s in settings:
        t = thresholds.get(s, {})
        labels.append(
            f"{s}\nρ={t.get('patch_min_fraction', '?')} ε={t.get('patch_tolerance_m', '?')}"
            f"\nL={t.get('survey_min_span_m', '?')}"
        )
    ax.set_xticks(x, labels, fontsize=6)
    ax.set_ylim(0, 112)
    ax.set_ylabel("observation completion (%)")
    ax.set_title("Observation completion under tightened patch/survey criteria")
    ax.legend(
        fontsize=6, frameon=False, ncol=len(groups), loc="upper center", bbox_to_anchor=(0.5, -0.32)
    )
    return fig


# ----------------------------------------------------------------- by target and condition

CONDITIONS = ("target", "turbidity", "lighting")


def completion_by_condition(
    scores: pd.DataFrame, orders: Mapping[str, Sequence[str]] | None = None
) -> Figure:
    """Observation completion per reference group across targets, turbidity and lighting,
    levels in the order of `orders` (condition -> the config's level list)."""
    _need(scores, ["reference_primitive", "O", *CONDITIONS], "scores")
    orders = orders or {}
    fig, axes = pyplot().subplots(
        1, len(CONDITIONS), figsize=(7.0, 2.6), sharey=True, layout="constrained"
    )
    groups = [p for p in vocab.PRIMITIVES if p in set(scores["reference_primitive"])]
    for ax, cond in zip(axes, CONDITIONS, strict=True):
        levels = ordered_levels(scores[cond], orders.get(cond, ()))
        x = np.arange(len(levels))
        width = 0.8 / (len(groups) + 1)
        series = [(g, scores[scores["reference_primitive"] == g]) for g in groups]
        for i, (group, frame) in enumerate([*series, ("overall", scores)]):
            rates = frame.groupby(frame[cond].astype(str))["O"].mean().reindex(levels)
            ax.bar(
                x + (i - len(groups) / 2) * width,
                100 * rates.to_numpy(float),
                width,
                color=GROUP_COLOURS.get(group, GREY),
                label=group,
            )
        ax.set_xticks(x, [str(v) for v in levels], fontsize=6, rotation=30)
        ax.set_title(f"by {cond}")
        ax.set_ylim(0, 105)
    axes[0].set_ylabel("observation completion (%)")
    axes[-1].legend(fontsize=6, frameon=False, loc="lower right")
    fig.suptitle(
        "Observation completion by target and condition (factorial simulation)", fontsize=9
    )
    return fig


# ----------------------------------------------------------------- confusion matrix

NO_PRIMITIVE = "none"  # rejected or unparseable prediction


def confusion(reference: pd.Series, predicted: pd.Series) -> pd.DataFrame:
    """Counts, rows = reference primitive, columns = predicted (plus 'none')."""
    rows = list(vocab.PRIMITIVES)
    cols = [*rows, NO_PRIMITIVE]
    pred = predicted.where(predicted.isin(rows), NO_PRIMITIVE)
    table = pd.crosstab(pd.Categorical(reference, rows), pd.Categorical(pred, cols), dropna=False)
    table.index, table.columns = rows, cols
    return table


def confusion_matrices(panels: Mapping[str, tuple[pd.Series, pd.Series]], model: str) -> Figure:
    """One confusion matrix per split (`panels`: split -> (reference, predicted))."""
    fig, axes = pyplot().subplots(
        1, len(panels), figsize=(3.2 * len(panels), 2.8), squeeze=False, layout="constrained"
    )
    for ax, (split, (ref, pred)) in zip(axes[0], panels.items(), strict=True):
        table = confusion(ref, pred)
        counts = table.to_numpy()
        share = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)
        ax.imshow(share, cmap="Greens", vmin=0, vmax=1)
        for (r, c), v in np.ndenumerate(counts):
            ax.text(
                c,
                r,
                str(v),
                ha="center",
                va="center",
                fontsize=7,
                color="white" if share[r, c] > 0.6 else "black",
            )
        labels = [vocab.label("primitive", p) for p in table.index]
        ax.set_xticks(range(len(table.columns)), [*labels, NO_PRIMITIVE], rotation=30, fontsize=6)
        ax.set_yticks(range(len(table.index)), labels, fontsize=6)
        ax.set_xlabel("predicted primitive")
        ax.set_ylabel("reference primitive")
        acc = np.trace(counts[:, : len(table.index)]) / max(counts.sum(), 1)
        ax.set_title(f"{split} (n={counts.sum()}, Prim {100 * acc:.1f}%)")
    fig.suptitle(f"Primitive confusion, {model}", fontsize=9)
    return fig


# ----------------------------------------------------------------- trajectories

NAV_COLUMNS = ("nav_x", "nav_y")  # the navigation estimate, where the runner logs one


def choose_trajectory_episodes(scores: pd.DataFrame) -> list[str]:
    """The episodes the trajectories figure shows, chosen by rule, not by eye: for each
    executed primitive (vocabulary order), the episode with the smallest coverage measure
    (the one nearest to failing or failing worst); ties go to the smaller episode id."""
    _need(scores, ["episode_id", "executed_primitive", "coverage_measure"], "scores")
    out = []
    for prim in vocab.PRIMITIVES:
        sel = scores[scores["executed_primitive"] == prim]
        if not sel.empty:
            pick = sel.sort_values(["coverage_measure", "episode_id"], na_position="last")
            out.append(str(pick["episode_id"].iloc[0]))
    if not out:
        raise FigureInputError("scores: no episode executed a primitive")
    return out


def _draw_tank(ax, pool_m: tuple[float, float], footprints: Mapping[str, np.ndarray]) -> None:
    hl, hw = pool_m[0] / 2, pool_m[1] / 2
    ax.add_patch(pyplot().Rectangle((-hl, -hw), 2 * hl, 2 * hw, fill=False, ec=GREY, lw=2.0))
    for tid, poly in footprints.items():
        poly = np.asarray(poly, float)
        ax.add_patch(pyplot().Polygon(poly, closed=True, fc=SAND, ec="#8a5a1c", alpha=0.55, lw=0.6))
        cx, cy = poly.mean(axis=0)
        ax.text(cx, cy, tid, ha="center", va="center", fontsize=6, clip_on=True)


def trajectories(
    episodes: Sequence[tuple[pd.DataFrame, Mapping[str, Any]]],
    pool_m: tuple[float, float],
    footprints: Mapping[str, np.ndarray],
) -> Figure:
    """Top-down paths of a few episodes in the tank: an overview of the pool (walls,
    colony footprints, every episode's true camera path), then one zoomed panel per
    episode with the true camera path (`cam_x/cam_y`), the commanded camera path
    (`cmd_x/cmd_y`), the true vehicle centre (`veh_x/veh_y`) and, where the log has
    them, the navigation estimate the controller acted on (`nav_x/nav_y`)."""
    if not episodes:
        raise FigureInputError("trajectories: no episodes given")
    for frames, meta in episodes:
        _need(frames, ["cam_x", "cam_y", "cmd_x", "cmd_y", "veh_x", "veh_y"],
              f"episode {meta.get('episode_id')} frames")  # fmt: skip
    n = len(episodes) + 1
    fig, axes = pyplot().subplots(1, n, figsize=(2.6 * n + 1.4, 3.0), layout="constrained")
    colours = [TEAL, BLUE, SAND, GREY]
    overview = axes[0]
    _draw_tank(overview, pool_m, footprints)
    for i, (frames, meta) in enumerate(episodes):
        overview.plot(frames["cam_x"], frames["cam_y"], color=colours[i % 4], lw=1.0,
                      label=str(meta.get("episode_id")))  # fmt: skip
    hl, hw = pool_m[0] / 2, pool_m[1] / 2
    overview.set_xlim(-hl - 0.3, hl + 0.3)
    overview.set_ylim(-hw - 0.3, hw + 0.3)
    overview.set_title(f"pool {pool_m[0]:g} m x {pool_m[1]:g} m (true camera paths)")
    overview.legend(fontsize=5, frameon=False, loc="upper left")
    for ax, (frames, meta) in zip(axes[1:], episodes, strict=True):
        _draw_tank(ax, pool_m, footprints)
        ax.plot(frames["cmd_x"], frames["cmd_y"], color=GREY, lw=1.0, ls="--", label="commanded")
        ax.plot(frames["cam_x"], frames["cam_y"], color=TEAL, lw=1.3, label="true camera")
        ax.plot(frames["veh_x"], frames["veh_y"], color=BLUE, lw=0.7, alpha=0.7,
                label="true vehicle centre")  # fmt: skip
        points = [frames[["cam_x", "cam_y"]].to_numpy(), frames[["cmd_x", "cmd_y"]].to_numpy()]
        if all(c in frames.columns and frames[c].notna().any() for c in NAV_COLUMNS):
            ax.plot(frames["nav_x"], frames["nav_y"], color="#b03a2e", lw=0.8, ls=":",
                    label="navigation estimate")  # fmt: skip
            points.append(frames[list(NAV_COLUMNS)].to_numpy())
        else:
            ax.text(0.02, 0.02, "no navigation estimate logged", transform=ax.transAxes,
                    fontsize=5.5, color=GREY)  # fmt: skip
        ax.plot(frames["cam_x"].iloc[0], frames["cam_y"].iloc[0], "o", color=TEAL, ms=3)
        pts = np.concatenate([p[np.isfinite(p).all(axis=1)] for p in points])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.3) + 0.35
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        executed = meta.get("executed_primitive") or "nothing"
        ax.set_title(f"{meta.get('episode_id')}\nexecuted: {executed}", fontsize=7)
        ax.legend(fontsize=5, frameon=False, loc="upper right")
    for ax in axes:
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.tick_params(labelsize=6)
    axes[0].set_ylabel("y (m)")
    fig.suptitle("Top-down trajectories in the tank (walls, colony footprints)", fontsize=9)
    return fig


# ----------------------------------------------------------------- failures

# Failure kinds: the criterion an episode fails (an episode failing two is in both).
# keeping: K below its threshold (executed episodes); sweep / hold / span: the
# coverage of an executed orbit / patch / survey; non-executable: no executed
# primitive, O = 0 by rule.
FAILURE_KINDS = ("keeping", "sweep", "hold", "span", "non-executable")
COVERAGE_KIND = {"orbit": "sweep", "patch": "hold", "survey": "span"}
OBS_RGB, REF_RGB, BOTH_RGB, BACK_RGB = (
    np.array([0x1D, 0x9E, 0x75]),  # observed only (teal)
    np.array([0xD6, 0x98, 0x40]),  # reference only (sand)
    np.array([0xF2, 0xF2, 0xF2]),  # both
    np.array([0x2B, 0x2E, 0x33]),  # neither
)


def failure_kinds(row: Mapping[str, Any]) -> list[str]:
    """The failure kinds of one scored episode (empty when O = 1)."""
    if not bool(row["executable"]):
        return ["non-executable"]
    kinds = [] if bool(row["keeping_pass"]) else ["keeping"]
    kind = COVERAGE_KIND.get(row["executed_primitive"])
    if kind is not None and not bool(row["coverage_pass"]):
        kinds.append(kind)
    return kinds


def choose_failure_episodes(
    scores: Mapping[str, pd.DataFrame], per_kind: int = 2
) -> dict[str, list[tuple[str, str]]]:
    """(cohort, episode_id) of up to `per_kind` failed episodes of each kind, by rule: the
    failures of every cohort (in the given order) sorted by their measure (K for keeping,
    the coverage measure for sweep, hold and span; none for non-executable), then by
    cohort and episode id, and picked evenly from the worst to the nearest miss."""
    found: dict[str, list[tuple[float, int, str, str]]] = {k: [] for k in FAILURE_KINDS}
    need = ["episode_id", "executable", "keeping_pass", "coverage_pass", "executed_primitive",
            "K", "coverage_measure"]  # fmt: skip
    for c, (cohort, frame) in enumerate(scores.items()):
        _need(frame, need, f"scores of {cohort}")
        for row in frame.to_dict("records"):
            for kind in failure_kinds(row):
                measure = {"keeping": row["K"], "non-executable": 0.0}.get(
                    kind, row["coverage_measure"]
                )
                found[kind].append((float(measure), c, str(row["episode_id"]), cohort))
    out = {}
    for kind, items in found.items():
        items.sort()
        if len(items) > per_kind:
            picks = sorted({int(round(i)) for i in np.linspace(0, len(items) - 1, per_kind)})
            items = [items[i] for i in picks]
        out[kind] = [(cohort, eid) for _, _, eid, cohort in items]
    return out


def mask_overlay(frame: Mapping[str, Any]) -> np.ndarray:
    """RGB image of one logged frame's observed and reference masks (decoded from the
    log's RLE at the logged mask size; the camera pixels themselves are not logged)."""
    shape = (int(frame["mask_h"]), int(frame["mask_w"]))
    obs = rle_decode(frame["obs_rle"], shape)
    ref = rle_decode(frame["ref_rle"], shape)
    obs = np.zeros(shape, bool) if obs is None else obs
    ref = np.zeros(shape, bool) if ref is None else ref
    img = np.empty((*shape, 3), dtype=np.uint8)
    img[...] = BACK_RGB
    img[obs & ~ref] = OBS_RGB
    img[ref & ~obs] = REF_RGB
    img[obs & ref] = BOTH_RGB
    return img


def _shown_frame(kind: str, frames: pd.DataFrame, ious: np.ndarray, crit) -> int:
    """Position (in `frames`) of the frame a failure panel shows, by rule: keeping and
    non-executable the lowest IoU, hold the largest standoff error, sweep and span the
    last frame (where the motion ended); ties the earliest."""
    if kind == "hold":
        err = np.abs(frames["distance_m"].to_numpy(float) - crit.patch_standoff_m)
        return int(np.nanargmax(err)) if np.isfinite(err).any() else 0
    if kind in ("sweep", "span"):
        return len(frames) - 1
    return int(np.argmin(ious))


def _measure_panel(ax, kind: str, frames: pd.DataFrame, ious: np.ndarray, crit, row) -> str:
    """Draw the measure of `kind` against its threshold over time; return the verdict."""
    t = frames["t"].to_numpy(float)
    if kind in ("keeping", "non-executable"):
        ax.plot(t, ious, color=TEAL, lw=1.0, marker=".", ms=2)
        ax.axhline(crit.iou_threshold, color=SAND, lw=1.0, label=f"IoU {crit.iou_threshold:g}")
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel("IoU$_t$", fontsize=6)
        if kind == "non-executable":
            return "not executable: O = 0 by rule"
        return f"K {row['K']:.2f} < {crit.keeping_threshold:g}"
    if kind == "sweep":
        az = np.degrees(np.unwrap(np.radians(frames["azimuth_deg"].to_numpy(float))))
        rel = az - np.nanmin(az)
        ax.plot(t, rel, color=TEAL, lw=1.0)
        ax.axhline(crit.orbit_min_span_deg, color=SAND, lw=1.0)
        ax.set_ylabel("azimuth - lowest (°)", fontsize=6)
        return f"span {row['coverage_measure']:.1f}° < {crit.orbit_min_span_deg:g}°"
    if kind == "hold":
        err = np.abs(frames["distance_m"].to_numpy(float) - crit.patch_standoff_m)
        ax.plot(t, 100 * err, color=TEAL, lw=1.0)
        ax.axhline(100 * crit.patch_tolerance_m, color=SAND, lw=1.0)
        ax.set_ylabel("|d - d*| (cm)", fontsize=6)
        return (
            f"hold {row['coverage_measure']:.2f} < {crit.patch_min_fraction:g} "
            f"within {100 * crit.patch_tolerance_m:g} cm"
        )
    s = frames["survey_s_m"].to_numpy(float)
    ax.plot(t, s - np.nanmin(s), color=TEAL, lw=1.0)
    ax.axhline(crit.survey_min_span_m, color=SAND, lw=1.0)
    ax.set_ylabel("s - lowest (m)", fontsize=6)
    return f"span {row['coverage_measure']:.2f} m ≤ {crit.survey_min_span_m:g} m"


def failures(
    chosen: Mapping[str, Sequence[tuple[str, pd.DataFrame, Mapping[str, Any], Mapping[str, Any]]]],
    criteria,
    cohorts: Sequence[str] = (),
) -> Figure:
    """A few failed episodes of each kind (`chosen`: kind -> [(cohort, frames, episode
    metadata, score row)]): per episode the masks of one frame (observed, reference) and the
    failing measure over the scored frames against its threshold (`criteria`: the main
    setting's `metrics.Criteria`). A kind without an episode says so."""
    per_kind = max([1, *(len(v) for v in chosen.values())])
    fig, axes = pyplot().subplots(
        len(FAILURE_KINDS), 2 * per_kind, figsize=(3.3 * per_kind + 0.4, 1.75 * len(FAILURE_KINDS)),
        squeeze=False, layout="constrained", gridspec_kw={"width_ratios": [1, 1.5] * per_kind},
    )  # fmt: skip
    where = ", ".join(cohorts) if cohorts else "the cohorts read"
    for r, kind in enumerate(FAILURE_KINDS):
        episodes = chosen.get(kind, [])
        row_axes = axes[r]
        if not episodes:
            for ax in row_axes:
                ax.axis("off")
            # Out of the layout: the sentence runs across the row's empty axes.
            row_axes[0].text(0.0, 0.5, f"{kind}: no failed episode of this kind in {where}",
                             transform=row_axes[0].transAxes, fontsize=7, va="center",
                             in_layout=False)  # fmt: skip
        for i in range(per_kind):
            img_ax, plot_ax = row_axes[2 * i], row_axes[2 * i + 1]
            if i >= len(episodes):
                if episodes:
                    img_ax.axis("off")
                    plot_ax.axis("off")
                continue
            cohort, frames, meta, score = episodes[i]
            _need(frames, ["t", "valid", "post_transient", "obs_rle", "ref_rle", "mask_h",
                           "mask_w"], f"episode {meta.get('episode_id')} frames")  # fmt: skip
            # The frames the measure is taken on; a non-executable episode scores none,
            # so its logged (valid) frames are drawn.
            shown = evaluated_frames(frames)
            if shown.empty:
                shown = frames[frames["valid"].astype(bool)]
            if shown.empty:
                shown = frames
            ious = frame_ious(shown)
            pos = _shown_frame(kind, shown, ious, criteria)
            img_ax.imshow(mask_overlay(shown.iloc[pos]), interpolation="nearest")
            img_ax.set_xticks([])
            img_ax.set_yticks([])
            img_ax.set_title(f"{cohort}: {meta.get('episode_id')}\nframe {int(shown.iloc[pos]['frame'])}, "
                             f"IoU {ious[pos]:.2f}", fontsize=5.5)  # fmt: skip
            verdict = _measure_panel(plot_ax, kind, shown, ious, criteria, score)
            plot_ax.axvline(float(shown.iloc[pos]["t"]), color=GREY, lw=0.6, ls=":")
            plot_ax.set_title(f"{kind}: {verdict}", fontsize=6)
            plot_ax.tick_params(labelsize=5.5)
            plot_ax.set_xlabel("t (s)", fontsize=6)
    fig.suptitle(
        "Failed episodes by kind: masks of one frame (teal observed, sand reference, "
        "white both)\nand the failing measure against its threshold (sand line)",
        fontsize=8,
    )
    return fig
