"""Paired scoring of the 36 simulation-hardware pairs: Table IV and agreement statistics.

Both sides are scored by the same `coralplan.scoring.metrics.score_episode` under
the main criteria. Hardware results from the emulated pool twin are labelled
"emulated hardware (pool twin)" everywhere; only logs whose every episode says
`platform: hardware` are labelled as a physical ROV.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coralplan import tables as T
from coralplan.hardware.pairs import link_pairs
from coralplan.io import read_parquet, read_parquet_metadata, write_parquet, write_text
from coralplan.provenance import provenance
from coralplan.scoring.metrics import (
    Criteria,
    four_way_counts,
    score_episode,
    verdict_agreement,
    wilson_interval,
)

EMULATED_LABEL = "Emulated hardware (pool twin)"
PHYSICAL_LABEL = "Physical ROV"
SCORE_FIELDS = (
    "K",
    "keeping_pass",
    "coverage_measure",
    "coverage_pass",
    "S",
    "O",
    "J",
    "n_frames",
    "n_scored",
)
MMRV_TIES = (
    "MMRV as SimplerEnv's mean_maximum_rank_violation defines it: target i violates against "
    "target j when 1[sim_i > sim_j] != 1[hw_i > hw_j] (strict >), and is charged |hw_i - hw_j|; "
    "each target keeps its largest charge, and MMRV averages them over targets. Ties: a pair "
    "that ties in simulation but not on hardware charges only its member with the higher "
    "hardware rate; a pair that ties on hardware charges 0."
)


def hardware_label(platforms: Sequence[str]) -> str:
    return (
        PHYSICAL_LABEL if platforms and all(p == "hardware" for p in platforms) else EMULATED_LABEL
    )


def load_episode(path: str | Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    meta = read_parquet_metadata(path).get("episode")
    if meta is None:
        raise ValueError(f"{path}: no 'coralplan.episode' metadata (not an episode log)")
    return read_parquet(path), meta


def score_pairs(
    manifest: pd.DataFrame,
    hw_paths: Sequence[str | Path],
    sim_paths: Sequence[str | Path],
    criteria: Criteria,
) -> pd.DataFrame:
    """One row per pair: linked primitives and both sides' scores (prefixed sim_/hw_)."""
    hw = {m["episode_id"]: (f, m) for f, m in map(load_episode, hw_paths)}
    sim = {m["episode_id"]: (f, m) for f, m in map(load_episode, sim_paths)}
    linked = link_pairs(
        manifest, {k: v[1] for k, v in hw.items()}, {k: v[1] for k, v in sim.items()}
    )
    rows = []
    for rec in linked.to_dict("records"):
        for side, eps in (("sim", sim), ("hw", hw)):
            frames, meta = eps[rec[f"{side}_episode_id"]]
            score = score_episode(frames, meta, criteria)
            for key in SCORE_FIELDS:
                rec[f"{side}_{key}"] = score[key]
        rows.append(rec)
    return pd.DataFrame(rows)


def _kappa(a: Sequence[int], b: Sequence[int]) -> float:
    """Cohen's kappa; NaN when undefined (both platforms give a single identical verdict)."""
    if len(set(a)) == 1 and list(a) == list(b):
        return math.nan
    # sklearn and scipy are slow to import, and the twin and merge jobs import this module.
    from sklearn.metrics import cohen_kappa_score

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(cohen_kappa_score(list(a), list(b), labels=[0, 1]))


def _corr(fn, x: np.ndarray, y: np.ndarray) -> float:
    if len(x) < 2 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return math.nan  # a constant rate vector has no correlation
    return float(fn(x, y).statistic)


def mmrv(sim: Sequence[float], hw: Sequence[float]) -> float:
    """Mean maximum rank violation of hardware rates by simulated rates (see MMRV_TIES)."""
    s, h = np.asarray(sim, float), np.asarray(hw, float)
    if s.shape != h.shape:
        raise ValueError(f"mmrv: {len(s)} simulated rates against {len(h)} hardware rates")
    worst = [
        max(
            (abs(h[i] - h[j]) for j in range(len(s)) if (s[i] > s[j]) != (h[i] > h[j])),
            default=0.0,
        )
        for i in range(len(s))
    ]
    return float(np.mean(worst)) if worst else math.nan


def per_target_rates(scores: pd.DataFrame, metric: str) -> pd.DataFrame:
    g = scores.groupby("target", sort=True)
    return pd.DataFrame(
        {
            "n": g.size(),
            "sim": g[f"sim_{metric}"].mean(),
            "hw": g[f"hw_{metric}"].mean(),
            "sim_k": g[f"sim_{metric}"].sum(),
            "hw_k": g[f"hw_{metric}"].sum(),
        }
    )


