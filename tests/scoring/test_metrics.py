import json

import numpy as np
import pandas as pd
import pytest

from coralplan.scoring import geometry, masks, metrics
from coralplan.workflow import load_config

MAIN = metrics.Criteria()


def test_rle_round_trip_and_missing():
    rng = np.random.default_rng(0)
    for shape in ((1, 1), (4, 7), (30, 40)):
        mask = rng.random(shape) > 0.6
        assert np.array_equal(masks.rle_decode(masks.rle_encode(mask), shape), mask)
    assert masks.rle_encode(np.ones((2, 2), bool)) == [0, 4]
    assert masks.rle_decode(None, (2, 2)) is None
    with pytest.raises(ValueError, match="covers 3 pixels"):
        masks.rle_decode([1, 2], (2, 2))


def test_iou_empty_and_missing_masks_give_zero():
    empty = np.zeros((4, 4), bool)
    full = np.ones((4, 4), bool)
    assert masks.iou(empty, empty) == 0.0
    assert masks.iou(full, empty) == 0.0
    assert masks.iou(None, full) == 0.0
    assert masks.iou(full, full) == 1.0
    half = full.copy()
    half[:, :2] = False
    assert masks.iou(half, full) == 0.5


def test_reference_mask_is_clipped_to_the_image():
    ref = np.ones((6, 8), bool)  # projected beyond a 4x4 image
    clipped = masks.clip_to_image(ref, (4, 4))
    assert clipped.shape == (4, 4) and clipped.all()
    assert masks.clip_to_image(np.ones((2, 2), bool), (3, 3)).sum() == 4


def _frames(n, iou_ok, *, distance=1.0, azimuth=None, survey=None, valid=None, transient=0):
    shape = (4, 4)
    full = masks.rle_encode(np.ones(shape, bool))
    empty = masks.rle_encode(np.zeros(shape, bool))
    return pd.DataFrame(
        {
            "frame": np.arange(n),
            "valid": valid if valid is not None else [True] * n,
            "post_transient": [i >= transient for i in range(n)],
            "distance_m": np.broadcast_to(distance, n).astype(float),
            "azimuth_deg": azimuth if azimuth is not None else np.zeros(n),
            "survey_s_m": survey if survey is not None else np.full(n, np.nan),
            "mask_h": 4,
            "mask_w": 4,
            "obs_rle": [full if ok else empty for ok in iou_ok],
            "ref_rle": [full] * n,
        }
    )


def _episode(executed, reference="orbit", predicted=None, executable=True, accepted=True):
    return {
        "episode_id": "e",
        "reference_primitive": reference,
        "predicted_primitive": predicted if predicted is not None else executed,
        "executed_primitive": executed,
        "executable": executable,
        "accepted": accepted,
    }


def test_target_keeping_counts_only_post_transient_valid_frames():
    ok = [False, False] + [True] * 8 + [False] * 2  # two transient failures, two late failures
    valid = [True] * 10 + [False, False]  # late failures are corrupted frames
    frames = _frames(12, ok, valid=valid, transient=2)
    scored = metrics.evaluated_frames(frames)
    assert len(scored) == 8
    assert metrics.target_keeping(metrics.frame_ious(scored)) == 1.0
    assert metrics.target_keeping([]) == 0.0
    # K >= 0.8 is inclusive
    assert metrics.target_keeping([1, 1, 1, 1, 0]) == pytest.approx(0.8)


def test_orbit_span_unwraps_across_180():
    sweep = np.array([170.0, 179.0, -179.0, -170.0, -100.0])
    assert metrics.orbit_span_deg(sweep) == pytest.approx(90.0)
    assert metrics.orbit_span_deg(np.linspace(0, 149.9, 50)) < 150
    az = np.linspace(-75, 75, 60)
    frames = _frames(60, [True] * 60, azimuth=az)
    assert metrics.score_episode(frames, _episode("orbit"), MAIN)["coverage_pass"]


