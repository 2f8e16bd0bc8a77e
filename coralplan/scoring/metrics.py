"""Episode scoring exactly as the paper defines it (Sec. "Execution Trial Matrix").

- IoU_t: observed vs projected reference target mask (reference clipped to the
  image); empty or missing masks give 0, also when both are empty.
- K = (1/N) sum_t 1[IoU_t >= 0.5] over all scored post-transient frames; only
  corrupted or unsynchronised frames (valid == False) are excluded from N.
  Target keeping passes when K >= 0.8.
- Coverage of the executed primitive over the same evaluated frames:
  orbit: target-relative azimuth span >= 150 deg;
  patch: |d_t - 0.30| <= eps_p for at least rho_p of frames;
  survey: max s_t - min s_t > L_s (strict).
- O = 1[K >= 0.8] * C, 0 for a non-executable prediction; S = 1[pred == ref],
  where pred is the primitive of an accepted plan (`selected_primitive`): a
  rejected parse has no prediction, so S = 0 (and it is non-executable);
  J = S * O.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from coralplan.planner.parser import MIN_ACCEPTED_FIELDS
from coralplan.scoring.masks import RunLists, ious_rle


@dataclass(frozen=True)
class Criteria:
    """Acceptance thresholds of one named scoring setting."""

    name: str = "Main"
    iou_threshold: float = 0.5
    keeping_threshold: float = 0.8
    orbit_min_span_deg: float = 150.0
    patch_standoff_m: float = 0.30
    patch_tolerance_m: float = 0.05
    patch_min_fraction: float = 0.80
    survey_min_span_m: float = 3.50

    @classmethod
    def from_config(cls, scoring_cfg: Mapping[str, Any], setting: str | None = None) -> Criteria:
        """Build the criteria of `setting` (default: the main setting) from `config['scoring']`."""
        name = setting or scoring_cfg["main_setting"]
        try:
            thresholds = scoring_cfg["settings"][name]
        except KeyError:
            known = ", ".join(scoring_cfg["settings"])
            raise KeyError(
                f"scoring setting '{name}' is not in config scoring.settings ({known})"
            ) from None
        return cls(
            name=name,
            iou_threshold=scoring_cfg["iou_threshold"],
            keeping_threshold=scoring_cfg["keeping_threshold"],
            orbit_min_span_deg=scoring_cfg["orbit_min_span_deg"],
            patch_standoff_m=scoring_cfg["patch_standoff_m"],
            patch_tolerance_m=thresholds["patch_tolerance_m"],
            patch_min_fraction=thresholds["patch_min_fraction"],
            survey_min_span_m=thresholds["survey_min_span_m"],
        )


def settings_by_tightness(settings: Mapping[str, Mapping[str, float]]) -> list[str]:
    """Setting names from the loosest to the tightest patch/survey criteria.

    The config reaches jobs as sorted JSON, so its key order is alphabetical;
    the paper's order (Main, Mild, Medium, Strict) is the order of tightness.
    """
    return sorted(
        settings,
        key=lambda name: (
            settings[name]["patch_min_fraction"],
            -settings[name]["patch_tolerance_m"],
            settings[name]["survey_min_span_m"],
            name,
        ),
    )


def target_keeping(ious: Iterable[float], iou_threshold: float = 0.5) -> float:
    """K: fraction of evaluated frames with IoU >= threshold; 0 when there are none."""
    values = np.asarray(list(ious), dtype=float)
    if values.size == 0:
        return 0.0
    return float(np.mean(values >= iou_threshold))


def orbit_span_deg(azimuth_deg: Iterable[float]) -> float:
    """Target-relative azimuth span of a time-ordered sweep (unwrapped), degrees."""
    az = np.asarray(list(azimuth_deg), dtype=float)
    az = az[np.isfinite(az)]
    if az.size == 0:
        return 0.0
    unwrapped = np.degrees(np.unwrap(np.radians(az)))
    return float(unwrapped.max() - unwrapped.min())


def patch_hold_fraction(
    distance_m: Iterable[float], standoff_m: float, tolerance_m: float
) -> float:
    """Fraction of frames with |d_t - d*| <= eps; 0 when there are no frames."""
    d = np.asarray(list(distance_m), dtype=float)
    if d.size == 0:
        return 0.0
    return float(np.mean(np.abs(d - standoff_m) <= tolerance_m))


def survey_span_m(axis_position_m: Iterable[float]) -> float:
    """max_t s_t - min_t s_t along the commanded axis (span, not travelled distance)."""
    s = np.asarray(list(axis_position_m), dtype=float)
    s = s[np.isfinite(s)]
    if s.size == 0:
        return 0.0
    return float(s.max() - s.min())


def coverage(
    primitive: str | None, frames: Mapping[str, Any], criteria: Criteria
) -> tuple[bool, float]:
    """(pass, measure) of the executed primitive's coverage criterion on evaluated frames
    (a DataFrame, or its columns as arrays)."""
    if primitive == "orbit":
        span = orbit_span_deg(frames["azimuth_deg"])
        return span >= criteria.orbit_min_span_deg, span
    if primitive == "patch":
        hold = patch_hold_fraction(
            frames["distance_m"], criteria.patch_standoff_m, criteria.patch_tolerance_m
        )
        return hold >= criteria.patch_min_fraction, hold
    if primitive == "survey":
        span = survey_span_m(frames["survey_s_m"])
        return span > criteria.survey_min_span_m, span
    return False, float("nan")


def evaluated_frames(frames: pd.DataFrame) -> pd.DataFrame:
    """Scored frames: post-transient, excluding only corrupted/unsynchronised ones."""
    return frames.loc[evaluated(frames["valid"], frames["post_transient"])]


def evaluated(valid, post_transient) -> np.ndarray:
    """Which frames are scored (bool per frame), from their `valid` and
    `post_transient` flags (missing flags are False)."""
    return np.asarray(valid).astype(bool) & np.asarray(post_transient).astype(bool)


def frame_ious(frames: pd.DataFrame) -> np.ndarray:
    """IoU_t of every frame (`masks.iou_rle` of its observed and reference RLE)."""
    return ious_rle(
        RunLists.from_lists(list(frames["obs_rle"])),
        RunLists.from_lists(list(frames["ref_rle"])),
        mask_shapes(frames["mask_h"], frames["mask_w"]),
    )


def mask_shapes(mask_h, mask_w) -> np.ndarray:
    """(n, 2) rows and columns of each frame's masks."""
    return np.stack(
        [np.asarray(mask_h, dtype=np.int64), np.asarray(mask_w, dtype=np.int64)], axis=-1
    ).reshape(-1, 2)


