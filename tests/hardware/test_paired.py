"""Wilson known answers, agreement statistics, the pairing checks and Table IV."""

from __future__ import annotations

import itertools
import json
import math
import warnings
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from coralplan.hardware import paired as PD
from coralplan.hardware import pairs
from coralplan.scoring.metrics import wilson_interval


@pytest.mark.parametrize(("k", "lo", "hi"), [(28, 61.9, 88.3), (23, 47.6, 77.5), (30, 68.1, 92.1)])
def test_wilson_known_answers(k, lo, hi):
    a, b = wilson_interval(k, 36)
    assert (round(100 * a, 1), round(100 * b, 1)) == (lo, hi)


def test_kappa_and_its_undefined_case():
    assert PD._kappa([1, 1, 0, 0], [1, 1, 0, 0]) == pytest.approx(1.0)
    assert PD._kappa([1, 0, 1, 0], [0, 1, 0, 1]) == pytest.approx(-1.0)
    assert math.isnan(PD._kappa([1, 1, 1], [1, 1, 1]))


def test_mmrv_without_ties():
    assert PD.mmrv([0.1, 0.5, 0.9], [0.2, 0.4, 0.8]) == 0.0
    # One swapped pair: each of the two targets sees a violation of |0.8 - 0.4|.
    assert PD.mmrv([0.1, 0.9, 0.5], [0.2, 0.4, 0.8]) == pytest.approx((0.4 + 0.4 + 0) / 3)


@pytest.mark.parametrize(
    ("sim", "hw", "expected"),
    [
        # Simulation ties, hardware differs: only the member with the higher hardware
        # rate (the second) satisfies hw_i > hw_j without sim_i > sim_j.
        ([0.5, 0.5], [0.2, 0.6], 0.4 / 2),
        ([0.5, 0.5], [0.6, 0.2], 0.4 / 2),
        # Hardware ties: the violation is charged |hw_i - hw_j| = 0.
        ([0.2, 0.6], [0.5, 0.5], 0.0),
        # Both tie.
        ([0.5, 0.5], [0.5, 0.5], 0.0),
        # Both platforms tie on different pairs: sim ties (1, 2), hardware ties (0, 1).
        # Only target 2 against target 1 violates (0.7 = 0.7 but 0.9 > 0.3), charged 0.6;
        # target 1 against 0 violates with the hardware tie's charge 0.
        ([0.1, 0.7, 0.7], [0.3, 0.3, 0.9], 0.6 / 3),
        # The example, in ninths: 0.400 under SimplerEnv's rule (0.489 under `<`).
        ([9 / 9, 7 / 9, 6 / 9, 5 / 9, 5 / 9], [9 / 9, 2 / 9, 8 / 9, 6 / 9, 0 / 9], 0.4),
    ],
)
def test_mmrv_ties_follow_simplerenv(sim, hw, expected):
    assert PD.mmrv(sim, hw) == pytest.approx(expected)


@given(
    st.lists(st.integers(0, 9), min_size=2, max_size=6),
    st.randoms(use_true_random=False),
)
def test_mmrv_is_zero_when_both_platforms_order_targets_alike(counts, rnd):
    # Hardware rates: a strictly increasing map of the simulated ones keeps every
    # comparison, ties included, so nothing is violated.
    sim = [k / 9 for k in counts]
    levels = sorted(set(counts))
    hw_of = dict(zip(levels, sorted(rnd.sample(range(100), len(levels))), strict=True))
    hw = [hw_of[k] / 100 for k in counts]
    assert PD.mmrv(sim, hw) == 0.0


def _mmrv_brute_force(sim_k: list[int], hw_k: list[int], n: int) -> Fraction:
    """MMRV from its definition, exactly, on per-target success counts out of n: all
    ordered pairs (i, j), a violation when the strict orders differ, charged
    |hw_i - hw_j|; the worst charge per target, averaged over targets."""
    worst = {i: Fraction(0) for i in range(len(sim_k))}
    for i, j in itertools.product(range(len(sim_k)), repeat=2):
        if (sim_k[i] > sim_k[j]) is not (hw_k[i] > hw_k[j]):
            worst[i] = max(worst[i], Fraction(abs(hw_k[i] - hw_k[j]), n))
    return sum(worst.values(), Fraction(0)) / len(sim_k)