def test_patch_tolerance_and_fraction_boundaries():
    d = np.array([0.30, 0.34, 0.26, 0.40, 0.30])
    assert metrics.patch_hold_fraction(d, 0.30, 0.05) == pytest.approx(0.8)
    frames = _frames(5, [True] * 5, distance=d)
    result = metrics.score_episode(frames, _episode("patch", "patch"), MAIN)
    assert result["coverage_pass"] and result["coverage_measure"] == pytest.approx(0.8)
    strict = metrics.Criteria(patch_min_fraction=0.95, patch_tolerance_m=0.02)
    assert not metrics.score_episode(frames, _episode("patch", "patch"), strict)["coverage_pass"]


def test_survey_span_is_strictly_greater():
    exact = _frames(3, [True] * 3, survey=np.array([0.0, 1.0, 3.5]))
    assert not metrics.score_episode(exact, _episode("survey", "survey"), MAIN)["coverage_pass"]
    above = _frames(3, [True] * 3, survey=np.array([0.0, 1.0, 3.5001]))
    assert metrics.score_episode(above, _episode("survey", "survey"), MAIN)["coverage_pass"]
    # span, not travelled distance: oscillation adds nothing
    osc = np.tile([0.0, 2.0], 10)
    assert metrics.survey_span_m(osc) == 2.0


def test_outcomes_s_o_j_and_non_executable():
    frames = _frames(10, [True] * 10, distance=0.3)
    mismatched = metrics.score_episode(frames, _episode("patch", reference="orbit"), MAIN)
    assert (mismatched["S"], mismatched["O"], mismatched["J"]) == (0, 1, 0)
    matched = metrics.score_episode(frames, _episode("patch", reference="patch"), MAIN)
    assert (matched["S"], matched["O"], matched["J"]) == (1, 1, 1)
    lost = _frames(10, [True] * 7 + [False] * 3, distance=0.3)
    kept_fail = metrics.score_episode(lost, _episode("patch", reference="patch"), MAIN)
    assert kept_fail["coverage_pass"] and not kept_fail["keeping_pass"] and kept_fail["O"] == 0
    none = metrics.score_episode(
        frames, _episode(None, reference="patch", predicted="top_view", executable=False), MAIN
    )
    assert (none["S"], none["O"], none["J"]) == (0, 0, 0)
    assert none["executed_primitive"] is None


def test_a_rejected_parse_has_no_prediction():
    """S needs the primitive of an accepted plan: two recovered slots are no plan, even
    when one of them names the reference primitive."""
    frames = _frames(10, [True] * 10, distance=0.3)
    rejected = _episode(None, reference="patch", predicted="patch", executable=False)
    rejected["accepted"] = False
    out = metrics.score_episode(frames, rejected, MAIN)
    assert out["predicted_primitive"] is None and (out["S"], out["O"], out["J"]) == (0, 0, 0)
    # Logs without `accepted` (hardware merge) are judged from the logged plan slots.
    two = {"primitive": "patch", "view": "close_up", "priority": None, "task_type": None}
    assert metrics.selected_primitive({"predicted_primitive": "patch", "plan": two}) is None
    three = {**two, "priority": "high"}
    assert metrics.selected_primitive({"predicted_primitive": "patch", "plan": three}) == "patch"


def test_four_way_counts_and_rates():
    s = [1, 1, 0, 0, 1]
    o = [1, 0, 1, 0, 1]
    assert metrics.four_way_counts(s, o) == (2, 1, 1, 1)
    rates = metrics.rates_from_four_way((20, 14, 5, 9))
    assert round(100 * rates["O"], 1) == 52.1
    assert round(100 * rates["O_given_S"], 1) == 58.8


def test_wilson_known_answers():
    lo, hi = metrics.wilson_interval(28, 36)
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (61.9, 88.3)
    lo, hi = metrics.wilson_interval(23, 36)
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (47.6, 77.5)