def selected_primitive(episode: Mapping[str, Any]) -> str | None:
    """The primitive the planner selected: its plan's, when the parse was accepted.

    Simulator logs carry `accepted`; logs without it (the hardware merge) are judged by
    the parser's own rule on the logged plan slots (at least three recovered)."""
    if "accepted" in episode and episode["accepted"] is not None:
        accepted = bool(episode["accepted"])
    else:
        plan = episode.get("plan") or {}
        accepted = sum(v is not None for v in plan.values()) >= MIN_ACCEPTED_FIELDS
    return episode.get("predicted_primitive") if accepted else None


def episode_outcome(
    reference: str, predicted: str | None, executable: bool, keeping_pass: bool, coverage_pass: bool
) -> dict[str, int]:
    """S, O and J of one episode."""
    s = int(predicted is not None and predicted == reference)
    o = int(bool(executable) and keeping_pass and coverage_pass)
    return {"S": s, "O": o, "J": s * o}


def score_episode(
    frames: pd.DataFrame, episode: Mapping[str, Any], criteria: Criteria
) -> dict[str, Any]:
    """Score one frozen episode log (frames + metadata) under `criteria`."""
    scored = evaluated_frames(frames)
    executed = episode.get("executed_primitive") if episode.get("executable") else None
    # K is measured on whatever frames were logged; a non-executable episode has
    # no executed primitive, hence no coverage, and O = 0 below.
    k = target_keeping(frame_ious(scored), criteria.iou_threshold) if len(scored) else 0.0
    keeping_pass = k >= criteria.keeping_threshold
    cov_pass, measure = coverage(executed, scored, criteria)
    predicted = selected_primitive(episode)
    outcome = episode_outcome(
        episode["reference_primitive"],
        predicted,
        bool(episode.get("executable")),
        keeping_pass,
        cov_pass,
    )
    return {
        "episode_id": episode["episode_id"],
        "setting": criteria.name,
        "reference_primitive": episode["reference_primitive"],
        "predicted_primitive": predicted,
        "executed_primitive": executed,
        "executable": bool(episode.get("executable")),
        "K": k,
        "keeping_pass": bool(keeping_pass),
        "coverage_measure": measure,
        "coverage_pass": bool(cov_pass),
        **outcome,
        "n_frames": int(len(frames)),
        "n_scored": int(len(scored)),
    }