@given(
    st.integers(1, 9).flatmap(
        lambda n: st.tuples(
            st.just(n),
            st.lists(st.tuples(st.integers(0, n), st.integers(0, n)), min_size=1, max_size=6),
        )
    )
)
def test_mmrv_equals_a_brute_force_of_its_definition(case):
    # Random rate vectors (ties on either platform included), not only order-preserving ones.
    n, pairs_k = case
    sim_k, hw_k = [a for a, _ in pairs_k], [b for _, b in pairs_k]
    got = PD.mmrv([k / n for k in sim_k], [k / n for k in hw_k])
    assert got == pytest.approx(float(_mmrv_brute_force(sim_k, hw_k, n)), abs=1e-12)


def test_mmrv_of_no_targets_is_nan_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert math.isnan(PD.mmrv([], []))


def test_mmrv_needs_one_rate_per_target_on_both_platforms():
    with pytest.raises(ValueError, match="3 simulated rates against 2"):
        PD.mmrv([0.1, 0.2, 0.3], [0.1, 0.2])


def _config(repetitions=3):
    return {
        "hardware": {"pairs": {"targets": ["T1", "T2", "T3", "T4"],
                               "primitives": ["orbit", "patch", "survey"],
                               "repetitions": repetitions, "seed": 7}},
        "sim": {"layout": {"id": "pool-a"}, "task_texts": "resources/sim/task_texts.yaml"},
    }  # fmt: skip


def test_design_manifest_has_36_one_to_one_pairs():
    m = pairs.design_manifest(_config())
    assert len(m) == 36 and m["pair_id"].is_unique
    assert m.groupby(["target", "reference_primitive"]).size().eq(3).all()
    # One layout (start pose) per target and repetition, shared by the primitives.
    assert m.groupby("layout_id")["seed"].nunique().eq(1).all()
    assert m["layout_id"].nunique() == 12
    # Each pair's text is one of its primitive's phrasings, drawn per pair (seeded).
    from coralplan.sim.manifest import task_texts

    phrasings = task_texts(_config()["sim"], needed=["orbit", "patch", "survey"])
    for prim, group in m.groupby("reference_primitive"):
        assert set(group["task_text"]) <= set(phrasings[prim])
    assert m["task_text"].nunique() > 3
    assert m.equals(pairs.design_manifest(_config()))


def test_duplicate_and_many_to_one_pairings_are_rejected():
    m = pairs.design_manifest(_config())
    dup = m.copy()
    dup.loc[1, "pair_id"] = "P001"
    with pytest.raises(pairs.PairingError, match="duplicate pair id: pair_id 'P001'"):
        pairs.validate_manifest(dup)
    many = m.copy()
    many.loc[5, "sim_episode_id"] = many.loc[4, "sim_episode_id"]
    with pytest.raises(pairs.PairingError, match=r"sim_episode_id used by several pairs.*P005"):
        pairs.validate_manifest(many)
    rows = [{"episode_id": "a", "pair_id": "P001", "target": "T1", "repetition": 1,
             "requested_primitive": "orbit", "task_text": "x", "layout_id": "L"},
            {"episode_id": "b", "pair_id": "P001", "target": "T1", "repetition": 2,
             "requested_primitive": "orbit", "task_text": "x", "layout_id": "L"},
            {"episode_id": "u", "pair_id": None, "target": "T1", "repetition": None,
             "requested_primitive": None, "task_text": None, "layout_id": None}]  # fmt: skip
    with pytest.raises(pairs.PairingError, match="duplicate pair id"):
        pairs.manifest_from_logs(rows)
    assert len(pairs.manifest_from_logs(rows[:1] + rows[2:])) == 1  # unlabelled left out


