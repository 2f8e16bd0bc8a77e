"""Planner diagnostics: the Exact ceiling against the generator itself, and the probe."""

import numpy as np
import pandas as pd
import pytest

from coralplan import vocab
from coralplan.data import grammar
from coralplan.planner import diagnostics as D

STATE = {
    "kind": "lone_colony",
    "viewpoint": "oblique",
    "range": "mid",
    "growth_form": "massive",
    "health": "healthy",
    "lesion": False,
}


def test_ceiling_by_hand():
    slip = grammar.SLOT_SLIP
    # Both conventions agree for a healthy massive colony seen obliquely: each slot's mode
    # is the intent's value, kept w.p. 1 - slip.
    c = D.slot_ceilings("orbit", STATE, with_cues=False)
    assert c == pytest.approx({"view": 1 - slip, "priority": 1 - slip, "task_type": 1 - slip})
    # A dead colony: priority low (initial) or medium (perturbed), pooled half and half.
    dead = {**STATE, "health": "dead"}
    c = D.slot_ceilings("orbit", dead, with_cues=False)
    assert c["priority"] == pytest.approx(0.5 * (1 - slip) + 0.5 * slip / 2)
    assert D.slot_ceilings("orbit", dead, False, "initial")["priority"] == pytest.approx(1 - slip)
    p = grammar.PRIORITY_CUE_PROB
    cued = D.slot_ceilings("orbit", dead, with_cues=True)
    assert cued["priority"] == pytest.approx(p + (1 - p) * c["priority"])
    refs = pd.DataFrame(
        [
            {"primitive": "orbit", "scene": "lone_colony-sand", "viewpoint": "oblique",
             "range": "mid", "growth_form": "massive", "health": "healthy",
             "convention": "initial"}
        ]
    )  # fmt: skip
    assert D.exact_ceiling(refs, False)["exact"] == pytest.approx((1 - slip) ** 3)
    assert D.exact_ceiling(refs.drop(columns="convention"), False) is None


@pytest.mark.parametrize("convention", grammar.CONVENTIONS)
@pytest.mark.parametrize(
    ("primitive", "health", "kind"),
    [("patch", "partial_bleaching", "close_patch"), ("orbit", "severe_bleaching", "lone_colony")],
)
def test_slot_model_matches_the_generator(primitive, health, kind, convention):
    """The ceiling's distributions are those `grammar.sample_plan` draws from."""
    rng = np.random.default_rng(0)
    state = {**STATE, "kind": kind, "health": health, "lesion": kind == "close_patch"}
    plans = pd.DataFrame(
        [grammar.sample_plan(rng, primitive, state, convention) for _ in range(20000)]
    )
    for slot, dist in D.slot_distributions(primitive, state, convention).items():
        freq = plans[slot].value_counts(normalize=True)
        for value in vocab.values(slot):
            assert freq.get(value, 0.0) == pytest.approx(dist[value], abs=0.012), (slot, value)


def test_rules_follow_the_image_and_the_primitive():
    for conv in grammar.CONVENTIONS:
        assert grammar.intent("patch", STATE, conv)["view"] == "close_up"
        assert grammar.intent("survey", STATE, conv)["view"] == "wide"
        assert grammar.intent("survey", STATE, conv)["task_type"] == "area_mapping"
        severe = {**STATE, "health": "severe_bleaching"}
        assert grammar.intent("orbit", severe, conv)["priority"] == "high"
    side = {**STATE, "viewpoint": "side"}
    assert grammar.intent("orbit", side, "initial")["view"] == "lateral"
    assert grammar.intent("orbit", side, "perturbed")["view"] == "oblique"  # massive: not tall
    lesion = {**STATE, "health": "partial_bleaching", "lesion": True}
    assert grammar.intent("orbit", lesion, "initial")["priority"] == "high"
    assert grammar.intent("orbit", {**lesion, "lesion": False}, "initial")["priority"] == "medium"
    # The two conventions differ in a few mappings only.
    differ = 0
    for prim in vocab.PRIMITIVES:
        for health in vocab.HEALTH:
            for form in ("massive", "columnar"):
                st = {**STATE, "health": health, "growth_form": form}
                a, b = (grammar.intent(prim, st, c) for c in grammar.CONVENTIONS)
                differ += sum(a[k] != b[k] for k in a)
    assert 0 < differ < 0.35 * len(vocab.PRIMITIVES) * len(vocab.HEALTH) * 2 * 3


def test_instruction_cues_never_contradict_the_plan():
    rng = np.random.default_rng(3)
    for i in range(2000):
        prim = vocab.PRIMITIVES[i % 4]
        conv = grammar.CONVENTIONS[i % 2]
        state = {**STATE, "health": vocab.HEALTH[(i // 4) % 4]}
        plan = grammar.sample_plan(rng, prim, state, conv)
        text, _ = grammar.instruction(rng, prim, state, plan, conv)
        for c in grammar.CONVENTIONS:
            for task, phrases in grammar._PURPOSE[c].items():
                if task != plan["task_type"]:
                    assert not any(ph in text for ph in phrases), (text, plan)
            for prio, phrases in grammar._PRIORITY[c].items():
                if prio != plan["priority"]:
                    assert not any(f" {ph}" in text for ph in phrases), (text, plan)


def test_probe_separates_separable_features_and_not_noise():
    rng = np.random.default_rng(1)
    y = np.array(["a", "b"] * 100)
    x = rng.normal(size=(200, 8)) + (y == "a")[:, None] * 3.0
    assert D.probe_accuracy(x[:100], y[:100], x[100:], y[100:]) > 0.95
    noise = rng.normal(size=(200, 8))
    assert D.probe_accuracy(noise[:100], y[:100], noise[100:], y[100:]) < 0.75
