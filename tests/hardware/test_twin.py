"""The emulated pool twin writes the documented format, and the merge reads it back."""

from __future__ import annotations

import os

import numpy as np
import pytest

from coralplan.hardware import logformat, paired, twin
from coralplan.hardware.merge import MergeSettings, merge_log
from coralplan.sim.navigation import dropouts

from .twincfg import small_twin_config

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="module")
def config():
    return small_twin_config(1)


def _plans(config, tmp_path):
    """Initial frames and one batched (keyword) planner run, as the workflow does."""
    frames = twin.write_frames(config, tmp_path / "frames")
    plans = twin.plan_all(
        config, tmp_path / "frames", tmp_path / "plans.parquet", tmp_path, tmp_path
    )
    assert list(plans["episode_id"]) == list(frames["episode_id"])
    return tmp_path / "plans.parquet"


def test_twin_log_is_readable_and_merges(config, tmp_path):
    folder = tmp_path / "hw-P001"
    plans = _plans(config, tmp_path)
    assert sorted(episode_ids(tmp_path / "frames")) == ["hw-P001", "simhw-P001"]
    twin.emulate_pair(config, "P001", folder, plans)
    log = logformat.read_log(folder)
    assert log.episode["platform"] == "hardware_emulated"
    assert log.manifest["requested_primitive"] == "patch" and log.labelled
    assert log.mocap_rate_hz == pytest.approx(100.0)
    assert abs(log.calibration.dist_coeffs[0]) > 0  # lens distortion is emulated
    table, meta, report = merge_log(
        log, MergeSettings(transient_s=MergeSettings.from_config(config).transient_s)
    )
    # The clock offset is recovered from the strobes within the sync tolerance.
    true_offset = log.episode["twin_perturbation"]["clock_offset_s"]
    assert report["clock"]["offset_s"] == pytest.approx(true_offset, abs=0.002)
    assert meta["platform"] == "hardware_emulated" and meta["executed_primitive"] == "patch"
    assert report["n_valid"] >= 0.8 * report["n_frames"]
    scored = table[table["valid"] & table["post_transient"]]
    from coralplan.scoring.metrics import frame_ious

    assert np.median(frame_ious(scored)) > 0.6  # projected geometry lands on the target
    assert paired.hardware_label([meta["platform"]]) == "Emulated hardware (pool twin)"
    # The twin flies the simulator's mission runner; its outcome reaches the merged log,
    # and the navigation columns are filled from the synced mocap pose.
    assert meta["termination"] in ("completed", "timeout") and meta["segments"]
    saturation = meta["thruster_saturation"]
    assert saturation == log.episode["thruster_saturation"]  # the twin's count, unchanged
    # A saturated control tick has at least one saturated thruster, and a thruster
    # saturates at most once per tick; the fraction is of the mission's ticks.
    per, ticks = saturation["per_thruster"], saturation["ticks"]
    assert max(per) <= ticks <= sum(per)
    assert 0.0 <= saturation["fraction"] <= 1.0 and (ticks == 0) == (saturation["fraction"] == 0)
    ok = table["valid"]
    assert np.isfinite(table.loc[ok, ["nav_x", "nav_y", "nav_z", "nav_yaw_deg"]]).all().all()


def episode_ids(frames_dir):
    return sorted(p.stem for p in frames_dir.glob("*.png"))


def test_perturbations_are_seeded_and_independent(config):
    twin_config = config["hardware"]["twin"]
    a, b = twin.draw_perturbation(twin_config, 1), twin.draw_perturbation(twin_config, 2)
    assert a == twin.draw_perturbation(twin_config, 1)
    assert a["mass_factor"] != b["mass_factor"]
    assert twin_config["latency_s"][0] <= a["latency_s"] <= twin_config["latency_s"][1]