def test_criteria_from_config_and_unknown_setting():
    cfg = {
        "iou_threshold": 0.5,
        "keeping_threshold": 0.8,
        "orbit_min_span_deg": 150.0,
        "patch_standoff_m": 0.3,
        "main_setting": "Main",
        "settings": {
            "Main": {"patch_min_fraction": 0.8, "patch_tolerance_m": 0.05, "survey_min_span_m": 3.5}
        },
    }
    assert metrics.Criteria.from_config(cfg) == MAIN
    with pytest.raises(KeyError, match="Strict"):
        metrics.Criteria.from_config(cfg, "Strict")


def test_settings_order_is_by_tightness_not_by_name():
    config = load_config()  # the default config's four settings
    settings = json.loads(json.dumps(config["scoring"]["settings"], sort_keys=True))
    assert list(settings) == ["Main", "Medium", "Mild", "Strict"]
    assert metrics.settings_by_tightness(settings) == ["Main", "Mild", "Medium", "Strict"]


def test_geometry_distance_azimuth_and_axis():
    identity = np.tile([1.0, 0, 0, 0], (3, 1))
    tgt = np.zeros((3, 3))
    cam = np.array([[1.0, 0, 0], [0, 2.0, 0], [-1.0, 0, 0.5]])
    assert np.allclose(geometry.camera_target_distance(cam, tgt), [1, 2, np.hypot(1, 0.5)])
    assert np.allclose(geometry.target_azimuth_deg(cam, tgt, identity), [0, 90, 180])
    yaw90 = np.tile([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], (3, 1))
    assert np.allclose(geometry.target_azimuth_deg(cam, tgt, yaw90), [-90, 0, 90])
    assert np.allclose(geometry.survey_axis_position(cam, tgt, identity, [2, 0, 0]), [1, 0, -1])
    assert np.isnan(geometry.survey_axis_position(cam, tgt, identity, None)).all()


# ---------------------------------------------------------------- boundaries
# Every comparison of the paper's definitions, at its threshold and one step either
# side. Inputs are built so that the computed quantity equals the threshold exactly
# in floating point (derivations in the comments), so `>=` and `>` give different
# verdicts exactly where the paper says.


def _mask_frames(n_on: list[int]) -> pd.DataFrame:
    """One 4x4 frame per entry: the reference mask is the full image (16 px) and the
    observed mask its first `n` pixels, so IoU = n / 16 exactly (n <= 16)."""
    full = np.ones((4, 4), bool)
    rles = []
    for n in n_on:
        obs = np.zeros(16, bool)
        obs[:n] = True
        rles.append(masks.rle_encode(obs.reshape(4, 4)))
    frames = _frames(len(n_on), [True] * len(n_on))
    frames["obs_rle"] = rles
    frames["ref_rle"] = [masks.rle_encode(full)] * len(n_on)
    return frames


@pytest.mark.parametrize(("n_on", "kept"), [(7, False), (8, True), (9, True)])
def test_iou_threshold_is_inclusive(n_on, kept):
    # IoU = 7/16 = 0.4375 < 0.5, 8/16 = 0.5 exactly (both integers, one division),
    # 9/16 = 0.5625 > 0.5. A frame counts towards K iff IoU >= 0.5.
    frames = _mask_frames([n_on] * 5)
    assert metrics.frame_ious(frames)[0] == n_on / 16
    out = metrics.score_episode(frames, _episode("orbit"), MAIN)
    assert out["K"] == (1.0 if kept else 0.0)
    assert metrics.target_keeping([n_on / 16], 0.5) == (1.0 if kept else 0.0)


def _keeping_frames(n_kept: int, n: int = 20) -> pd.DataFrame:
    return _frames(n, [True] * n_kept + [False] * (n - n_kept), distance=0.30)


