"""Figures from small hand-made frames: content, errors and byte-reproducibility."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coralplan import tables
from coralplan.report import figures


def _texts(fig) -> str:
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [t.get_text() for t in ax.texts] + [ax.get_title()]
    return "\n".join(out)


def orbit_frames(span: float, n: int = 80) -> pd.DataFrame:
    az = np.linspace(170.0, 170.0 + span, n)
    az = (az + 180.0) % 360.0 - 180.0  # crosses the +-180 seam
    frames = pd.DataFrame(
        {
            "frame": np.arange(n, dtype=np.int32),
            "t": np.arange(n) * 0.2,
            "azimuth_deg": az,
            "valid": True,
            "post_transient": True,
        }
    )
    frames.loc[:4, "post_transient"] = False  # start-up transient: not scored
    return frames


EPISODE = {"episode_id": "T3-clear-ambient-orbit", "target": "T3", "platform": "sim"}


def test_orbit_sweep_annotates_span_against_criterion():
    frames = orbit_frames(140.0)
    fig = figures.orbit_sweep(frames, EPISODE, 150.0)
    text = _texts(fig)
    # the span is over evaluated frames only (the first five are transient)
    evaluated_span = 140.0 * (len(frames) - 1 - 5) / (len(frames) - 1)
    assert f"span {evaluated_span:.1f}°" in text
    assert f"{150 - evaluated_span:.1f}° short of 150°" in text
    assert "T3-clear-ambient-orbit" in text


def test_orbit_sweep_meets_criterion():
    fig = figures.orbit_sweep(orbit_frames(200.0), {**EPISODE, "executed_primitive": "orbit"})
    assert "meets 150°" in _texts(fig) and "executed:" not in _texts(fig)


def test_orbit_sweep_names_a_non_orbit_execution():
    fig = figures.orbit_sweep(orbit_frames(20.0), {**EPISODE, "executed_primitive": "survey"})
    assert "executed: survey" in _texts(fig)


def test_orbit_sweep_without_evaluated_frames_is_an_error():
    frames = orbit_frames(100.0).assign(valid=False)
    with pytest.raises(figures.FigureInputError, match="no evaluated frames"):
        figures.orbit_sweep(frames, EPISODE, 150.0)
    executed = {**EPISODE, "executable": True, "executed_primitive": "orbit"}
    with pytest.raises(figures.FigureInputError, match="no evaluated frames"):
        figures.orbit_sweep(frames, executed, 150.0)


def test_orbit_sweep_of_a_non_executable_plan_says_nothing_was_executed():
    # choose_orbit_episode's fallback when no episode executed an orbit: the frames of
    # a non-executable plan are never evaluated, and the figure says why.
    frames = orbit_frames(100.0).assign(post_transient=False)
    episode = {**EPISODE, "executable": False, "predicted_primitive": "top_view"}
    text = _texts(figures.orbit_sweep(frames, episode, 150.0))
    assert "plan not executable (predicted: top_view)" in text
    assert "T3-clear-ambient-orbit" in text and "span" not in text


def test_choose_orbit_episode_rule():
    scores = pd.DataFrame(
        {
            "episode_id": ["a", "b", "c", "d", "e"],
            "reference_primitive": ["orbit", "orbit", "orbit", "patch", "orbit"],
            "executed_primitive": ["orbit", "orbit", "orbit", "patch", "orbit"],
            "keeping_pass": [True, True, False, True, True],
            "coverage_measure": [120.0, 140.0, 149.0, 0.99, 170.0],
        }
    )
    # kept orbit with the sweep closest below 150: b (c is closer but lost the target)
    assert figures.choose_orbit_episode(scores, 150.0) == "b"
    all_pass = scores.assign(coverage_measure=[160.0, 155.0, 151.0, 0.9, 170.0])
    assert figures.choose_orbit_episode(all_pass, 150.0) == "b"
    no_orbit = scores.assign(executed_primitive="survey", reference_primitive=["patch", "orbit", "orbit", "survey", "patch"])  # fmt: skip
    assert figures.choose_orbit_episode(no_orbit, 150.0) == "b"  # first orbit-reference episode
    with pytest.raises(figures.FigureInputError, match="no episode executed orbit"):
        figures.choose_orbit_episode(scores[scores["executed_primitive"] == "patch"], 150.0)


def test_figures_are_byte_reproducible(tmp_path):
    paths = []
    for run in ("a", "b"):
        fig = figures.orbit_sweep(orbit_frames(132.0), EPISODE, 150.0)
        paths.append(
            figures.save_figure(fig, [tmp_path / f"{run}.png", tmp_path / f"{run}.pdf"], dpi=60)
        )
    for first, second in zip(*paths, strict=True):
        assert first.read_bytes() == second.read_bytes()
    assert paths[0][0].read_bytes()[:4] == b"\x89PNG"
    assert b"CreationDate" not in paths[0][1].read_bytes()
    with pytest.raises(ValueError, match="format"):
        figures.save_figure(figures.orbit_sweep(orbit_frames(132.0), EPISODE), [tmp_path / "x.svg"])


def kc_frame(counts: tuple[int, int, int, int]) -> pd.DataFrame:
    keep = [1] * counts[0] + [1] * counts[1] + [0] * counts[2] + [0] * counts[3]
    cover = [1] * counts[0] + [0] * counts[1] + [1] * counts[2] + [0] * counts[3]
    return pd.DataFrame(
        {"keeping_pass": np.array(keep, bool), "coverage_pass": np.array(cover, bool)}
    )


def test_kc_panel_counts_and_hardware_label():
    sim, hw = kc_frame((30, 5, 1, 0)), kc_frame((28, 6, 0, 2))
    assert figures.kc_counts(sim) == (30, 5, 1, 0)
    label = figures.hardware_label(["hardware_emulated"] * 3 + ["hardware"])
    assert label == "emulated hardware (pool twin)"
    fig = figures.kc_panel(sim, hw, label)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["simulation (n=36)", "emulated hardware (pool twin) (n=36)"]
    numbers = [t.get_text() for t in fig.axes[1].texts if t.get_text().isdigit()]
    assert numbers == ["28", "6", "0", "2"]


def test_hardware_label_rules():
    assert figures.hardware_label(["hardware", "hardware"]) == "physical ROV"
    assert figures.hardware_label(None, label="Emulated hardware (pool twin)").startswith(
        "Emulated"
    )
    with pytest.raises(figures.FigureInputError, match="data source unknown"):
        figures.hardware_label([])


def scores_frame() -> pd.DataFrame:
    rows = []
    for i, ref in enumerate(["orbit", "patch", "survey"] * 8):
        rows.append(
            {
                "episode_id": f"e{i:02d}",
                "reference_primitive": ref,
                "O": int(ref != "orbit" or i % 3 == 0),
                "target": f"T{i % 4 + 1}",
                "turbidity": ["clear", "low"][i % 2],
                "lighting": ["ambient", "lamps", "headlight"][i % 3],
            }
        )
    return pd.DataFrame(rows)


def test_completion_table_and_sensitivity_figure():
    main = scores_frame()
    strict = main.assign(O=np.where(main["reference_primitive"] == "patch", 0, main["O"]))
    table = figures.completion_table({"Main": main, "Strict": strict})
    got = table.set_index(["setting", "group"])["k"].to_dict()
    assert got[("Main", "patch")] == 8 and got[("Strict", "patch")] == 0
    assert got[("Main", "overall")] == int(main["O"].sum())
    assert list(table[table["setting"] == "Main"]["group"]) == [
        "orbit",
        "patch",
        "survey",
        "overall",
    ]
    thresholds = {"Main": {"patch_min_fraction": 0.8}, "Strict": {"patch_min_fraction": 0.95}}
    fig = figures.sensitivity({"Main": main, "Strict": strict}, thresholds)
    assert fig.axes[0].get_xticklabels()[1].get_text().startswith("Strict\nρ=0.95")


def test_completion_by_condition():
    fig = figures.completion_by_condition(scores_frame())
    assert [ax.get_title() for ax in fig.axes] == ["by target", "by turbidity", "by lighting"]
    with pytest.raises(figures.FigureInputError, match="lighting"):
        figures.completion_by_condition(scores_frame().drop(columns="lighting"))


def test_completion_by_condition_follows_the_config_order_not_the_alphabet():
    scores = scores_frame()
    scores["turbidity"] = ["clear", "low", "medium", "high"] * 6
    orders = {
        "target": ["T1", "T2", "T3", "T4"],
        "turbidity": ["clear", "low", "medium", "high"],
        "lighting": ["ambient", "headlight", "lamps"],
    }
    fig = figures.completion_by_condition(scores, orders)
    ticks = [[t.get_text() for t in ax.get_xticklabels()] for ax in fig.axes]
    assert ticks == [orders["target"], orders["turbidity"], orders["lighting"]]
    # a level the config does not name comes last; no order at all: sorted
    assert tables.ordered_levels(["b", "high", "clear", None], orders["turbidity"]) == [
        "clear",
        "high",
        "b",
    ]
    assert tables.ordered_levels(["low", "clear"]) == ["clear", "low"]


def test_confusion_counts_with_rejected_predictions():
    ref = pd.Series(["orbit", "orbit", "patch", "survey", "top_view"])
    pred = pd.Series(["orbit", None, "survey", "survey", "hover"])
    table = figures.confusion(ref, pred)
    assert list(table.columns) == ["orbit", "patch", "survey", "top_view", "none"]
    assert table.loc["orbit", "orbit"] == 1 and table.loc["orbit", "none"] == 1
    assert table.loc["patch", "survey"] == 1 and table.loc["top_view", "none"] == 1
    assert int(table.to_numpy().sum()) == 5
    fig = figures.confusion_matrices({"test": (ref, pred)}, "full-seed42")
    assert fig.axes[0].get_title() == "test (n=5, Prim 40.0%)"


# ----------------------------------------------------------------- trajectories


def test_trajectories_pick_the_weakest_execution_of_each_primitive():
    scores = pd.DataFrame(
        {
            "episode_id": ["a", "b", "c", "d", "e"],
            "executed_primitive": ["orbit", "orbit", "survey", None, "survey"],
            "coverage_measure": [160.0, 140.0, 4.1, np.nan, 4.1],
        }
    )
    assert figures.choose_trajectory_episodes(scores) == ["b", "c"]
    with pytest.raises(figures.FigureInputError):
        figures.choose_trajectory_episodes(scores.assign(executed_primitive=None))


def test_trajectories_render_walls_colonies_and_every_path(tmp_path):
    from coralplan import io
    from coralplan.sim.scene import colony_footprints
    from tests.sim.simcfg import config
    from tests.sim.synthlogs import synthetic_log

    sim = config()["sim"]
    with_nav = synthetic_log(tmp_path / "a.parquet", "A", "orbit", "orbit", nav=True)
    without = synthetic_log(tmp_path / "b.parquet", "B", "survey", "survey")
    episodes = [(io.read_parquet(p), io.read_parquet_metadata(p)["episode"])
                for p in (with_nav, without)]  # fmt: skip
    footprints = colony_footprints(sim)
    assert set(footprints) == set(sim["layout"]["targets"])
    for tid, poly in footprints.items():  # around the layout position, about the colony's size
        x, y, _ = sim["layout"]["targets"][tid]
        r = np.linalg.norm(poly - [x, y], axis=1)
        assert 0.1 < r.max() < 0.3
    fig = figures.trajectories(episodes, (10.0, 6.0), footprints)
    overview, nav_ax, plain_ax = fig.axes
    labels = [line.get_label() for line in nav_ax.get_lines()]
    assert {"commanded", "true camera", "true vehicle centre", "navigation estimate"} <= set(labels)
    assert "navigation estimate" not in [line.get_label() for line in plain_ax.get_lines()]
    assert "no navigation estimate logged" in _texts(fig)
    assert len(overview.patches) == 1 + len(footprints)  # pool outline + every colony
    np.testing.assert_allclose(nav_ax.get_lines()[3].get_xdata(), episodes[0][0]["nav_x"])
    a = tmp_path / "t1.png"
    b = tmp_path / "t2.png"
    figures.save_figure(fig, [a])
    figures.save_figure(figures.trajectories(episodes, (10.0, 6.0), footprints), [b])
    assert a.read_bytes() == b.read_bytes()
    with pytest.raises(figures.FigureInputError, match="cmd_x"):
        figures.trajectories([(episodes[0][0].drop(columns="cmd_x"), {})], (10, 6), {})


def test_trajectories_draw_the_executor_only_cohort_by_default():
    from coralplan.report import targets as rt
    from tests.sim.simcfg import config

    cfg = config()
    assert rt.trajectories_planner(cfg) == "reference"
    assert rt.trajectory_inputs(cfg)["episodes"][0].startswith("results/sim/reference/")
    cfg["report"]["trajectories"]["planner"] = "coralplan_seed42"
    assert rt.trajectories_planner(cfg) == "coralplan_seed42"
    cfg["report"]["trajectories"]["planner"] = None
    cfg["sim"]["planners"] = cfg["sim"]["planners"][:1]
    assert rt.trajectories_planner(cfg) == "coralplan_seed42"


# ----------------------------------------------------------------- failures


def failure_scores() -> pd.DataFrame:
    rows = [
        # id, executable, executed, K, keeping_pass, coverage_measure, coverage_pass
        ("k1", True, "orbit", 0.40, False, 170.0, True),
        ("k2", True, "patch", 0.70, False, 0.50, False),  # fails keeping and hold
        ("k3", True, "survey", 0.10, False, 4.1, True),
        ("s1", True, "orbit", 1.0, True, 120.0, False),
        ("h1", True, "patch", 1.0, True, 0.62, False),
        ("ok", True, "survey", 1.0, True, 4.1, True),
    ]
    cols = ["episode_id", "executable", "executed_primitive", "K", "keeping_pass",
            "coverage_measure", "coverage_pass"]  # fmt: skip
    return pd.DataFrame(rows, columns=cols).assign(O=lambda f: 0)


def test_failure_kinds_and_rule_based_choice():
    assert figures.failure_kinds(failure_scores().iloc[1]) == ["keeping", "hold"]
    assert figures.failure_kinds(failure_scores().iloc[5]) == []
    planner = failure_scores().iloc[:1].assign(episode_id="n1", executable=False)
    picks = figures.choose_failure_episodes({"ref": failure_scores(), "p": planner}, per_kind=2)
    # keeping: K 0.10 (worst), 0.40, 0.70 -> the worst and the nearest miss
    assert picks["keeping"] == [("ref", "k3"), ("ref", "k2")]
    assert picks["hold"] == [("ref", "k2"), ("ref", "h1")]
    assert picks["sweep"] == [("ref", "s1")]
    assert picks["span"] == []
    assert picks["non-executable"] == [("p", "n1")]


def failure_frames(n: int = 20, iou_low_at: int = 12) -> pd.DataFrame:
    from coralplan.scoring.masks import rle_encode

    h, w = 12, 16
    ref = np.zeros((h, w), bool)
    ref[3:9, 4:12] = True
    obs_rle, ref_rle = [], []
    for i in range(n):
        obs = np.roll(ref, 6 if i == iou_low_at else 0, axis=1)
        obs_rle.append(rle_encode(obs))
        ref_rle.append(rle_encode(ref))
    return pd.DataFrame(
        {
            "frame": np.arange(n, dtype=np.int32),
            "t": np.arange(n) * 0.2,
            "valid": True,
            "post_transient": np.arange(n) >= 2,
            "obs_rle": obs_rle,
            "ref_rle": ref_rle,
            "mask_h": np.int32(h),
            "mask_w": np.int32(w),
            "azimuth_deg": np.linspace(0.0, 120.0, n),
            "distance_m": 0.30 + 0.08 * np.sin(np.arange(n)),
            "survey_s_m": np.linspace(0.0, 3.0, n),
        }
    )


def test_failures_figure_masks_measures_and_empty_kinds(tmp_path):
    from coralplan.scoring.metrics import Criteria

    scores = failure_scores().set_index("episode_id")
    frames = failure_frames()
    chosen = {
        "keeping": [("ref", frames, {"episode_id": "k3"}, scores.loc["k3"].to_dict())],
        "hold": [("ref", frames, {"episode_id": "h1"}, scores.loc["h1"].to_dict())],
        "sweep": [("ref", frames, {"episode_id": "s1"}, scores.loc["s1"].to_dict())],
        "span": [],
        "non-executable": [
            (
                "p",
                frames.assign(post_transient=False),
                {"episode_id": "n1"},
                {**scores.loc["k1"].to_dict(), "executable": False},
            ),
        ],  # fmt: skip
    }
    fig = figures.failures(chosen, Criteria(), ["ref", "p"])
    text = _texts(fig)
    assert "span: no failed episode of this kind in ref, p" in text
    assert "keeping: K 0.10 < 0.8" in text
    assert "sweep: span 120.0° < 150°" in text
    assert "hold: hold 0.62 < 0.8 within 5 cm" in text
    assert "non-executable: not executable: O = 0 by rule" in text
    # keeping shows the lowest-IoU scored frame (the shifted mask, frame 12)
    assert "ref: k3\nframe 12, IoU 0.14" in text
    # the mask image: reference-only pixels sand, both white, observed-only teal
    img = figures.mask_overlay(frames.iloc[12])
    assert tuple(img[5, 5]) == tuple(figures.REF_RGB)
    assert tuple(img[5, 11]) == tuple(figures.BOTH_RGB)
    assert tuple(img[5, 15]) == tuple(figures.OBS_RGB)
    out = figures.save_figure(fig, [tmp_path / "a.png"], dpi=60)
    fig2 = figures.failures(chosen, Criteria(), ["ref", "p"])
    out2 = figures.save_figure(fig2, [tmp_path / "b.png"], dpi=60)
    assert out[0].read_bytes() == out2[0].read_bytes()
