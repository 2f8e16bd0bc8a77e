"""Table I metrics against hand-computed cases, and the seed aggregation order."""

import math

import numpy as np
import pandas as pd
import pytest

from coralplan.planner.metrics import plan_metrics, seed_aggregate, slot_macro_f1
from coralplan.planner.scores import aggregate, planning_table

REF = pd.DataFrame(
    {
        "record_id": ["a", "b", "c", "d"],
        "primitive": ["orbit", "orbit", "survey", "patch"],
        "view": ["oblique", "oblique", "wide", "close_up"],
        "priority": ["high", "low", "low", "high"],
        "task_type": ["reconstruction"] * 2 + ["area_mapping", "condition_assessment"],
    }
)


def pred(rows, accepted=(True, True, True, True)):
    frame = pd.DataFrame(rows, columns=["record_id", "primitive", "view", "priority", "task_type"])
    frame["accepted"] = list(accepted)
    frame["executable"] = frame["accepted"]
    return frame


def test_hand_computed_case():
    p = pred(
        [
            # d first: predictions are aligned on record_id, not on row order
            ("d", "patch", "close_up", "high", "condition_assessment"),  # exact
            ("a", "orbit", "oblique", "high", "reconstruction"),  # exact
            ("b", "survey", "oblique", "low", "reconstruction"),  # wrong primitive
            ("c", "survey", "wide", "low", "area_mapping"),  # exact, but parse NOT accepted
        ],
        accepted=(True, True, True, False),
    )
    m = plan_metrics(REF, p)
    assert m["n"] == 4
    assert m["prim"] == pytest.approx(2 / 4)  # a, d (c is not accepted -> wrong)
    assert m["exact"] == pytest.approx(2 / 4)
    # primitive: truth o o s p / pred o s - p ; labels {orbit, patch, survey}
    # orbit P=1 R=1/2 F=2/3; patch F=1; survey P=0 R=0 F=0 -> (2/3+1+0)/3
    assert m["f1_primitive"] == pytest.approx((2 / 3 + 1 + 0) / 3)
    # view: truth ob ob w cu / pred ob ob - cu -> oblique 1, wide 0, close_up 1
    assert m["f1_view"] == pytest.approx(2 / 3)
    # priority: truth h l l h / pred h l - h -> high 1; low P=1 R=1/2 F=2/3
    assert m["f1_priority"] == pytest.approx((1 + 2 / 3) / 2)
    # task: truth r r am ca / pred r r - ca -> r 1, am 0, ca 1
    assert m["f1_task_type"] == pytest.approx(2 / 3)
    expected = np.mean([(2 / 3 + 1) / 3, 2 / 3, (1 + 2 / 3) / 2, 2 / 3])
    assert m["plan_f1"] == pytest.approx(expected)
    # micro over 16 pooled decisions: 12 predicted (c rejected), 11 right (b's primitive
    # is wrong) -> P = 11/12, R = 11/16, F1 = 2 * 11 / (12 + 16)
    assert m["plan_f1_micro"] == pytest.approx(22 / 28)
    # accepted 3/4, executable as accepted here; per-slot accuracy: primitive a, d;
    # view a, b, d; priority a, b, d; task a, b, d (c is rejected: wrong everywhere)
    assert (m["accepted"], m["executable"]) == (0.75, 0.75)
    assert [m[f"acc_{s}"] for s in ("primitive", "view", "priority", "task_type")] == [
        0.5,
        0.75,
        0.75,
        0.75,
    ]


def test_an_accepted_plan_with_a_missing_slot_misses_that_slot_only():
    # b is accepted with three slots: its missing task_type is a miss, never a label.
    p = pred(
        [
            ("a", "orbit", "oblique", "high", "reconstruction"),
            ("b", "orbit", "oblique", "low", None),
            ("c", "survey", "wide", "low", "area_mapping"),
            ("d", "patch", "close_up", "high", "condition_assessment"),
        ]
    )
    m = plan_metrics(REF, p)
    assert m["acc_task_type"] == 0.75 and m["exact"] == 0.75
    # task: truth r r am ca / pred r - am ca -> r P=1 R=1/2 F=2/3; am 1; ca 1
    assert m["f1_task_type"] == pytest.approx((2 / 3 + 1 + 1) / 3)