def kc_counts(scores: pd.DataFrame, side: str) -> tuple[int, int, int, int]:
    """(K pass & C pass, K only, C only, neither), as panel (e) orders them."""
    return four_way_counts(
        scores[f"{side}_keeping_pass"].astype(int), scores[f"{side}_coverage_pass"].astype(int)
    )


def _wilson_cell(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"[{100 * lo:.1f}, {100 * hi:.1f}]"


def paired_table(scores: pd.DataFrame, hw_label: str) -> T.Table:
    n = len(scores)
    table = T.Table(
        name="paired",
        caption=(
            f"Selection and observation outcomes in {n} matched simulation--hardware pairs; "
            f"hardware column: {hw_label}. Rates are percentages with counts in parentheses. "
            "Agreement denotes matching binary verdicts for the indicated metric. Coverage is "
            "scored for the primitive executed on each platform; joint success requires both "
            "reference-matched selection and observation completion."
        ),
        columns=["Outcome", "Simulation", hw_label, "Agreement"],
        notes=(
            "Every hardware recording scored here passed the merge's checks "
            "(hardware.merge: mocap streams cover its frames, enough valid post-transient "
            "frames; see the merge report): none scores K = 0 for want of scored frames.",
        ),
    )
    for label, key in (
        ("Target keeping", "keeping_pass"),
        ("Coverage pass", "coverage_pass"),
        ("Selection (S)", "S"),
        ("Observation (O)", "O"),
        ("Joint (J)", "J"),
    ):
        s = scores[f"sim_{key}"].astype(int)
        h = scores[f"hw_{key}"].astype(int)
        agree, _ = verdict_agreement(s, h)
        bold = (0, 1, 2) if key == "J" else ()
        table.add(label, T.fmt_count(int(s.sum()), n), T.fmt_count(int(h.sum()), n),
                  T.fmt_count(agree, n), bold=bold)  # fmt: skip
    table.section("Selection-observation decomposition (counts)")
    table.add("Selection", "Observation", "Simulation", hw_label)
    sim4 = four_way_counts(scores["sim_S"], scores["sim_O"])
    hw4 = four_way_counts(scores["hw_S"], scores["hw_O"])
    for (sel, obs), a, b in zip(
        (("Matched", "Complete"), ("Matched", "Incomplete"),
         ("Mismatched", "Complete"), ("Mismatched", "Incomplete")),
        sim4, hw4, strict=True,
    ):  # fmt: skip
        table.add(sel, obs, str(a), str(b))
    table.section("Observation completion by target (sim / hardware)")
    for target, row in per_target_rates(scores, "O").iterrows():
        table.add(
            f"Target {str(target).lstrip('T')}",
            T.fmt_count(int(row["sim_k"]), int(row["n"])),
            T.fmt_count(int(row["hw_k"]), int(row["n"])),
            T.fmt_count(
                verdict_agreement(
                    scores.loc[scores.target == target, "sim_O"],
                    scores.loc[scores.target == target, "hw_O"],
                )[0],
                int(row["n"]),
            ),
        )
    table.section("95% Wilson intervals (scipy binomtest, method='wilson')")
    for label, key in (("Observation (O), 95% CI", "O"), ("Joint (J), 95% CI", "J")):
        table.add(label, _wilson_cell(int(scores[f"sim_{key}"].sum()), n),
                  _wilson_cell(int(scores[f"hw_{key}"].sum()), n), "")  # fmt: skip
    return table


def agreement_table(scores: pd.DataFrame, hw_label: str) -> T.Table:
    from scipy import stats  # slow to import, like sklearn in _kappa

    n = len(scores)
    table = T.Table(
        name="paired_agreement",
        caption=f"Simulation versus {hw_label} agreement over {n} pairs.",
        columns=["Measure", "Value", "Detail"],
        notes=(MMRV_TIES, "Correlations and MMRV use per-target rates (one value per target)."),
    )
    same_pred = scores.sim_predicted_primitive.fillna(
        "none"
    ) == scores.hw_predicted_primitive.fillna("none")
    same_exec = scores.sim_executed_primitive.fillna("none") == scores.hw_executed_primitive.fillna(
        "none"
    )
    table.add("Predicted primitive identical", T.fmt_count(int(same_pred.sum()), n), "")
    differ = (
        (
            scores.sim_executed_primitive.fillna("none")
            + " / "
            + scores.hw_executed_primitive.fillna("none")
        )[~same_exec]
        .value_counts()
        .sort_index()
    )
    detail = "; ".join(f"sim / hw {k}: {v}" for k, v in differ.items())
    table.add("Executed primitive identical", T.fmt_count(int(same_exec.sum()), n), detail)
    follows = int(
        sum(
            (scores[f"{s}_executed_primitive"].fillna("none") == scores[f"{s}_predicted_primitive"].fillna("none"))
            | ~scores[f"{s}_executable"]
            for s in ("sim", "hw")
        ).eq(2).sum()
    )  # fmt: skip
    table.add("Execution follows prediction (both sides)", T.fmt_count(follows, n), "")
    so, o_sim_only, o_hw_only, neither = four_way_counts(scores.sim_O, scores.hw_O)
    table.add("O verdicts agree", T.fmt_count(so + neither, n),
              f"both {so}, sim only {o_sim_only}, hw only {o_hw_only}, neither {neither}")  # fmt: skip
    matched = scores[same_exec]
    k_m, n_m = verdict_agreement(matched.sim_O, matched.hw_O)
    table.add("O verdicts agree, action-matched pairs", T.fmt_count(k_m, n_m) if n_m else "--", "")
    for metric in ("O", "J"):
        kappa = _kappa(
            scores[f"sim_{metric}"].astype(int).tolist(),
            scores[f"hw_{metric}"].astype(int).tolist(),
        )
        table.add(f"Cohen's kappa, {metric} verdicts", T.fmt_num(kappa, 3), f"n = {n} pairs")
    for metric in ("O", "J"):
        rates = per_target_rates(scores, metric)
        x, y = rates["sim"].to_numpy(), rates["hw"].to_numpy()
        detail = f"{len(rates)} targets"
        table.add(
            f"Pearson r, per-target {metric} rate",
            T.fmt_num(_corr(stats.pearsonr, x, y), 3),
            detail,
        )
        table.add(
            f"Spearman rho, per-target {metric} rate",
            T.fmt_num(_corr(stats.spearmanr, x, y), 3),
            detail,
        )
        table.add(
            f"MMRV, per-target {metric} rate", T.fmt_num(mmrv(x, y), 3), detail + ", ties: see note"
        )
    return table


def write_kc_csv(
    path: str | Path, scores: pd.DataFrame, hw_label: str, prov: Mapping[str, Any]
) -> None:
    """Panel (e): target-keeping / coverage decomposition counts per platform."""
    sim4, hw4 = kc_counts(scores, "sim"), kc_counts(scores, "hw")
    cells = (
        ("both_pass", True, True, "Observation complete"),
        ("keeping_only", True, False, "Insufficient coverage"),
        ("coverage_only", False, True, "Target-keeping failure"),
        ("neither", False, False, "Both criteria fail"),
    )
    lines = ["cell,K_pass,C_pass,meaning,simulation,hardware,hardware_label"]
    for (cell, k, c, meaning), a, b in zip(cells, sim4, hw4, strict=True):
        lines.append(f"{cell},{k},{c},{meaning},{a},{b},{hw_label}")
    header = T.csv_provenance_header({**prov, "hardware_label": hw_label})
    write_text(path, header + "\n".join(lines) + "\n")


def run_paired(
    config: Mapping[str, Any],
    manifest_csv: str | Path,
    hw_paths: Sequence[str | Path],
    sim_paths: Sequence[str | Path],
    out_scores: str | Path,
    out_table_stem: str | Path,
    out_agreement_stem: str | Path,
    out_kc: str | Path,
) -> pd.DataFrame:
    manifest = pd.read_csv(manifest_csv, keep_default_na=False, na_values=[""])
    criteria = Criteria.from_config(config["scoring"])
    scores = score_pairs(manifest, hw_paths, sim_paths, criteria)
    label = hardware_label(scores["hw_platform"].tolist())
    prov = provenance(config, hardware_platform=label, criteria=criteria.name)
    write_parquet(
        out_scores, scores, metadata={"paired": {"hardware_label": label}, "provenance": prov}
    )
    T.write_table(out_table_stem, paired_table(scores, label), prov)
    agree = agreement_table(scores, label)
    stem = Path(out_agreement_stem)
    write_text(stem.with_suffix(".md"), T.render_md(agree, prov))
    write_text(stem.with_suffix(".csv"), T.render_csv(agree, prov))
    write_kc_csv(out_kc, scores, label, prov)
    return scores