FOUR_WAY = (("1", "1"), ("1", "0"), ("0", "1"), ("0", "0"))


def four_way_counts(
    selection: Iterable[int], observation: Iterable[int]
) -> tuple[int, int, int, int]:
    """Counts ordered (S=1,O=1), (1,0), (0,1), (0,0), as the paper prints them."""
    s = np.asarray(list(selection), dtype=int)
    o = np.asarray(list(observation), dtype=int)
    return (
        int(((s == 1) & (o == 1)).sum()),
        int(((s == 1) & (o == 0)).sum()),
        int(((s == 0) & (o == 1)).sum()),
        int(((s == 0) & (o == 0)).sum()),
    )


def rates_from_four_way(counts: tuple[int, int, int, int]) -> dict[str, float]:
    """Obs. completion, selection match, O|S=1 and joint rates (fractions) from four-way counts."""
    so, s_only, o_only, neither = counts
    n = so + s_only + o_only + neither
    n_s = so + s_only
    return {
        "n": n,
        "O": (so + o_only) / n if n else float("nan"),
        "S": n_s / n if n else float("nan"),
        "O_given_S": so / n_s if n_s else float("nan"),
        "J": so / n if n else float("nan"),
    }


def summarise_outcomes(scores: pd.DataFrame) -> dict[str, Any]:
    """Counts and rates of a group of scored episodes (one Table II row)."""
    counts = four_way_counts(scores["S"], scores["O"])
    out = rates_from_four_way(counts)
    out.update(
        {
            "four_way": counts,
            "n_O": int(scores["O"].sum()),
            "n_S": int(scores["S"].sum()),
            "n_J": int(scores["J"].sum()),
            "mean_K": float(scores["K"].mean()) if len(scores) else float("nan"),
        }
    )
    return out


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Nominal Wilson score interval for k successes in n trials: scipy's
    `binomtest(k, n).proportion_ci(confidence, method='wilson')`, the same operations
    on the same types in the same order (tested equal to it bit for bit), without
    importing scipy.stats (a second of start-up for the jobs that print intervals)."""
    from scipy.special import ndtri  # what scipy.stats' binomtest calls

    k, n = operator.index(k), operator.index(n)
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"Wilson interval needs 0 <= k <= n and n >= 1, got k={k}, n={n}")
    if not 0 <= confidence <= 1:
        raise ValueError(f"confidence ({confidence}) must be in the interval [0, 1]")
    p = k / n
    z = ndtri(0.5 + 0.5 * confidence)
    denom = 2 * (n + z**2)
    center = (2 * n * p + z**2) / denom
    q = 1 - p
    delta = z / denom * math.sqrt(4 * n * p * q + z**2)
    low = 0.0 if k == 0 else center - delta
    high = 1.0 if k == n else center + delta
    return float(low), float(high)


def verdict_agreement(a: Iterable[Any], b: Iterable[Any]) -> tuple[int, int]:
    """(number of pairs with matching verdicts, number of pairs)."""
    x, y = list(a), list(b)
    if len(x) != len(y):
        raise ValueError(f"verdict lists differ in length: {len(x)} vs {len(y)}")
    return sum(int(u == v) for u, v in zip(x, y, strict=True)), len(x)
