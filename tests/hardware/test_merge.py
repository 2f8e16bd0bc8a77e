"""The merge: time sync, exclusions and their reasons, projected reference masks."""

from __future__ import annotations

import re

import numpy as np
import pytest

from coralplan.hardware import logformat as lf
from coralplan.hardware.merge import MergeError, MergeSettings, merge_folder, merge_log
from coralplan.io import read_parquet, read_parquet_metadata
from coralplan.scoring.masks import rle_decode
from coralplan.scoring.metrics import Criteria, frame_ious, score_episode

from .conftest import make_log

SETTINGS = MergeSettings(sync_tolerance_s=0.010, transient_s=0.5)


def _merge(folder):
    return merge_log(lf.read_log(folder), SETTINGS)


def test_exclusions_are_listed_with_reasons(log_root):
    folder = make_log(
        log_root, corrupt=(3,), duplicate_t=(7,), missing_masks=(9,), occlude_target=(5.95, 6.05)
    )
    table, meta, report = _merge(folder)
    reasons = dict(zip(table["frame"], table["invalid_reason"], strict=True))
    assert reasons[3] == "corrupt"
    assert reasons[7] == "duplicate_timestamp"
    assert reasons[10] == "unsynchronised_target"  # frame at 6.0 s, target occluded around it
    assert report["excluded_by_reason"] == {
        "corrupt": 1, "duplicate_timestamp": 1, "unsynchronised_target": 1,
    }  # fmt: skip
    assert report["missing_masks"] == [9]
    assert table["valid"].sum() == 27
    # A missing mask stays in N and scores IoU 0 (the paper's missing-mask rule).
    row9 = table[table["frame"] == 9].iloc[0]
    assert row9["valid"] and row9["obs_rle"] is None
    assert meta["labelled"] and meta["predicted_primitive"] == "patch"


def test_frame_outside_sync_tolerance_is_unsynchronised(log_root):
    folder = make_log(log_root, late_frame=25)
    table, _, report = _merge(folder)
    late = table[table["frame"] >= 25]
    assert not late["valid"].any()
    assert set(late["invalid_reason"]) == {"unsynchronised_vehicle"}
    assert report["excluded_by_reason"]["unsynchronised_vehicle"] == 5


def test_clock_offset_estimated_from_sync_events_or_given(log_root):
    _, _, est = _merge(make_log(log_root, "a", offset_s=0.35))
    assert est["clock"]["offset_s"] == pytest.approx(0.35, abs=1e-9)
    assert est["clock"]["source"].startswith("median of 3")
    _, _, given = _merge(make_log(log_root, "b", offset_s=0.35, given_offset=True))
    assert given["clock"]["source"] == "given"
    # With no offset at all the frames cannot be matched to mocap.
    folder = make_log(log_root, "c", offset_s=0.35)
    (folder / "sync.csv").write_text("t_vehicle_s,t_mocap_s\n1.0,1.35\n2.0,2.45\n")
    with pytest.raises(MergeError, match="sync events disagree"):
        _merge(folder)


def test_geometry_and_masks_of_the_known_camera(log_root):
    table, _, _ = _merge(make_log(log_root))
    row = table.iloc[0]
    assert row["distance_m"] == pytest.approx(1.0)
    assert row["azimuth_deg"] == pytest.approx(180.0)
    ref = rle_decode(row["ref_rle"], (120, 160))
    ys, xs = np.nonzero(ref)
    assert (ys.min(), ys.max(), xs.min(), xs.max()) == (50, 70, 70, 90)
    ious = frame_ious(table[table["valid"]])
    assert ious.min() == pytest.approx(400 / 441)  # observed 20x20 inside the 21x21 raster


def test_post_transient_and_scoring_with_the_shared_rules(log_root, tmp_path):
    folder = make_log(log_root, missing_masks=(9, 12))
    out, rep = tmp_path / "ep.parquet", tmp_path / "rep.json"
    merge_folder(folder, out, rep, SETTINGS)
    frames = read_parquet(out)
    meta = read_parquet_metadata(out)["episode"]
    assert frames["post_transient"].tolist() == [t >= 0.5 for t in frames["t"]]
    assert str(frames["frame"].dtype) == "int32"
    score = score_episode(frames, meta, Criteria())
    assert score["n_scored"] == 25
    assert score["K"] == pytest.approx(23 / 25)  # two missing masks count as failures


