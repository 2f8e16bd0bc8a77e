"""Known answers: the project's scoring and statistics code, fed the paper's
printed counts, reproduces the paper's printed figures.

Published values are read from resources/paper/published.yaml (never retyped
here); the tests only hold the counts the paper prints as inputs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import yaml

from coralplan import vocab
from coralplan.data import dhash, splits
from coralplan.hardware import paired as PD
from coralplan.layout import REPO_ROOT
from coralplan.planner import controls
from coralplan.planner.metrics import plan_metrics
from coralplan.report.published import format_value, load_published, round_half_up
from coralplan.scoring import metrics, rescore
from coralplan.tables import fmt_count, fmt_pct

PUB = load_published()["numbers"]


def published(entry_id: str) -> str:
    entry = PUB[entry_id]
    return format_value(entry["value"], entry["digits"])


def expand(counts: tuple[int, int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Episode-level 0/1 vectors (S, O) with the given four-way counts."""
    s = np.repeat([1, 1, 0, 0], counts)
    o = np.repeat([1, 0, 1, 0], counts)
    return s, o


GROUPS = ("orbit", "patch", "survey")
CELLS = ("s1o1", "s1o0", "s0o1", "s0o0")


def printed_four_way(group: str) -> tuple[int, ...]:
    """The four-way counts (S=1,O=1), (1,0), (0,1), (0,0) printed in Sec. VI-C."""
    return tuple(int(PUB[f"text.exec.fourway.{group}.{cell}"]["value"]) for cell in CELLS)


