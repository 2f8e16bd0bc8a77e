"""The log reader on hand-made folders: what it drops, counts and rejects."""

from __future__ import annotations

import json

import numpy as np
import pytest

from coralplan.hardware import logformat as lf

from .conftest import make_log


def test_reads_a_clean_log(log_root):
    log = lf.read_log(make_log(log_root))
    assert log.labelled and log.episode_id == "hw-P001"
    assert log.mocap_rate_hz == 100.0
    assert len(log.frames) == 30 and set(log.masks) == set(range(30))
    assert log.vehicle.n_occluded == 0 and log.target.n_occluded == 0
    assert log.calibration.camera_matrix[0, 0] == 100.0
    assert log.geometry.triangles.shape == (2, 3)


def test_occluded_mocap_cells_are_dropped_and_counted(log_root):
    log = lf.read_log(make_log(log_root, occlude_target=(1.0, 1.2)))
    t_m = np.arange(0.0, 5.0 + 2.9 + 0.35 + 1.0, 0.01)  # the fixture's mocap times
    expected = int(((t_m >= 1.0 + 0.35) & (t_m <= 1.2 + 0.35)).sum())  # about 0.2 s at 100 Hz
    assert log.target.n_occluded == expected and 19 <= expected <= 21
    assert log.vehicle.n_occluded == 0
    assert np.isfinite(log.target.pos).all()


def test_duplicate_mocap_time_keeps_the_first_sample(log_root):
    log = lf.read_log(make_log(log_root, mocap_duplicate=True))
    assert log.vehicle.n_duplicate == 1 and log.target.n_duplicate == 1
    assert np.all(np.diff(log.vehicle.t) > 0)


def test_missing_mask_is_absent_not_an_error(log_root):
    log = lf.read_log(make_log(log_root, missing_masks=(4,)))
    assert 4 not in log.masks and 5 in log.masks


def test_unlabelled_recording(log_root):
    log = lf.read_log(make_log(log_root, "rec-U1", labelled=False))
    assert not log.labelled
    assert log.manifest["requested_primitive"] is None


def test_errors_name_folder_file_and_row(log_root):
    folder = make_log(log_root)
    path = folder / "camera_frames.csv"
    lines = path.read_text().splitlines()
    lines[3] = lines[3].replace(",ok", ",blurry")
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(lf.HardwareLogError, match=r"hw-P001/camera_frames.csv: row 4: status"):
        lf.read_log(folder)


def test_duplicate_frame_index_is_an_error(log_root):
    folder = make_log(log_root)
    path = folder / "camera_frames.csv"
    lines = path.read_text().splitlines()
    lines[5] = "3," + lines[5].split(",", 1)[1]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(lf.HardwareLogError, match=r"row 6: duplicate frame 3"):
        lf.read_log(folder)


def test_missing_file_and_bad_mask_size(log_root):
    folder = make_log(log_root)
    lf.write_mask_png(folder, 2, np.zeros((10, 10), bool))
    with pytest.raises(lf.HardwareLogError, match=r"masks/000002.png: mask is \(10, 10\)"):
        lf.read_log(folder)
    (folder / "calibration.json").unlink()
    with pytest.raises(lf.HardwareLogError, match=r"calibration.json: file is missing"):
        lf.read_log(folder)


def test_manifest_must_match_folder_and_mocap_must_be_quaternions(log_root):
    folder = make_log(log_root)
    text = (folder / "mocap.csv").read_text().replace("Quaternion", "XYZ", 1)
    (folder / "mocap.csv").write_text(text)
    with pytest.raises(lf.HardwareLogError, match=r"mocap.csv: row 1: 'Rotation Type'"):
        lf.read_log(folder)
    other = log_root / "renamed"
    folder.rename(other)
    with pytest.raises(lf.HardwareLogError, match=r"renamed/manifest.csv: row 2: episode_id"):
        lf.read_log(other)


def test_no_clock_information_is_an_error(log_root):
    folder = make_log(log_root)
    (folder / "sync.csv").unlink()
    with pytest.raises(lf.HardwareLogError, match=r"clock_offset_s is null and there is no sync"):
        lf.read_log(folder)
    ep = json.loads((folder / "episode.json").read_text())
    ep["clock_offset_s"] = 0.35
    (folder / "episode.json").write_text(json.dumps(ep))
    assert lf.read_log(folder).sync_events is None