def test_unlabelled_recording_is_not_merged(log_root, tmp_path):
    folder = make_log(log_root, "rec-U1", labelled=False)
    with pytest.raises(MergeError, match="unlabelled recording"):
        merge_folder(folder, tmp_path / "x.parquet", tmp_path / "x.json", SETTINGS)
    assert not (tmp_path / "x.parquet").exists()


# -- recordings refused by hardware.merge (issue: a truncated mocap stream was scored
# as a failed trial instead of stopping the merge)

CHECKED = MergeSettings(
    sync_tolerance_s=0.010, transient_s=0.5, min_stream_coverage=0.9, min_valid_fraction=0.5
)


def test_a_truncated_mocap_stream_stops_the_merge_naming_recording_stream_coverage(log_root):
    folder = make_log(log_root, n_frames=60)
    mocap = folder / "mocap.csv"
    lines = mocap.read_text().splitlines(keepends=True)
    # Mocap runs 0-12.25 s; the frames span 5.35-11.25 s of it. Keep 60 % of the
    # samples: the stream ends 2.0 s into the frames.
    mocap.write_text("".join(lines[: int(len(lines) * 0.6)]))
    with pytest.raises(MergeError) as err:
        merge_log(lf.read_log(folder), CHECKED)
    message = str(err.value)
    assert message.startswith("recording hw-P001 (") and "mocap.csv rigid body 'ROV'" in message
    covered = re.search(r"covers (\d\.\d\d) s of the frames' 5\.90 s \((\d+\.\d)%\)", message)
    assert covered, message
    assert 1.8 < float(covered[1]) < 2.2 and 30 < float(covered[2]) < 37
    assert "hardware.merge.min_stream_coverage 90%" in message


def test_too_few_valid_post_transient_frames_stop_the_merge(log_root):
    # The target is occluded for most of the primitive: few frames can be scored.
    folder = make_log(log_root, n_frames=60, occlude_target=(5.6, 10.0))
    with pytest.raises(MergeError, match=r"post-transient frames valid .*min_valid_fraction"):
        merge_log(lf.read_log(folder), CHECKED)
    # Without the thresholds (the simulate job's settings) the same log merges.
    _, _, report = merge_log(lf.read_log(folder), SETTINGS)
    assert report["post_transient_valid_fraction"] < 0.5


def test_a_non_executable_plan_merges_without_scored_frames_and_says_why(log_root):
    # A top-view plan executes nothing, so its frames are not the vehicle's failure to
    # keep the target: the paper scores it O = 0 by rule. Target occluded as above.
    folder = make_log(log_root, n_frames=60, occlude_target=(5.6, 10.0))
    (folder / "planner_output.txt").write_text(
        '{"primitive": "top_view", "view": "top-down", "priority": "low", "task_type": "survey"}'
    )
    _, meta, report = merge_log(lf.read_log(folder), CHECKED)
    assert meta["executable"] is False and report["post_transient_valid_fraction"] < 0.5
    assert any(
        n.startswith("non-executable prediction: scored O = 0 by rule") for n in report["notes"]
    )


def test_a_complete_recording_reports_its_coverage_and_passes(log_root):
    _, _, report = merge_log(lf.read_log(make_log(log_root, n_frames=60)), CHECKED)
    assert report["mocap_stream_coverage"] == {"ROV": 1.0, "T1": 1.0}
    assert report["post_transient_valid_fraction"] == 1.0
    assert report["thresholds"] == {"min_stream_coverage": 0.9, "min_valid_fraction": 0.5}


def test_the_thresholds_come_from_the_merge_job_config():
    from coralplan.hardware.targets import job_config
    from coralplan.workflow import load_config

    settings = MergeSettings.from_config(job_config(load_config(), "merge"))
    assert (settings.min_stream_coverage, settings.min_valid_fraction) == (0.9, 0.5)
