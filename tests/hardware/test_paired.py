"""Wilson known answers, agreement statistics, the pairing checks and Table IV."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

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
