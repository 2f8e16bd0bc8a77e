"""Known answers: the project's scoring and statistics code, fed the paper's
printed counts, reproduces the paper's printed figures.

Published values are read from resources/paper/published.yaml (never retyped
here); the tests only hold the counts the paper prints as inputs.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pandas as pd
import pytest
import yaml

from coralplan.data import dhash, splits
from coralplan.layout import REPO_ROOT
from coralplan.report.published import format_value, load_published, round_half_up
from coralplan.scoring import metrics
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


# The four-way counts (S=1,O=1), (1,0), (0,1), (0,0) printed in Sec. VI-C.
FOUR_WAY = {
    "orbit": (20, 14, 5, 9),
    "patch": (38, 0, 10, 0),
    "survey": (39, 0, 9, 0),
    "overall": (97, 14, 24, 9),
}
TABLE_II_COLUMNS = ("O", "S", "O_given_S", "J")


@pytest.mark.parametrize("group", FOUR_WAY)
def test_four_way_counts_round_trip(group):
    s, o = expand(FOUR_WAY[group])
    assert metrics.four_way_counts(s, o) == FOUR_WAY[group]
    assert metrics.four_way_counts(s, o) == tuple(
        int(PUB[f"text.exec.fourway.{group}.{cell}"]["value"])
        for cell in ("s1o1", "s1o0", "s0o1", "s0o0")
    )


def test_overall_four_way_is_sum_of_groups():
    total = tuple(sum(FOUR_WAY[g][i] for g in ("orbit", "patch", "survey")) for i in range(4))
    assert total == FOUR_WAY["overall"]


@pytest.mark.parametrize("group", FOUR_WAY)
@pytest.mark.parametrize("column", TABLE_II_COLUMNS)
def test_table_ii_rates_paper_rounding(group, column):
    rates = metrics.rates_from_four_way(FOUR_WAY[group])
    assert rates["n"] == PUB[f"t2.{group}.n"]["value"]
    assert round_half_up(100 * rates[column], 1) == published(f"t2.{group}.{column}")


@pytest.mark.parametrize("group", FOUR_WAY)
@pytest.mark.parametrize("column", TABLE_II_COLUMNS)
def test_table_ii_rates_table_writer(group, column):
    """The table writer's own formatter prints what the paper prints."""
    rates = metrics.rates_from_four_way(FOUR_WAY[group])
    assert fmt_pct(rates[column]) == published(f"t2.{group}.{column}")


def test_summarise_outcomes_matches_four_way():
    s, o = expand(FOUR_WAY["orbit"])
    frame = pd.DataFrame({"S": s, "O": o, "J": s * o, "K": np.ones(len(s))})
    out = metrics.summarise_outcomes(frame)
    assert out["four_way"] == FOUR_WAY["orbit"]
    assert (out["n_O"], out["n_S"], out["n_J"]) == (25, 34, 20)
    assert PUB["t2.orbit.O"]["k"] == out["n_O"] and PUB["t2.orbit.J"]["k"] == out["n_J"]


def test_mean_k_overall_is_mean_of_equal_groups():
    """Groups are equal-sized (48), so overall mean K is the mean of group means
    (within the rounding of the printed group means)."""
    groups = [PUB[f"t2.{g}.mean_K"]["value"] for g in ("orbit", "patch", "survey")]
    assert abs(np.mean(groups) - PUB["t2.overall.mean_K"]["value"]) <= 0.05 + 0.05


# ---------------------------------------------------------------- Table IV

T4_ROWS = {"keeping": "keeping_pass", "coverage": "coverage_pass", "S": "S", "O": "O", "J": "J"}


@pytest.mark.parametrize("row", T4_ROWS)
@pytest.mark.parametrize("platform", ["sim", "hw", "agree"])
def test_table_iv_rates_from_counts(row, platform):
    entry = PUB[f"t4.{row}.{platform}"]
    assert (
        fmt_count(entry["k"], entry["n"]) == f"{published(entry['id'])} ({entry['k']}/{entry['n']})"
    )


def _pairs_from_marginals(sim_k: int, hw_k: int, agree: int, n: int) -> tuple[list, list]:
    """The unique pair-level verdicts with these marginals and agreement count."""
    disagree = n - agree
    sim_only, rest = divmod(disagree + sim_k - hw_k, 2)
    assert rest == 0, "marginals and agreement are inconsistent"
    hw_only = disagree - sim_only
    both = sim_k - sim_only
    neither = n - both - sim_only - hw_only
    assert min(both, sim_only, hw_only, neither) >= 0
    sim = [1] * both + [1] * sim_only + [0] * hw_only + [0] * neither
    hw = [1] * both + [0] * sim_only + [1] * hw_only + [0] * neither
    return sim, hw