def factorial_scores() -> pd.DataFrame:
    """Episode-level scores of the 144 factorial episodes with the printed per-group
    four-way counts (K is not printed per episode: 1.0, and its column is not checked)."""
    frames = []
    for group in GROUPS:
        s, o = expand(printed_four_way(group))
        frames.append(
            pd.DataFrame(
                {
                    "episode_id": [f"{group}-{i:03d}" for i in range(len(s))],
                    "reference_primitive": group,
                    "S": s,
                    "O": o,
                    "J": s * o,
                    "K": 1.0,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def test_table_ii_from_the_printed_four_way_counts():
    """Table II's writer, fed the printed per-group counts, prints the paper's rates for
    every group and for Overall (which it aggregates itself), and the overall counts."""
    table = rescore.execution_table(factorial_scores())
    rows = {r.cells[0]: r.cells for r in table.rows if hasattr(r, "cells")}
    assert list(rows) == ["Orbit", "Patch", "Survey", "Overall"]
    columns = {"O": 2, "S": 4, "O_given_S": 5, "J": 6}
    for group in (*GROUPS, "overall"):
        cells = rows[group.capitalize()]
        assert str(cells[1]) == str(PUB[f"t2.{group}.n"]["value"])
        for column, index in columns.items():
            assert cells[index] == published(f"t2.{group}.{column}"), (group, column)
    assert f"Overall {printed_four_way('overall')}" in table.notes[0]


# ---------------------------------------------------------------- Table IV

T4_ROWS = {"keeping": "keeping_pass", "coverage": "coverage_pass", "S": "S", "O": "O", "J": "J"}


@pytest.mark.parametrize("row", T4_ROWS)
@pytest.mark.parametrize("platform", ["sim", "hw", "agree"])
def test_table_iv_rates_from_counts(row, platform):
    entry = PUB[f"t4.{row}.{platform}"]
    assert (
        fmt_count(entry["k"], entry["n"]) == f"{published(entry['id'])} ({entry['k']}/{entry['n']})"
    )


def test_observation_by_target_and_agreement():
    """Per-target completions (9 pairs per target, as printed in percent) laid out with
    each target's hardware completions among its simulated ones (the printed contingency
    has no hardware-only completion): the project's per-target rates, contingency and
    agreement reproduce Table IV's by-target rows, its O row and the Sec. VI-D counts."""
    rows = []
    for target in ("T1", "T2", "T3", "T4"):
        k = {p: round(PUB[f"t4.target.{target}.{p}"]["value"] * 9 / 100) for p in ("sim", "hw")}
        for i in range(9):
            rows.append({"target": target, "sim_O": int(i < k["sim"]), "hw_O": int(i < k["hw"])})
    pairs_o = pd.DataFrame(rows)
    rates = PD.per_target_rates(pairs_o, "O")
    for target, row in rates.iterrows():
        for p in ("sim", "hw"):
            assert fmt_pct(row[p]) == published(f"t4.target.{target}.{p}")
    cells = ("both", "sim_only", "hw_only", "neither")
    counts = metrics.four_way_counts(pairs_o["sim_O"], pairs_o["hw_O"])
    assert counts == tuple(PUB[f"text.paired.O_{c}"]["value"] for c in cells)
    for platform, printed in (("sim", "t4.O.sim"), ("hw", "t4.O.hw")):
        k = int(pairs_o[f"{platform}_O"].sum())
        assert fmt_count(k, 36) == f"{published(printed)} ({PUB[printed]['k']}/36)"
    agree, n = metrics.verdict_agreement(pairs_o["sim_O"], pairs_o["hw_O"])
    assert fmt_count(agree, n) == f"{published('t4.O.agree')} ({PUB['t4.O.agree']['k']}/36)"


@pytest.mark.parametrize("platform", ["sim", "hw"])
def test_selection_observation_decomposition(platform):
    cells = (
        "matched_complete",
        "matched_incomplete",
        "mismatched_complete",
        "mismatched_incomplete",
    )
    counts = tuple(int(PUB[f"t4.decomp.{platform}.{c}"]["value"]) for c in cells)
    rates = metrics.rates_from_four_way(counts)
    assert rates["n"] == 36
    for metric in ("S", "O", "J"):
        assert round_half_up(100 * rates[metric], 1) == published(f"t4.{metric}.{platform}")
    # the hardware O-J gap is the mismatched completions (Sec. VI-D: 13.9 pp)
    if platform == "hw":
        gap = rates["O"] - rates["J"]
        assert round_half_up(100 * gap, 1) == published("text.paired.hw_OJ_gap_pp")
        assert counts[2] == PUB["text.paired.hw_OJ_gap_pp"]["k"]


@pytest.mark.parametrize("platform", ["sim", "hw"])
def test_keeping_coverage_panel(platform):
    cells = ("both", "keeping_only", "coverage_only", "neither")
    counts = tuple(int(PUB[f"fig4e.{platform}.{c}"]["value"]) for c in cells)
    keeping = [1] * counts[0] + [1] * counts[1] + [0] * counts[2] + [0] * counts[3]
    cover = [1] * counts[0] + [0] * counts[1] + [1] * counts[2] + [0] * counts[3]
    assert metrics.four_way_counts(keeping, cover) == counts
    assert sum(keeping) == PUB[f"t4.keeping.{platform}"]["k"]
    assert sum(cover) == PUB[f"t4.coverage.{platform}"]["k"]
    # O = 1[K >= 0.8] * C for executable episodes: the both-pass cell
    outcomes = [
        metrics.episode_outcome("orbit", "orbit", True, bool(k), bool(c))["O"]
        for k, c in zip(keeping, cover, strict=True)
    ]
    assert sum(outcomes) == PUB[f"t4.O.{platform}"]["k"]


def test_action_matched_observation_agreement():
    entry = PUB["text.paired.O_agree_action_matched"]
    assert (
        fmt_count(entry["k"], entry["n"]) == f"{published(entry['id'])} ({entry['k']}/{entry['n']})"
    )
    assert entry["n"] == PUB["text.paired.action_matched_pairs"]["value"]


# ---------------------------------------------------------------- Wilson intervals


@pytest.mark.parametrize("who", ["hw.O", "hw.J", "sim.O", "sim.J"])
def test_wilson_intervals(who):
    low, high = PUB[f"text.paired.wilson.{who}.low"], PUB[f"text.paired.wilson.{who}.high"]
    lo, hi = metrics.wilson_interval(low["k"], low["n"])
    assert round_half_up(100 * lo, 1) == published(low["id"])
    assert round_half_up(100 * hi, 1) == published(high["id"])


# ---------------------------------------------------------------- Table III


SETTINGS = ("Main", "Mild", "Medium", "Strict")


def _config_scoring() -> dict:
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        return yaml.safe_load(fh)["scoring"]


def test_table_iii_from_the_printed_counts():
    """Table III's writer, fed episode verdicts with the printed completion counts and
    the config's four settings, prints the paper's rows."""
    settings = _config_scoring()["settings"]
    per_setting = {}
    for setting in SETTINGS:
        entry = PUB[f"t3.{setting}.O"]
        per_setting[setting] = pd.DataFrame(
            {"O": [1] * entry["k"] + [0] * (entry["n"] - entry["k"])}
        )
    table = rescore.sensitivity_table(per_setting, settings)
    for setting, row in zip(SETTINGS, table.rows, strict=True):
        entry = PUB[f"t3.{setting}.O"]
        assert row.cells == [
            setting,
            published(f"t3.{setting}.rho_p"),
            published(f"t3.{setting}.eps_p"),
            published(f"t3.{setting}.L_s"),
            f"{entry['k']}/{entry['n']} ({published(entry['id'])}%)",
        ]


@pytest.mark.parametrize("setting", SETTINGS)
def test_config_thresholds_are_the_papers(setting):
    crit = metrics.Criteria.from_config(_config_scoring(), setting)
    assert round_half_up(crit.patch_min_fraction, 2) == published(f"t3.{setting}.rho_p")
    assert round_half_up(crit.patch_tolerance_m, 2) == published(f"t3.{setting}.eps_p")
    assert round_half_up(crit.survey_min_span_m, 2) == published(f"t3.{setting}.L_s")


def test_orbit_group_non_orbit_completions_survive_strict():
    """Hold ratios 0.958/0.971 at eps_p = 0.02 and spans 4.083-4.356 m pass Strict."""
    strict = metrics.Criteria.from_config(_config_scoring(), "Strict")
    for key in ("patch_hold_strict_min", "patch_hold_strict_max"):
        hold = PUB[f"text.exec.orbit_group.{key}"]["value"]
        n_in = round(hold * 1000)
        d = np.r_[np.full(n_in, 0.30 + 0.019), np.full(1000 - n_in, 0.30 + 0.021)]
        passed, _ = metrics.coverage("patch", pd.DataFrame({"distance_m": d}), strict)
        assert passed, key
    for key in ("survey_span_min", "survey_span_max"):
        span = PUB[f"text.exec.orbit_group.{key}"]["value"]
        s = np.linspace(-span / 2, span / 2, 50)
        passed, _ = metrics.coverage("survey", pd.DataFrame({"survey_s_m": s}), strict)
        assert passed, key


def test_coverage_only_episode_p021_is_not_complete():
    """3.79 m survey span passes coverage, K = 0.72 fails keeping, so O = 0."""
    main = metrics.Criteria.from_config(_config_scoring())
    span = PUB["text.paired.p021_span_m"]["value"]
    passed, _ = metrics.coverage(
        "survey", pd.DataFrame({"survey_s_m": np.linspace(0.0, span, 40)}), main
    )
    k = PUB["text.paired.p021_K"]["value"]
    keep = k >= main.keeping_threshold
    assert passed and not keep
    assert metrics.episode_outcome("survey", "survey", True, keep, passed)["O"] == 0


def test_teaser_orbit_falls_short_of_criterion():
    """Fig. 1: a 132 deg sweep, 18 deg short of 150, fails the orbit criterion."""
    main = metrics.Criteria.from_config(_config_scoring())
    sweep = PUB["text.teaser.orbit_sweep_deg"]["value"]
    az = np.linspace(170.0, 170.0 + sweep, 60)
    az = (az + 180.0) % 360.0 - 180.0  # crosses the +-180 seam
    passed, span = metrics.coverage("orbit", pd.DataFrame({"azimuth_deg": az}), main)
    assert not passed and round(span) == sweep
    assert main.orbit_min_span_deg - round(span) == 18


# ---------------------------------------------------------------- Table I counts


def test_majority_class_on_the_printed_test_split():
    """The majority-class rule on a test split with the printed primitive shares (of 180)
    scores the printed Prim: the share of its majority primitive, survey."""
    shares = {p: PUB[f"data.test.{p}_share"]["value"] for p in vocab.PRIMITIVES}
    counts = {p: round(v * 180 / 100) for p, v in shares.items()}
    assert sum(counts.values()) == PUB["data.split.test"]["value"]
    refs = pd.DataFrame(
        {
            "record_id": [f"r{i:03d}" for i in range(180)],
            "primitive": np.repeat(list(counts), list(counts.values())),
            "view": "oblique",
            "priority": "high",
            "task_type": "reconstruction",
        }
    )
    plan = controls.majority_plan(refs)
    assert plan["primitive"] == "survey"
    preds = refs[["record_id"]].assign(**plan, accepted=True, executable=True)
    prim = plan_metrics(refs, preds)["prim"]
    assert (
        fmt_pct(prim) == published("t1.majority.test.prim") == published("data.test.survey_share")
    )


# ---------------------------------------------------------------- splits and dHash


def test_split_sizes():
    sizes = splits.stratum_sizes(448, {"train": 0.8, "val": 0.1, "test": 0.1})
    assert sizes == {
        "train": PUB["data.split.train_per_class"]["value"],
        "val": PUB["data.split.val_per_class"]["value"],
        "test": PUB["data.split.test_per_class"]["value"],
    }
    classes = ("healthy", "partial_bleaching", "severe_bleaching", "dead")
    records = pd.DataFrame(
        {
            "record_id": [f"syn-{i:05d}" for i in range(4 * 460)],
            "source": "synthetic",
            "health": np.repeat(classes, 460),
        }
    )
    out = splits.balanced_split(records, 448, {"train": 0.8, "val": 0.1, "test": 0.1}, seed=42)
    for name in ("train", "val", "test"):
        assert len(out[name]) == PUB[f"data.split.{name}"]["value"]
        per_class = out[name]["health"].value_counts()
        assert set(per_class) == {PUB[f"data.split.{name}_per_class"]["value"]}
    assert sum(len(f) for f in out.values()) == PUB["data.balanced.total"]["value"]


def test_dhash_pair_counts():
    rng = np.random.default_rng(0)
    rows = []
    for split in ("train", "val", "test"):
        n = int(PUB[f"data.split.{split}"]["value"])
        for i, h in enumerate(rng.integers(0, 2**63, size=n, dtype=np.int64)):
            rows.append({"record_id": f"{split}-{i:05d}", "split": split, "dhash": f"{h:016x}"})
    dist = dhash.pair_distances(pd.DataFrame(rows), [("train", "test"), ("val", "test")])
    summary, _ = dhash.distance_summary(dist)
    n_pairs = summary.set_index("pairs")["n_pairs"]
    assert n_pairs["train-test"] == PUB["data.dhash.pairs_train_test"]["value"]
    assert n_pairs["val-test"] == PUB["data.dhash.pairs_val_test"]["value"]
    assert n_pairs["all"] == PUB["data.dhash.pairs_total"]["value"]