def test_alignment_errors_name_the_records():
    p = pred([(r, "orbit", "oblique", "high", "reconstruction") for r in "abcd"])
    many = pd.concat([REF] + [REF.assign(record_id=f"x{i}") for i in range(6)])
    with pytest.raises(KeyError, match=r"\['x0', 'x1', 'x2', 'x3', 'x4'\] \(6 missing\)"):
        plan_metrics(many, p)
    dup = pd.concat([p, p.iloc[[1, 2]]])
    with pytest.raises(ValueError, match=r"duplicate predictions for \['b', 'c'\]"):
        plan_metrics(REF, dup)
    # At most five of them are named.
    with pytest.raises(ValueError, match=r"for \['a', 'b', 'c', 'd', 'a'\]"):
        plan_metrics(REF, pd.concat([p, p, p]))


def test_predicted_only_class_counts_in_macro_average():
    # 'top_view' never in the truth: it is in the label set with F1 0.
    assert slot_macro_f1(["orbit", "orbit"], ["orbit", "top_view"]) == pytest.approx(
        (2 / 3 + 0) / 2
    )


def test_missing_prediction_is_an_error():
    with pytest.raises(KeyError, match="no prediction"):
        plan_metrics(REF, pred([("a", "orbit", "oblique", "high", "reconstruction")], (True,)))


def test_seed_aggregation_averages_shuffles_within_seed_first():
    scores = pd.DataFrame(
        {
            "seed": [42, 42, 42, 43, 44],
            "prim": [0.1, 0.2, 0.6, 0.5, 0.7],
        }
    )
    mean, sd, n = seed_aggregate(scores, "prim")
    seed_means = [0.3, 0.5, 0.7]
    assert n == 3
    assert mean == pytest.approx(0.5)
    assert sd == pytest.approx(np.std(seed_means, ddof=1))
    # pooling the five rows would give another mean: the order matters
    assert mean != pytest.approx(scores["prim"].mean())
    assert math.isnan(seed_aggregate(scores[scores.seed == 43], "prim")[1])


def test_rounding_happens_after_aggregation():
    # Prim of three seeds, in percent: 66.649, 66.649, 66.660.
    # Unrounded: mean 199.958 / 3 = 66.6527 -> "66.7"; deviations -0.00367, -0.00367,
    # +0.00733 give SD sqrt(8.07e-5 / 2) = 0.00635 -> "0.0". Rounded first to 0.1 pp
    # (66.6, 66.6, 66.7): mean 66.633 -> "66.6" and SD 0.0577 -> "0.1". The two orders
    # print differently, so the cell says which one ran.
    scores = pd.DataFrame(
        {
            "family": ["full"] * 3,
            "split": ["test"] * 3,
            "seed": [42, 43, 44],
            "n": [10] * 3,
            "prim": [0.66649, 0.66649, 0.66660],
            "exact": [0.5] * 3,
            "plan_f1": [0.4] * 3,
            "plan_f1_micro": [0.5] * 3,
        }
    )
    agg = aggregate(scores)
    assert agg.loc[0, "prim_mean"] == pytest.approx(66.65267, abs=1e-5)
    assert agg.loc[0, "prim_sd"] == pytest.approx(0.0063509, abs=1e-6)
    table = planning_table(agg, {"test": 10}, [42, 43, 44])
    row = [r for r in table.rows if hasattr(r, "cells")][0]
    assert row.cells[:3] == ["CoralPlan", "Synth", "66.7 ± 0.0"]


def test_table_layout_unreported_cells():
    rows = []
    for family in ("majority", "keyword", "image_only"):
        rows.append(
            {
                "family": family,
                "split": "test",
                "seed": 42 if family == "image_only" else None,
                "n": 4,
                "prim": 0.5,
                "exact": 0.25,
                "plan_f1": 0.3,
                "plan_f1_micro": 0.4,
            }
        )
    agg = aggregate(pd.DataFrame(rows))
    table = planning_table(agg, {"test": 4}, [42])
    cells = {r.cells[0]: r.cells for r in table.rows if hasattr(r, "cells")}
    assert cells["Majority class"][2:] == ["50.0", "--", "30.0", "40.0"]
    assert cells["Keyword-rule"][2:] == ["50.0", "--", "--", "--"]
    assert cells["Image-only ref."][2:] == ["50.0", "--", "30.0", "40.0"]  # one seed: no SD
