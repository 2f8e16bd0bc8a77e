"""The merge: time sync, exclusions and their reasons, projected reference masks."""

from __future__ import annotations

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