def _meta(m, side):
    return {
        r[f"{side}_episode_id"]: {"target": r["target"], "reference_primitive": r["reference_primitive"],
                                  "task_text": r["task_text"], "layout_id": r["layout_id"],
                                  "platform": "hardware_emulated" if side == "hw" else "sim",
                                  "predicted_primitive": "orbit", "executable": True,
                                  "executed_primitive": "orbit"}
        for r in m.to_dict("records")
    }  # fmt: skip


def test_link_checks_layout_and_task_text():
    m = pairs.design_manifest(_config(1))
    hw, sim = _meta(m, "hw"), _meta(m, "sim")
    assert len(pairs.link_pairs(m, hw, sim)) == 12
    sim["simhw-P002"]["task_text"] = "something else"
    with pytest.raises(
        pairs.PairingError, match="pair P002: sim episode 'simhw-P002' has task_text"
    ):
        pairs.link_pairs(m, hw, sim)
    del sim["simhw-P002"]
    with pytest.raises(pairs.PairingError, match="has no log"):
        pairs.link_pairs(m, hw, sim)


def _scores(sim_o, hw_o, targets):
    rows = []
    for i, (so, ho, t) in enumerate(zip(sim_o, hw_o, targets, strict=True)):
        row = {"pair_id": f"P{i + 1:03d}", "target": t, "hw_platform": "hardware_emulated"}
        for side, o in (("sim", so), ("hw", ho)):
            row.update(
                {
                    f"{side}_keeping_pass": bool(o),
                    f"{side}_coverage_pass": bool(o),
                    f"{side}_S": 1,
                    f"{side}_O": o,
                    f"{side}_J": o,
                    f"{side}_predicted_primitive": "orbit",
                    f"{side}_executed_primitive": "orbit",
                    f"{side}_executable": True,
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)  # fmt: skip


def test_tables_are_labelled_emulated_and_count_correctly():
    s = _scores([1, 1, 0, 1], [1, 0, 0, 0], ["T1", "T1", "T2", "T2"])
    label = PD.hardware_label(s["hw_platform"].tolist())
    assert label == PD.EMULATED_LABEL
    assert PD.hardware_label(["hardware", "hardware"]) == PD.PHYSICAL_LABEL
    table = PD.paired_table(s, label)
    assert label in table.columns
    rows = {r.cells[0]: r.cells for r in table.rows if hasattr(r, "cells")}
    assert rows["Observation (O)"][1:] == ["75.0 (3/4)", "25.0 (1/4)", "50.0 (2/4)"]
    assert rows["Target 1"][1:3] == ["100.0 (2/2)", "50.0 (1/2)"]
    assert rows["Matched"] == ["Matched", "Incomplete", "1", "3"]  # the last Matched row
    assert PD.kc_counts(s, "hw") == (1, 0, 0, 3)
    agree = {r.cells[0]: r.cells[1] for r in PD.agreement_table(s, label).rows}
    assert agree["Pearson r, per-target O rate"] == "1.000"  # (1, .5) vs (.5, 0)
    assert agree["MMRV, per-target O rate"] == "0.000"
    assert agree["O verdicts agree"] == "50.0 (2/4)"


# A mixed set of six pairs on three targets: every Table IV and agreement cell below is
# derived by hand in the comments (rates k/6; Wilson by its formula, z = 1.96).
SPEC = [
    # target, sim (K, C, S, O), hw (K, C, S, O), sim (predicted, executed), hw (...), hw executable
    ("T1", (1, 1, 1, 1), (1, 1, 1, 1), ("orbit", "orbit"), ("orbit", "orbit"), True),
    ("T1", (1, 1, 0, 1), (1, 1, 0, 1), ("patch", "patch"), ("patch", "patch"), True),
    ("T2", (1, 1, 1, 1), (0, 1, 1, 0), ("survey", "survey"), ("survey", "survey"), True),
    ("T2", (0, 1, 1, 0), (1, 1, 1, 1), ("orbit", "orbit"), ("orbit", "orbit"), True),
    ("T3", (1, 1, 1, 1), (1, 1, 0, 1), ("patch", "patch"), ("survey", "patch"), True),
    ("T3", (1, 1, 1, 1), (0, 0, 0, 0), ("orbit", "orbit"), ("top_view", None), False),
]


def _mixed_scores():
    rows = []
    for i, (target, sim, hw, sim_p, hw_p, hw_x) in enumerate(SPEC):
        row = {"pair_id": f"P{i + 1:03d}", "target": target, "hw_platform": "hardware_emulated"}
        for side, (k, c, s, o), (pred, executed), x in (
            ("sim", sim, sim_p, True),
            ("hw", hw, hw_p, hw_x),
        ):
            row.update(
                {
                    f"{side}_keeping_pass": bool(k),
                    f"{side}_coverage_pass": bool(c),
                    f"{side}_S": s,
                    f"{side}_O": o,
                    f"{side}_J": s * o,
                    f"{side}_predicted_primitive": pred,
                    f"{side}_executed_primitive": executed,
                    f"{side}_executable": x,
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def test_paired_table_every_cell():
    table = PD.paired_table(_mixed_scores(), "HW")
    assert table.columns == ["Outcome", "Simulation", "HW", "Agreement"]
    assert table.caption.startswith("Selection and observation outcomes in 6 matched")
    assert "hardware column: HW." in table.caption
    cells = [r.cells if hasattr(r, "cells") else r.title for r in table.rows]
    assert cells == [
        # K: sim 1,1,1,0,1,1; hw 1,1,0,1,1,0; equal in pairs 1, 2, 5
        ["Target keeping", "83.3 (5/6)", "66.7 (4/6)", "50.0 (3/6)"],
        ["Coverage pass", "100.0 (6/6)", "83.3 (5/6)", "83.3 (5/6)"],
        # S: sim 1,0,1,1,1,1; hw 1,0,1,1,0,0
        ["Selection (S)", "83.3 (5/6)", "50.0 (3/6)", "66.7 (4/6)"],
        ["Observation (O)", "83.3 (5/6)", "66.7 (4/6)", "50.0 (3/6)"],
        # J = S * O: sim 1,0,1,0,1,1; hw 1,0,0,1,0,0
        ["Joint (J)", "66.7 (4/6)", "33.3 (2/6)", "33.3 (2/6)"],
        "Selection-observation decomposition (counts)",
        ["Selection", "Observation", "Simulation", "HW"],
        ["Matched", "Complete", "4", "2"],
        ["Matched", "Incomplete", "1", "1"],
        ["Mismatched", "Complete", "1", "2"],
        ["Mismatched", "Incomplete", "0", "1"],
        "Observation completion by target (sim / hardware)",
        ["Target 1", "100.0 (2/2)", "100.0 (2/2)", "100.0 (2/2)"],
        ["Target 2", "50.0 (1/2)", "50.0 (1/2)", "0.0 (0/2)"],
        ["Target 3", "100.0 (2/2)", "50.0 (1/2)", "50.0 (1/2)"],
        "95% Wilson intervals (scipy binomtest, method='wilson')",
        # 5/6: (5 + 1.92) / 9.84 -+ 0.199 * sqrt(5/6 + 0.96) = 0.703 -+ 0.267
        ["Observation (O), 95% CI", "[43.6, 97.0]", "[30.0, 90.3]", ""],
        ["Joint (J), 95% CI", "[30.0, 90.3]", "[9.7, 70.0]", ""],
    ]
    bold = {r.cells[0]: r.bold for r in table.rows if hasattr(r, "cells")}
    assert bold["Joint (J)"] == (0, 1, 2) and bold["Observation (O)"] == ()
    assert table.notes == (
        "Every hardware recording scored here passed the merge's checks "
        "(hardware.merge: mocap streams cover its frames, enough valid post-transient "
        "frames; see the merge report): none scores K = 0 for want of scored frames.",
    )


def test_agreement_table_every_cell():
    table = PD.agreement_table(_mixed_scores(), "HW")
    assert table.caption == "Simulation versus HW agreement over 6 pairs."
    assert table.columns == ["Measure", "Value", "Detail"]
    assert table.notes == (
        PD.MMRV_TIES,
        "Correlations and MMRV use per-target rates (one value per target).",
    )
    assert [r.cells for r in table.rows] == [
        # predicted differ in P005 (patch / survey) and P006 (orbit / top_view)
        ["Predicted primitive identical", "66.7 (4/6)", ""],
        ["Executed primitive identical", "83.3 (5/6)", "sim / hw orbit / none: 1"],
        # P005's hardware side executed patch for a survey prediction
        ["Execution follows prediction (both sides)", "83.3 (5/6)", ""],
        ["O verdicts agree", "50.0 (3/6)", "both 3, sim only 2, hw only 1, neither 0"],
        ["O verdicts agree, action-matched pairs", "60.0 (3/5)", ""],
        # O: p_o = 1/2, p_e = 5/6 * 4/6 + 1/6 * 2/6 = 11/18, kappa = (1/2 - 11/18) / (7/18)
        ["Cohen's kappa, O verdicts", "-0.286", "n = 6 pairs"],
        # J: p_o = 1/3, p_e = 4/6 * 2/6 + 2/6 * 4/6 = 4/9, kappa = (1/3 - 4/9) / (5/9)
        ["Cohen's kappa, J verdicts", "-0.200", "n = 6 pairs"],
        # per-target O: sim (1, 1/2, 1), hw (1, 1/2, 1/2); deviations (1, -2, 1)/6 and
        # (2, -1, -1)/6 give r = 3/6; the ranks give the same; MMRV: T1 against T3 is
        # charged 1/2 (sim ties, hw 1 > 1/2), T3 against T2 0 (hw tie): (1/2 + 0 + 0) / 3
        ["Pearson r, per-target O rate", "0.500", "3 targets"],
        ["Spearman rho, per-target O rate", "0.500", "3 targets"],
        ["MMRV, per-target O rate", "0.167", "3 targets, ties: see note"],
        # per-target J: sim (1/2, 1/2, 1), hw (1/2, 1/2, 0): opposite orders, every
        # target charged 1/2
        ["Pearson r, per-target J rate", "-1.000", "3 targets"],
        ["Spearman rho, per-target J rate", "-1.000", "3 targets"],
        ["MMRV, per-target J rate", "0.500", "3 targets, ties: see note"],
    ]


def test_keeping_coverage_csv(tmp_path):
    # (K, C) sim: 5 x (1, 1) and P004 (0, 1); hw: 4 x (1, 1), P003 (0, 1), P006 (0, 0)
    PD.write_kc_csv(tmp_path / "kc.csv", _mixed_scores(), "HW", {"config_hash": "abc"})
    lines = (tmp_path / "kc.csv").read_text().splitlines()
    body = lines[lines.index("cell,K_pass,C_pass,meaning,simulation,hardware,hardware_label") :]
    assert body[1:] == [
        "both_pass,True,True,Observation complete,5,4,HW",
        "keeping_only,True,False,Insufficient coverage,0,0,HW",
        "coverage_only,False,True,Target-keeping failure,1,1,HW",
        "neither,False,False,Both criteria fail,0,1,HW",
    ]
    assert lines[: lines.index(body[0])] == ["# config_hash: abc", "# hardware_label: HW"]


def _pair_logs(tmp_path, m, kept, **meta_update):
    """Synthetic logs of both sides of each pair of manifest `m`: `kept(side, i)` of 20
    frames of pair i keep the target; the metadata is `_meta`'s, updated."""
    from coralplan import io
    from tests.sim.synthlogs import synthetic_log

    paths = {"hw": [], "sim": []}
    for side in ("hw", "sim"):
        for i, (eid, meta) in enumerate(_meta(m, side).items()):
            path = synthetic_log(
                tmp_path / f"{eid}.parquet", eid, "patch", "patch", kept=kept(side, i)
            )
            table = io.read_parquet(path)
            episode = io.read_parquet_metadata(path)["episode"]
            meta = {**episode, **meta, **meta_update, "episode_id": eid}
            io.write_parquet(path, table, metadata={"episode": meta})
            paths[side].append(path)
    return paths


def test_score_pairs_scores_both_sides_of_each_pair(tmp_path):
    """score_pairs links the manifest's pairs to their logs and scores each side with
    score_episode: here every hardware log keeps the target in 15 of 20 frames (K = 0.75
    < 0.8), every simulated one in 16 (K = 0.8, kept)."""
    from coralplan import io

    m = pairs.design_manifest(_config(1))
    paths = _pair_logs(tmp_path, m, lambda side, i: 15 if side == "hw" else 16)
    scores = PD.score_pairs(m, paths["hw"], paths["sim"], metrics_main())
    assert list(scores["pair_id"]) == list(m["pair_id"])
    assert (scores["sim_K"] == 0.8).all() and (scores["hw_K"] == 0.75).all()
    assert scores["sim_keeping_pass"].all() and not scores["hw_keeping_pass"].any()
    assert (scores["sim_n_frames"] == 20).all() and (scores["hw_n_scored"] == 20).all()
    assert set(scores["hw_platform"]) == {"hardware_emulated"}
    with pytest.raises(ValueError, match="not an episode log"):
        io.write_parquet(tmp_path / "bare.parquet", pd.DataFrame({"a": [1]}))
        PD.load_episode(tmp_path / "bare.parquet")


def metrics_main():
    from coralplan.scoring.metrics import Criteria

    return Criteria()


def _edge_scores():
    """Pair 1: nothing predicted or executed on either side (both non-executable); pair 2:
    orbit / patch; pair 3: survey / patch, where hardware predicted orbit (executable)."""
    s = _scores([1, 0, 1], [0, 0, 1], ["T2", "T1", "T1"])
    s["sim_predicted_primitive"] = [None, "orbit", "survey"]
    s["sim_executed_primitive"] = [None, "orbit", "survey"]
    s["hw_predicted_primitive"] = [None, "patch", "orbit"]
    s["hw_executed_primitive"] = [None, "patch", "patch"]
    s["sim_executable"] = s["hw_executable"] = [False, True, True]
    return s


def test_agreement_table_edge_cases():
    rows = {r.cells[0]: r.cells[1:] for r in PD.agreement_table(_edge_scores(), "HW").rows}
    assert rows["Predicted primitive identical"] == ["33.3 (1/3)", ""]  # both predicted nothing
    assert rows["Executed primitive identical"] == [
        "33.3 (1/3)",
        "sim / hw orbit / patch: 1; sim / hw survey / patch: 1",
    ]
    # Pair 3's hardware side executed patch for an orbit prediction; pair 1 executes nothing.
    assert rows["Execution follows prediction (both sides)"] == ["66.7 (2/3)", ""]
    no_match = PD.agreement_table(_edge_scores().iloc[1:], "HW").rows
    assert {r.cells[0]: r.cells[1] for r in no_match}[
        "O verdicts agree, action-matched pairs"
    ] == "--"
    assert PD.paired_table(_edge_scores(), "HW").name == "paired"
    assert PD.agreement_table(_edge_scores(), "HW").name == "paired_agreement"


def test_target_rows_drop_only_the_t_of_a_target_name():
    table = PD.paired_table(_scores([1, 0], [1, 1], ["X1", "T4"]), "HW")
    names = [r.cells[0] for r in table.rows if hasattr(r, "cells")]
    by_target = [n for n in names if n.startswith("Target ") and n != "Target keeping"]
    assert by_target == ["Target 4", "Target X1"]


def test_table_iv_caption():
    assert PD.paired_table(_edge_scores(), "HW").caption == (
        "Selection and observation outcomes in 3 matched simulation--hardware pairs; "
        "hardware column: HW. Rates are percentages with counts in parentheses. "
        "Agreement denotes matching binary verdicts for the indicated metric. Coverage is "
        "scored for the primitive executed on each platform; joint success requires both "
        "reference-matched selection and observation completion."
    )


def test_per_target_rates_are_in_target_order():
    rates = PD.per_target_rates(_edge_scores(), "O")  # T2's pair comes first
    assert list(rates.index) == ["T1", "T2"]
    assert rates.loc["T1"].tolist() == [2, 0.5, 0.5, 1, 1]


def test_kappa_and_correlation_edge_cases():
    from scipy import stats

    # One platform constant, the other not: kappa is defined (p_o = p_e = 2/3 -> 0).
    assert PD._kappa([1, 1, 1], [1, 0, 1]) == 0.0
    assert math.isnan(PD._corr(stats.pearsonr, np.array([]), np.array([])))
    assert math.isnan(PD._corr(stats.pearsonr, np.array([0.5]), np.array([0.5])))
    # Rates spanning exactly 0 to 1 (ptp 1) are no constant.
    x, y = np.array([0.0, 1.0, 1.0]), np.array([0.0, 1.0, 0.5])
    assert PD._corr(stats.pearsonr, x, y) == pytest.approx(0.8660254)
    assert PD._corr(stats.pearsonr, y, x) == pytest.approx(0.8660254)
    # One platform's rates constant: NaN by the guard, without scipy's
    # ConstantInputWarning in the job log.
    flat, spread = np.array([0.5, 0.5, 0.5]), np.array([0.0, 0.5, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for fn in (stats.pearsonr, stats.spearmanr):
            assert math.isnan(PD._corr(fn, flat, spread))
            assert math.isnan(PD._corr(fn, spread, flat))


def test_executed_primitive_detail_names_a_side_that_executed_nothing():
    s = _scores([0], [1], ["T1"])
    s["sim_predicted_primitive"] = s["sim_executed_primitive"] = [None]
    s["sim_executable"] = [False]
    rows = {r.cells[0]: r.cells[1:] for r in PD.agreement_table(s, "HW").rows}
    assert rows["Executed primitive identical"] == ["0.0 (0/1)", "sim / hw none / orbit: 1"]


def _run_config():
    """The pairs of `_config(1)` scored under a main setting named 'Loose' whose K
    threshold (0.75) differs from the default's 0.8, so the scores show that run_paired
    scored with the config's criteria."""
    cfg = _config(1)
    cfg["scoring"] = {
        "iou_threshold": 0.5, "keeping_threshold": 0.75, "orbit_min_span_deg": 150.0,
        "patch_standoff_m": 0.30, "main_setting": "Loose",
        "settings": {"Loose": {"patch_min_fraction": 0.8, "patch_tolerance_m": 0.05,
                               "survey_min_span_m": 3.5},
                     "Tight": {"patch_min_fraction": 1.0, "patch_tolerance_m": 0.0,
                               "survey_min_span_m": 9.0}},
    }  # fmt: skip
    return cfg


def _run(tmp_path, cfg, m, paths):
    manifest = tmp_path / "manifest.csv"
    manifest.write_text(m.to_csv(index=False, lineterminator="\n"))
    out = tmp_path / "out"
    scores = PD.run_paired(
        cfg, manifest, paths["hw"], paths["sim"], out / "paired_scores.parquet",
        out / "paired", out / "paired_agreement", out / "paired_kc.csv",
    )  # fmt: skip
    return scores, out


def test_run_paired_writes_the_scores_tables_and_counts(tmp_path):
    """Every pair executes patch (standoff held in every frame: coverage passes); the
    simulated side keeps the target in 16 of 20 frames (K = 0.8), the hardware side in
    15 (K = 0.75, kept at the config's threshold 0.75) in pairs 1, 3, ..., 11 and 14
    (0.7, lost) in pairs 2, 4, ..., 12. S = 1 in the four patch-reference pairs P002,
    P005, P008, P011; hardware J = 1 only in P005 and P011."""
    from coralplan import io
    from coralplan import tables as T
    from coralplan.provenance import provenance

    cfg = _run_config()
    m = pairs.design_manifest(cfg)
    paths = _pair_logs(
        tmp_path / "logs", m, lambda side, i: 16 if side == "sim" else (15 if i % 2 == 0 else 14),
        predicted_primitive="patch", executed_primitive="patch", accepted=True,
    )  # fmt: skip
    scores, out = _run(tmp_path, cfg, m, paths)
    label = PD.EMULATED_LABEL
    prov = provenance(cfg, hardware_platform=label, criteria="Loose")
    assert sorted(p.name for p in out.iterdir()) == [
        "paired.csv", "paired.md", "paired.tex", "paired_agreement.csv",
        "paired_agreement.md", "paired_kc.csv", "paired_scores.parquet",
    ]  # fmt: skip
    # The scores: one row per manifest pair, scored under the config's 'Loose' criteria.
    assert list(scores["pair_id"]) == list(m["pair_id"])
    assert list(scores["hw_keeping_pass"]) == [True, False] * 6
    assert scores["sim_O"].tolist() == [1] * 12
    assert scores["hw_J"].tolist() == [0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1, 0]
    assert io.read_parquet_metadata(out / "paired_scores.parquet") == {
        "paired": {"hardware_label": label},
        "provenance": json.loads(json.dumps(prov)),
    }
    pd.testing.assert_frame_equal(io.read_parquet(out / "paired_scores.parquet"), scores)
    # Table IV in three formats and the agreement table in two, stamped with `prov`.
    table = PD.paired_table(scores, label)
    for suffix, render in ((".tex", T.render_tex), (".md", T.render_md), (".csv", T.render_csv)):
        assert (out / "paired").with_suffix(suffix).read_text() == render(table, prov)
    agree = PD.agreement_table(scores, label)
    for suffix, render in ((".md", T.render_md), (".csv", T.render_csv)):
        assert (out / "paired_agreement").with_suffix(suffix).read_text() == render(agree, prov)
    md = (out / "paired.md").read_text().splitlines()
    assert "| Target keeping | 100.0 (12/12) | 50.0 (6/12) | 50.0 (6/12) |" in md
    assert "| Selection (S) | 33.3 (4/12) | 33.3 (4/12) | 100.0 (12/12) |" in md
    assert "| Observation (O) | 100.0 (12/12) | 50.0 (6/12) | 50.0 (6/12) |" in md
    assert "| **Joint (J)** | **33.3 (4/12)** | **16.7 (2/12)** | 83.3 (10/12) |" in md
    assert "<!-- criteria: Loose -->" in md
    assert f"<!-- hardware_platform: {label} -->" in md
    kc = (out / "paired_kc.csv").read_text()
    assert kc.endswith(
        "both_pass,True,True,Observation complete,12,6,Emulated hardware (pool twin)\n"
        "keeping_only,True,False,Insufficient coverage,0,0,Emulated hardware (pool twin)\n"
        "coverage_only,False,True,Target-keeping failure,0,6,Emulated hardware (pool twin)\n"
        "neither,False,False,Both criteria fail,0,0,Emulated hardware (pool twin)\n"
    )
    assert kc.startswith(T.csv_provenance_header({**prov, "hardware_label": label}))


def test_run_paired_reads_the_manifest_as_written(tmp_path):
    """Physical logs (every hardware episode says `platform: hardware`) are labelled as a
    physical ROV; an empty manifest cell is missing, but a layout id that pandas would
    read as missing by default ('NA') is the text the operator wrote."""
    from coralplan import io

    cfg = _run_config()
    m = pairs.design_manifest(cfg).iloc[:3].copy()
    m["layout_id"] = ["NA", "pool-a/T1-r1", "None"]
    m["repetition"] = [1, None, 3]  # a recording whose manifest gives no repetition
    paths = _pair_logs(tmp_path / "logs", m, lambda side, i: 20)
    for path in paths["hw"]:
        meta = io.read_parquet_metadata(path)["episode"]
        io.write_parquet(
            path, io.read_parquet(path), metadata={"episode": {**meta, "platform": "hardware"}}
        )
    scores, out = _run(tmp_path, cfg, m, paths)
    assert scores["layout_id"].tolist() == ["NA", "pool-a/T1-r1", "None"]
    assert scores["repetition"].isna().tolist() == [False, True, False]
    assert scores["repetition"].iloc[[0, 2]].tolist() == [1, 3]
    assert io.read_parquet_metadata(out / "paired_scores.parquet")["paired"] == {
        "hardware_label": PD.PHYSICAL_LABEL
    }
    assert "| Outcome | Simulation | Physical ROV | Agreement |" in (out / "paired.md").read_text()