@pytest.mark.parametrize("row", T4_ROWS)
def test_table_iv_agreement(row):
    sim, hw, agree = (PUB[f"t4.{row}.{p}"] for p in ("sim", "hw", "agree"))
    a, b = _pairs_from_marginals(sim["k"], hw["k"], agree["k"], agree["n"])
    k, n = metrics.verdict_agreement(a, b)
    assert (k, n) == (agree["k"], agree["n"])
    assert round_half_up(Fraction(k, n) * 100, 1) == published(agree["id"])
    assert (sum(a), sum(b)) == (sim["k"], hw["k"])


def test_observation_agreement_matches_printed_contingency():
    sim, hw = _pairs_from_marginals(30, 28, 34, 36)
    counts = metrics.four_way_counts(sim, hw)  # (both, sim only, hw only, neither)
    cells = ("both", "sim_only", "hw_only", "neither")
    assert counts == tuple(PUB[f"text.paired.O_{c}"]["value"] for c in cells)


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


@pytest.mark.parametrize("platform", ["sim", "hw"])
def test_completion_by_target(platform):
    ks = []
    for t in ("T1", "T2", "T3", "T4"):
        entry = PUB[f"t4.target.{t}.{platform}"]
        k = round(entry["value"] * 9 / 100)  # 9 pairs per target (3 primitives x 3 repetitions)
        assert fmt_pct(k / 9) == published(entry["id"])
        ks.append(k)
    assert sum(ks) == PUB[f"t4.O.{platform}"]["k"]


def test_action_matched_observation_agreement():
    entry = PUB["text.paired.O_agree_action_matched"]
    assert round_half_up(Fraction(entry["k"], entry["n"]) * 100, 1) == published(entry["id"])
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


@pytest.mark.parametrize("setting", SETTINGS)
def test_sensitivity_percentages(setting):
    entry = PUB[f"t3.{setting}.O"]
    assert fmt_pct(entry["k"] / entry["n"]) == published(entry["id"])
    if setting != "Main":
        groups = sum(
            int(PUB[f"text.sens.{setting}.{g}"]["value"]) for g in ("orbit", "patch", "survey")
        )
        assert groups == entry["k"]


def _config_scoring() -> dict:
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        return yaml.safe_load(fh)["scoring"]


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
        passed, measure = metrics.coverage("patch", pd.DataFrame({"distance_m": d}), strict)
        assert passed and round_half_up(measure, 3) == published(f"text.exec.orbit_group.{key}")
    for key in ("survey_span_min", "survey_span_max"):
        span = PUB[f"text.exec.orbit_group.{key}"]["value"]
        s = np.linspace(-span / 2, span / 2, 50)
        passed, measure = metrics.coverage("survey", pd.DataFrame({"survey_s_m": s}), strict)
        assert passed and round_half_up(measure, 3) == published(f"text.exec.orbit_group.{key}")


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


@pytest.mark.parametrize(
    "entry_id,n",
    [
        ("t1.majority.test.prim", 180),
        ("t1.majority.wild.prim", 87),
        ("t1.keyword.test.prim", 180),
        ("t1.keyword.wild.prim", 87),
    ],
)
def test_single_run_accuracies_are_counts(entry_id, n):
    """Single-run accuracies are k/n for an integer k on the split's n."""
    value = PUB[entry_id]["value"]
    k = round(value * n / 100)
    assert round_half_up(Fraction(k, n) * 100, 1) == published(entry_id)


def test_primitive_shares_of_test_split():
    shares = {
        p: PUB[f"data.test.{p}_share"]["value"] for p in ("survey", "top_view", "orbit", "patch")
    }
    counts = {p: round(v * 180 / 100) for p, v in shares.items()}
    assert sum(counts.values()) == PUB["data.split.test"]["value"]
    assert max(shares, key=shares.get) == "survey"
    assert published("t1.majority.test.prim") == published("data.test.survey_share")


def test_displayed_mean_difference():
    diff = PUB["t1.coralplan.test.prim"]["value"] - PUB["t1.shuffled.test.prim"]["value"]
    assert round_half_up(diff, 1) == published("text.offline.matched_minus_shuffled_pp")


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