def test_thrusters_act_whole_control_ticks_late_with_their_gain_errors(config):
    sim = config["sim"]
    control_dt = 4 * sim["timestep_s"]  # 50 Hz control on 200 Hz physics
    assert 1.0 / (sim["control_hz"] * sim["timestep_s"]) == pytest.approx(4)
    gains = [1.0 + 0.01 * i for i in range(8)]
    perturbation = {"latency_s": 2.2 * control_dt, "thruster_gain": gains}
    actuate = twin.delayed_thrusters(sim, perturbation)
    commands = [np.full(8, float(i + 1)) for i in range(4)]
    applied = [actuate(command) for command in commands]
    np.testing.assert_array_equal(applied[0][0], np.zeros(8))
    np.testing.assert_array_equal(applied[1][0], np.zeros(8))
    np.testing.assert_array_equal(applied[2][0], commands[0])
    np.testing.assert_array_equal(applied[3][0], commands[1])
    np.testing.assert_array_equal(applied[3][1], gains)


def test_counterpart_of_a_real_recording_starts_from_its_measured_layout(config, tmp_path):
    from coralplan.hardware.merge import start_camera_in_target_frame
    from coralplan.io import read_parquet, read_parquet_metadata

    from .conftest import make_log

    folder = make_log(tmp_path / "logs", "hw-P001")
    log = logformat.read_log(folder)
    rel = start_camera_in_target_frame(log, MergeSettings())
    np.testing.assert_allclose(rel, [-1.0, 0.0, 0.0], atol=1e-9)  # 1 m in front of the target
    real = {**config, "hardware": {**config["hardware"], "logs_dir": str(tmp_path / "logs")}}
    out = tmp_path / "simhw-P001.parquet"
    plans = _plans(real, tmp_path)  # real logs: only the simulated side is planned
    assert episode_ids(tmp_path / "frames") == ["simhw-P001"]
    twin.simulate_counterpart(real, "P001", out, plans)
    meta = read_parquet_metadata(out)["episode"]
    assert meta["platform"] == "sim" and meta["layout_id"] == "L-T1-r1"
    assert meta["task_text"] == log.manifest["task_text"]
    first = read_parquet(out).iloc[0]
    assert first["distance_m"] == pytest.approx(1.0, abs=0.05)


def test_mask_noise_flips_edge_pixels_only_and_dropouts_are_bursts():
    rng = np.random.default_rng(0)
    mask = np.zeros((20, 20), bool)
    mask[5:15, 5:15] = True
    noisy = twin._noisy_mask(mask, rng, 1.0)
    changed = noisy ^ mask
    assert changed.any()
    assert not changed[8:12, 8:12].any() and not changed[0:3, 0:3].any()  # interior, far outside
    assert (twin._noisy_mask(mask, rng, 0.0) == mask).all()
    occ = dropouts(1000, 100.0, 2.0, (0.1, 0.1), np.random.default_rng(1))
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], occ.astype(int), [0]]))))[::2]
    assert occ.any() and (runs >= 10).all()  # every burst lasts about 0.1 s


def test_twin_writes_the_same_recording_as_a_bag(config, tmp_path):
    """Round trip: one recording written both ways merges to byte-identical episode logs."""
    from coralplan.hardware import bag
    from coralplan.hardware.merge import merge_folder

    plans = _plans(config, tmp_path)
    as_bag = {**config, "hardware": {**config["hardware"]}}
    as_bag["hardware"]["twin"] = {**config["hardware"]["twin"], "format": "bag"}
    twin.emulate_pair(config, "P001", tmp_path / "folder" / "hw-P001", plans)
    twin.emulate_pair(as_bag, "P001", tmp_path / "bag" / "hw-P001", plans)
    assert bag.is_bag(tmp_path / "bag" / "hw-P001")
    assert (tmp_path / "bag" / "hw-P001" / "hw-P001.mcap").is_file()
    reports = {}
    for kind in ("folder", "bag"):
        settings = MergeSettings.from_config(as_bag if kind == "bag" else config)
        reports[kind] = merge_folder(
            tmp_path / kind / "hw-P001",
            tmp_path / f"{kind}.parquet",
            tmp_path / f"{kind}.json",
            settings,
        )
    assert (tmp_path / "folder.parquet").read_bytes() == (tmp_path / "bag.parquet").read_bytes()
    same = {k: v for k, v in reports["folder"].items() if k != "folder"}
    assert same == {k: v for k, v in reports["bag"].items() if k != "folder"}
    assert reports["bag"]["n_valid"] >= 0.8 * reports["bag"]["n_frames"]