@pytest.mark.parametrize(("n_kept", "passes"), [(15, False), (16, True), (17, True)])
def test_keeping_threshold_is_inclusive(n_kept, passes):
    # K = n_kept / 20 from np.mean of 20 booleans: the sum is an exact integer and one
    # division rounds it to the double nearest 15/20 = 0.75, 16/20 = 0.8 (the same
    # double as the literal 0.8 the threshold is) and 17/20 = 0.85. Pass iff K >= 0.8.
    frames = _keeping_frames(n_kept)
    out = metrics.score_episode(frames, _episode("patch", "patch"), MAIN)
    assert out["K"] == n_kept / 20 and out["keeping_pass"] is passes
    assert out["coverage_pass"] and out["O"] == int(passes)  # d = d*: coverage holds


@pytest.mark.parametrize(("n_kept", "passes"), [(15, False), (16, True), (17, True)])
def test_cached_rescoring_keeping_threshold_is_inclusive(n_kept, passes):
    """rescore.score_cached applies K >= 0.8 itself: the same boundary."""
    from coralplan.scoring import rescore

    frames = _keeping_frames(n_kept)
    scored = metrics.evaluated_frames(frames)
    ep = rescore.EpisodeCache(_episode("patch", "patch"), scored, metrics.frame_ious(scored), 20)
    out = rescore.score_cached(ep, MAIN)
    assert out["K"] == n_kept / 20 and out["keeping_pass"] is passes and out["O"] == int(passes)


# Patch tolerance in binary fractions: d* = 0.25 and eps = 0.125, so |d - d*| is exact;
# the paper's 0.30/0.05 are not representable (abs(0.35 - 0.30) == 0.04999999999999999).
BINARY_PATCH = metrics.Criteria(patch_standoff_m=0.25, patch_tolerance_m=0.125)
STEP = 2.0**-10  # exactly representable, and d +- STEP stays exact


@pytest.mark.parametrize(
    ("d", "held"),
    [
        (0.375 - STEP, True),  # |d - d*| = 0.125 - 2^-10 < eps
        (0.375, True),  # |0.375 - 0.25| = 0.125 = eps exactly
        (0.375 + STEP, False),  # 0.125 + 2^-10 > eps
        (0.125, True),  # below the standoff: |0.125 - 0.25| = 0.125 = eps
        (0.125 - STEP, False),
    ],
)
def test_patch_tolerance_is_inclusive(d, held):
    assert metrics.patch_hold_fraction([d], 0.25, 0.125) == (1.0 if held else 0.0)
    frames = _frames(5, [True] * 5, distance=d)
    out = metrics.score_episode(frames, _episode("patch", "patch"), BINARY_PATCH)
    assert out["coverage_measure"] == (1.0 if held else 0.0) and out["coverage_pass"] is held


@pytest.mark.parametrize(("n_held", "passes"), [(15, False), (16, True), (17, True)])
def test_patch_hold_fraction_threshold_is_inclusive(n_held, passes):
    # hold = n_held / 20 (np.mean of 20 booleans, as for K): 0.75, 0.8 (= rho_p's
    # double), 0.85. The criterion is hold >= rho_p = 0.8. Held frames sit at d* = 0.25,
    # the others at 0.5 (|0.5 - 0.25| = 0.25 > eps).
    d = np.r_[np.full(n_held, 0.25), np.full(20 - n_held, 0.5)]
    passed, hold = metrics.coverage("patch", pd.DataFrame({"distance_m": d}), BINARY_PATCH)
    assert hold == n_held / 20 and passed is passes


@pytest.mark.parametrize(
    ("azimuth", "passes"),
    [
        ([0.0, 149.75], False),
        ([0.0, 150.0], True),  # degrees(radians(150)) round-trips to exactly 150.0
        ([0.0, 150.25], True),
        ([170.0, -40.0], True),  # across the seam: unwrapped 170 -> 320, exactly 150.0
        ([170.0, -40.25], False),  # unwrapped 170 -> 319.75: 149.75
    ],
)
def test_orbit_span_threshold_is_inclusive(azimuth, passes):
    passed, span = metrics.coverage("orbit", pd.DataFrame({"azimuth_deg": azimuth}), MAIN)
    assert passed is passes
    if azimuth[1] == 150.0 or azimuth[1] == -40.0:
        assert span == 150.0


@pytest.mark.parametrize(
    ("end", "passes"),
    [
        (3.5 - 2.0**-20, False),
        (3.5, False),  # span = 3.5 - 0 = L_s exactly: strict > fails
        (3.5 + 2.0**-20, True),
    ],
)
def test_survey_span_threshold_is_strict(end, passes):
    s = np.array([0.0, 1.0, end])
    passed, span = metrics.coverage("survey", pd.DataFrame({"survey_s_m": s}), MAIN)
    assert span == end and passed is passes
    frames = _frames(3, [True] * 3, survey=s)
    assert metrics.score_episode(frames, _episode("survey", "survey"), MAIN)["O"] == int(passes)


@pytest.mark.parametrize(("n_slots", "selected"), [(2, False), (3, True), (4, True)])
def test_selected_primitive_needs_three_logged_slots(n_slots, selected):
    """Logs without `accepted` are judged by the parser's rule: >= 3 recovered slots."""
    values = ("patch", "close_up", "high", "condition_assessment")
    plan = {s: v if i < n_slots else None for i, (s, v) in enumerate(zip(
        ("primitive", "view", "priority", "task_type"), values, strict=True))}  # fmt: skip
    got = metrics.selected_primitive({"predicted_primitive": "patch", "plan": plan})
    assert got == ("patch" if selected else None)


# ---------------------------------------------------------------- edge cases (mutation testing)


def test_criteria_from_config_reads_every_key():
    cfg = {
        "iou_threshold": 0.6,
        "keeping_threshold": 0.7,
        "orbit_min_span_deg": 120.0,
        "patch_standoff_m": 0.4,
        "main_setting": "Mild",
        "settings": {
            "Main": {
                "patch_min_fraction": 0.8,
                "patch_tolerance_m": 0.05,
                "survey_min_span_m": 3.5,
            },
            "Mild": {
                "patch_min_fraction": 0.85,
                "patch_tolerance_m": 0.04,
                "survey_min_span_m": 3.6,
            },
        },
    }
    assert metrics.Criteria.from_config(cfg) == metrics.Criteria(
        "Mild", 0.6, 0.7, 120.0, 0.4, 0.04, 0.85, 3.6
    )
    with pytest.raises(KeyError, match=r"'Nope' is not in config scoring.settings \(Main, Mild\)"):
        metrics.Criteria.from_config(cfg, "Nope")


def test_measures_of_no_frames_and_of_missing_values():
    assert metrics.orbit_span_deg([]) == 0.0 and metrics.survey_span_m([np.nan]) == 0.0
    assert metrics.patch_hold_fraction([], 0.3, 0.05) == 0.0
    # Missing values (None from an object column) are not a number: never held or kept.
    assert metrics.target_keeping([0.5, None]) == 0.5
    assert metrics.patch_hold_fraction([0.25, None], 0.25, 0.125) == 0.5
    assert metrics.orbit_span_deg([None, 0.0, 150.0]) == 150.0
    assert metrics.survey_span_m([0.0, None, 2.0]) == 2.0
    frames = _frames(3, [True] * 3)
    assert metrics.coverage("top_view", frames, MAIN)[0] is False
    assert metrics.coverage(None, frames, MAIN)[0] is False
    assert np.isnan(metrics.coverage(None, frames, MAIN)[1])


def test_score_episode_row():
    frames = _frames(10, [True] * 8 + [False] * 2, distance=0.3, valid=[True] * 9 + [False])
    out = metrics.score_episode(frames, _episode("patch", "patch"), MAIN)
    assert out == {
        "episode_id": "e", "setting": "Main", "reference_primitive": "patch",
        "predicted_primitive": "patch", "executed_primitive": "patch", "executable": True,
        "K": 8 / 9, "keeping_pass": True, "coverage_measure": 1.0, "coverage_pass": True,
        "S": 1, "O": 1, "J": 1, "n_frames": 10, "n_scored": 9,
    }  # fmt: skip
    # A non-executable episode has no executed primitive, whatever its log names.
    stray = metrics.score_episode(frames, _episode("patch", "patch", executable=False), MAIN)
    assert stray["executed_primitive"] is None and np.isnan(stray["coverage_measure"])
    assert (stray["executable"], stray["O"]) == (False, 0)
    # No evaluated frame: K = 0.
    none = _frames(4, [True] * 4, valid=[False] * 4)
    assert metrics.score_episode(none, _episode("patch", "patch"), MAIN)["K"] == 0.0
    # The setting's IoU threshold is used: IoU 1/2 frames fail a 0.75 threshold.
    strict_iou = metrics.Criteria(iou_threshold=0.75)
    assert metrics.score_episode(_mask_frames([8] * 5), _episode("orbit"), strict_iou)["K"] == 0.0


def test_rates_of_empty_groups_are_undefined():
    assert all(
        np.isnan(v) for k, v in metrics.rates_from_four_way((0, 0, 0, 0)).items() if k != "n"
    )
    rates = metrics.rates_from_four_way((0, 0, 3, 2))
    assert np.isnan(rates["O_given_S"]) and rates["O"] == 0.6 and rates["S"] == rates["J"] == 0.0
    empty = pd.DataFrame({"S": [], "O": [], "J": [], "K": []})
    assert np.isnan(metrics.summarise_outcomes(empty)["mean_K"])
    one = pd.DataFrame({"S": [1, 0], "O": [1, 1], "J": [1, 0], "K": [0.5, 1.0]})
    out = metrics.summarise_outcomes(one)
    assert out["mean_K"] == 0.75 and out["four_way"] == (1, 0, 1, 0)
    assert (out["n"], out["n_O"], out["n_S"], out["n_J"]) == (2, 2, 1, 1)


@pytest.mark.parametrize("confidence", [0.90, 0.95, 0.99])
def test_wilson_interval_against_its_formula(confidence):
    # The Wilson score interval written out: (k + z^2/2) / (n + z^2)
    # +- z / (n + z^2) * sqrt(k (n - k) / n + z^2 / 4), z the two-sided normal quantile.
    from statistics import NormalDist

    k, n = 23, 36
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    centre = (k + z * z / 2) / (n + z * z)
    half = z / (n + z * z) * np.sqrt(k * (n - k) / n + z * z / 4)
    lo, hi = metrics.wilson_interval(k, n, confidence)
    assert lo == pytest.approx(centre - half, abs=1e-9) and hi == pytest.approx(
        centre + half, abs=1e-9
    )


def test_verdict_agreement_needs_equal_lengths():
    assert metrics.verdict_agreement([1, 0, 1], [1, 1, 1]) == (2, 3)
    with pytest.raises(ValueError, match="verdict lists differ in length: 3 vs 2"):
        metrics.verdict_agreement([1, 0, 1], [1, 0])


def test_wilson_interval_is_scipys_bit_for_bit():
    """metrics.wilson_interval repeats binomtest's Wilson arithmetic without scipy.stats."""
    from scipy.stats import binomtest

    for n in (1, 2, 7, 36, 144, 1000):
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
            for confidence in (0.5, 0.9, 0.95, 0.99):
                ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
                assert metrics.wilson_interval(k, n, confidence) == (float(ci.low), float(ci.high))
    with pytest.raises(ValueError):
        metrics.wilson_interval(3, 2)
