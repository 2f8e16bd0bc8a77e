"""Merge one hardware log folder into the frozen episode-log schema of simulation.

Time sync: camera frames (vehicle clock + clock offset) are matched to the
nearest mocap sample of the vehicle and, separately, of the target with
`pandas.merge_asof` within a tolerance. Frames that are corrupt, repeated or
have no pose within the tolerance are kept in the log with `valid = False` and
a reason, so the merge report can list them and scoring excludes them from N.
Reference masks project the registered geometry with the synchronised poses
and the calibration. IoU, frame selection and the missing-mask rule are the
shared `coralplan.scoring` ones, applied later by the scoring stage.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from coralplan.hardware.bag import BagSettings, read_recording
from coralplan.hardware.logformat import Y_UP_TO_Z_UP, HardwareLog, RigidBodyTrack
from coralplan.hardware.projection import (
    OPENCV_TO_MUJOCO_CAM,
    camera_pose,
    mocap_to_world,
    project_mask,
    valid_normalised_radius,
)
from coralplan.io import write_json, write_parquet
from coralplan.planner.parser import parse_plan
from coralplan.scoring import geometry
from coralplan.scoring.masks import rle_encode
from coralplan.tables import Table

EPISODE_SCHEMA = pa.schema(
    [
        ("frame", pa.int32()),
        ("t", pa.float64()),
        ("valid", pa.bool_()),
        ("invalid_reason", pa.string()),
        ("post_transient", pa.bool_()),
        *[(c, pa.float64()) for c in ("cam_x", "cam_y", "cam_z")],
        *[(c, pa.float64()) for c in ("cam_qw", "cam_qx", "cam_qy", "cam_qz")],
        *[(c, pa.float64()) for c in ("tgt_x", "tgt_y", "tgt_z")],
        *[(c, pa.float64()) for c in ("tgt_qw", "tgt_qx", "tgt_qy", "tgt_qz")],
        ("distance_m", pa.float64()),
        ("azimuth_deg", pa.float64()),
        ("survey_s_m", pa.float64()),
        ("mask_h", pa.int32()),
        ("mask_w", pa.int32()),
        ("obs_rle", pa.list_(pa.int32())),
        ("ref_rle", pa.list_(pa.int32())),
        # The navigation estimate, as in simulation: on hardware the synced mocap pose.
        *[(c, pa.float64()) for c in ("nav_x", "nav_y", "nav_z", "nav_yaw_deg")],
    ]
)


# Mission-runner keys of `episode.json` carried into the merged metadata.
MISSION_KEYS = ("termination", "t_end_s", "t_primitive_s", "segments", "thruster_saturation")


MERGE_THRESHOLDS = ("min_stream_coverage", "min_valid_fraction")


@dataclass(frozen=True)
class MergeSettings:
    sync_tolerance_s: float = 0.010
    transient_s: float = 1.0
    max_sync_spread_s: float = 0.005  # sync events disagreeing by more than this: error
    ref_supersample: int = 1  # the simulator's sim.camera.ref_supersample
    bag: BagSettings = BagSettings()  # topic map of bag recordings
    # hardware.merge: below these a recording is refused, not scored. 0 (no check)
    # for the jobs that only read a recording's start pose (hardware_simulate).
    min_stream_coverage: float = 0.0
    min_valid_fraction: float = 0.0

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> MergeSettings:
        """Sync tolerances, the topic map and the simulator's frame rules (the
        same frame selection on both platforms)."""
        sync = config["hardware"]["sync"]
        thresholds = config["hardware"].get("merge") or {}  # the merge job's config only
        return cls(
            sync_tolerance_s=sync["tolerance_s"],
            transient_s=float(config["sim"]["episode"]["transient_s"]),
            max_sync_spread_s=sync["max_spread_s"],
            ref_supersample=int(config["sim"]["camera"].get("ref_supersample", 1)),
            bag=BagSettings.from_config(config["hardware"]),
            **{k: float(thresholds[k]) for k in MERGE_THRESHOLDS if k in thresholds},
        )


class MergeError(ValueError):
    """A log cannot be merged (e.g. inconsistent clock-sync events)."""


def clock_offset(log: HardwareLog, settings: MergeSettings) -> dict[str, Any]:
    """t_mocap = t_vehicle + offset: given in episode.json, else median of sync.csv."""
    sync = log.sync_events
    spread = None
    if sync is not None:
        diffs = (sync["t_mocap_s"] - sync["t_vehicle_s"]).to_numpy()
        spread = float(diffs.max() - diffs.min())
    given = log.episode.get("clock_offset_s")
    if given is not None:
        return {"offset_s": float(given), "source": "given", "sync_spread_s": spread}
    if spread > settings.max_sync_spread_s:
        raise MergeError(
            f"{log.folder}/sync.csv: sync events disagree by {spread:.4f} s "
            f"(> {settings.max_sync_spread_s} s); the clock offset is not identifiable"
        )
    return {
        "offset_s": float(np.median(diffs)),
        "source": f"median of {len(diffs)} sync events",
        "sync_spread_s": spread,
    }


def _asof(times: np.ndarray, track: RigidBodyTrack, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Index of the nearest track sample within `tol` of each time (-1 if none) and |dt|."""
    left = pd.DataFrame({"t": times, "order": np.arange(len(times))}).sort_values(
        "t", kind="stable"
    )
    right = pd.DataFrame({"t": track.t, "idx": np.arange(len(track.t)), "t_sample": track.t})
    m = pd.merge_asof(left, right, on="t", direction="nearest", tolerance=tol)
    m = m.sort_values("order", kind="stable")
    idx = m["idx"].fillna(-1).astype(np.int64).to_numpy()
    dt = np.abs(m["t_sample"].to_numpy() - m["t"].to_numpy())
    return idx, dt


def _stream_name(log: HardwareLog, track: RigidBodyTrack) -> str:
    """Where a rigid body's samples come from: mocap.csv of a folder, a bag's topic."""
    source = "mocap.csv" if Path(log.folder).is_dir() else "the bag's mocap topic"
    return f"{source} rigid body '{track.name}'"


def stream_coverage(
    log: HardwareLog, t_mocap: np.ndarray, usable: np.ndarray, settings: MergeSettings
) -> dict[str, float]:
    """Per mocap stream, the fraction of the frames' time span (mocap clock, frames
    not corrupt) that its samples span, within the sync tolerance at either end. A
    stream cut short (a truncated mocap.csv) covers a fraction of the frames; then
    most frames would be `unsynchronised` and the recording would score as a
    failed trial instead of being refused."""
    times = t_mocap[usable]
    lo, hi = (float(times.min()), float(times.max())) if len(times) else (0.0, 0.0)
    out = {}
    for track in (log.vehicle, log.target):
        if len(track.t) == 0:
            out[track.name] = 0.0
            continue
        start = max(lo, float(track.t[0]) - settings.sync_tolerance_s)
        end = min(hi, float(track.t[-1]) + settings.sync_tolerance_s)
        if hi > lo:
            out[track.name] = max(0.0, end - start) / (hi - lo)
        else:
            out[track.name] = float(start <= lo <= end)
        if out[track.name] < settings.min_stream_coverage:
            raise MergeError(
                f"recording {log.episode_id} ({log.folder}): {_stream_name(log, track)} "
                f"covers {max(0.0, end - start):.2f} s of the frames' {hi - lo:.2f} s "
                f"({out[track.name]:.1%}), under hardware.merge.min_stream_coverage "
                f"{settings.min_stream_coverage:.0%} (a truncated or misaligned mocap stream?)"
            )
    return out


def _check_scored_frames(
    log: HardwareLog,
    valid: np.ndarray,
    post: np.ndarray,
    reason: np.ndarray,
    settings,
    executable: bool,
) -> float:
    """Fraction of post-transient frames that are valid (the frames K and C are
    computed over); under hardware.merge.min_valid_fraction the recording is
    refused: K of a recording with no scored frames would be 0 by construction.
    A non-executable plan is exempt: nothing was executed, and the paper scores it
    O = 0 by rule, not through K (the merge report says so)."""
    n_post = int(post.sum())
    n_ok = int((valid & post).sum())
    fraction = n_ok / n_post if n_post else 0.0
    if executable and fraction < settings.min_valid_fraction:
        why = pd.Series(reason[post & ~valid], dtype=object).value_counts().to_dict()
        raise MergeError(
            f"recording {log.episode_id} ({log.folder}): {n_ok} of {n_post} post-transient "
            f"frames valid ({fraction:.1%}), under hardware.merge.min_valid_fraction "
            f"{settings.min_valid_fraction:.0%}; excluded: {why or 'no post-transient frames'}"
        )
    return fraction


def merge_log(log: HardwareLog, settings: MergeSettings) -> tuple[pd.DataFrame, dict, dict]:
    """(frames table in the episode schema, episode metadata, merge report)."""
    ep, man, calib = log.episode, log.manifest, log.calibration
    clock = clock_offset(log, settings)
    frames = log.frames.sort_values("frame", kind="stable").reset_index(drop=True)
    t_veh = frames["t_vehicle_s"].to_numpy()
    t_mocap = t_veh + clock["offset_s"]
    n = len(frames)
    reason = np.array([None] * n, dtype=object)
    reason[(frames["status"] == "corrupt").to_numpy()] = "corrupt"
    dup_t = frames["t_vehicle_s"].duplicated(keep="first").to_numpy()
    reason[dup_t & (reason == None)] = "duplicate_timestamp"  # noqa: E711

    coverage = stream_coverage(log, t_mocap, reason == None, settings)  # noqa: E711
    up = ep.get("mocap_up_axis", "y")
    vi, vdt = _asof(t_mocap, log.vehicle, settings.sync_tolerance_s)
    ti, tdt = _asof(t_mocap, log.target, settings.sync_tolerance_s)
    reason[(vi < 0) & (reason == None)] = "unsynchronised_vehicle"  # noqa: E711
    reason[(ti < 0) & (reason == None)] = "unsynchronised_target"  # noqa: E711
    valid = np.array([r is None for r in reason])

    v_pos, v_rot = mocap_to_world(log.vehicle.pos, log.vehicle.quat_xyzw, up)
    g_pos, g_rot = mocap_to_world(log.target.pos, log.target.quat_xyzw, up)
    nan3 = np.full((n, 3), np.nan)
    cam_pos, cam_rot = nan3.copy(), np.full((n, 3, 3), np.nan)
    tgt_ref, tgt_rot = nan3.copy(), np.full((n, 3, 3), np.nan)
    if valid.any():
        cp, cr = camera_pose(v_pos[vi[valid]], v_rot[vi[valid]], calib)
        cam_pos[valid], cam_rot[valid] = cp, cr
        tgt_rot[valid] = g_rot[ti[valid]]
        tgt_ref[valid] = g_pos[ti[valid]] + tgt_rot[valid] @ log.geometry.reference_point
    nav_pos, nav_yaw = nan3.copy(), np.full(n, np.nan)
    if valid.any():
        nav_pos[valid] = v_pos[vi[valid]]
        r = v_rot[vi[valid]]
        nav_yaw[valid] = np.degrees(np.arctan2(r[:, 1, 0], r[:, 0, 0]))
    cam_q = np.full((n, 4), np.nan)
    tgt_q = np.full((n, 4), np.nan)
    if valid.any():
        cam_q[valid] = geometry.mat_to_quat(cam_rot[valid] @ OPENCV_TO_MUJOCO_CAM)
        tgt_q[valid] = geometry.mat_to_quat(tgt_rot[valid])

    survey_world = survey_target = None
    if ep.get("survey_axis") is not None:
        axis = np.asarray(ep["survey_axis"], float)
        survey_world = Y_UP_TO_Z_UP @ axis if up == "y" else axis
        survey_world = survey_world / np.linalg.norm(survey_world)

    distance = np.full(n, np.nan)
    azimuth = np.full(n, np.nan)
    survey_s = np.full(n, np.nan)
    if valid.any():
        distance[valid] = geometry.camera_target_distance(cam_pos[valid], tgt_ref[valid])
        azimuth[valid] = geometry.target_azimuth_deg(cam_pos[valid], tgt_ref[valid], tgt_q[valid])
        if survey_world is not None:
            # The shared function takes the axis in the target frame; the target is
            # static in the pool, so its median-pose frame is used for every frame.
            r0 = geometry.quat_to_mat(np.median(tgt_q[valid], axis=0))
            survey_target = r0.T @ survey_world
            survey_s[valid] = geometry.survey_axis_position(
                cam_pos[valid], tgt_ref[valid], tgt_q[valid], survey_target
            )

    r_max = valid_normalised_radius(calib)
    obs_rle, ref_rle, missing_mask = [], [], []
    for i, fr in enumerate(frames["frame"]):
        obs = log.masks.get(int(fr))
        obs_rle.append(None if obs is None else rle_encode(obs))
        if obs is None and valid[i]:
            missing_mask.append(int(fr))
        if valid[i]:
            ref = project_mask(
                log.geometry,
                g_pos[ti[i]],
                g_rot[ti[i]],
                cam_pos[i],
                cam_rot[i],
                calib,
                r_max,
                settings.ref_supersample,
            )
            ref_rle.append(rle_encode(ref))
        else:
            ref_rle.append(None)

    t = t_veh - float(ep["execution_start_vehicle_s"])
    # Frame selection as in simulation: approach and the start-up transient of the
    # primitive proper are not scored.
    t0 = ep.get("primitive_start_vehicle_s")
    t0 = float(ep["execution_start_vehicle_s"] if t0 is None else t0)
    post = t_veh >= t0 + settings.transient_s
    plan = parse_plan(log.raw_text)
    valid_fraction = _check_scored_frames(log, valid, post, reason, settings, plan.executable)
    table = pd.DataFrame(
        {
            "frame": frames["frame"].astype(np.int32),
            "t": t,
            "valid": valid,
            "invalid_reason": reason,
            "post_transient": post,
            "cam_x": cam_pos[:, 0], "cam_y": cam_pos[:, 1], "cam_z": cam_pos[:, 2],
            "cam_qw": cam_q[:, 0], "cam_qx": cam_q[:, 1], "cam_qy": cam_q[:, 2], "cam_qz": cam_q[:, 3],
            "tgt_x": tgt_ref[:, 0], "tgt_y": tgt_ref[:, 1], "tgt_z": tgt_ref[:, 2],
            "tgt_qw": tgt_q[:, 0], "tgt_qx": tgt_q[:, 1], "tgt_qy": tgt_q[:, 2], "tgt_qz": tgt_q[:, 3],
            "distance_m": distance,
            "azimuth_deg": azimuth,
            "survey_s_m": survey_s,
            "mask_h": np.full(n, calib.height, np.int32),
            "mask_w": np.full(n, calib.width, np.int32),
            "obs_rle": obs_rle,
            "ref_rle": ref_rle,
            "nav_x": nav_pos[:, 0], "nav_y": nav_pos[:, 1], "nav_z": nav_pos[:, 2],
            "nav_yaw_deg": nav_yaw,
        }
    )  # fmt: skip

    executed = ep.get("executed_primitive")
    meta = {
        "episode_id": log.episode_id,
        "platform": ep["platform"],
        "planner": ep.get("planner"),
        "target": man["target"],
        "turbidity": ep.get("water", "clear"),
        "lighting": ep.get("lighting", "pool"),
        "reference_primitive": man["requested_primitive"],
        "task_text": man["task_text"],
        "labelled": log.labelled,
        "raw_text": log.raw_text,
        "plan": plan.slots(),
        "predicted_primitive": plan.primitive,
        "executable": bool(plan.executable),
        "executed_primitive": executed if plan.executable else None,
        # Target frame, as the simulator logs it.
        "survey_axis": None if survey_target is None else survey_target.tolist(),
        "layout_id": man["layout_id"],
        "seed": ep.get("seed"),
        "pair_id": man["pair_id"],
        "repetition": man["repetition"],
        # The mission outcome where the log records it (the twin does; real logs may).
        **{k: ep[k] for k in MISSION_KEYS if k in ep},
    }
    notes = []
    if plan.executable and executed != plan.primitive:
        notes.append(
            f"vehicle executed '{executed}' but the parsed prediction is '{plan.primitive}'"
        )
    if not plan.executable and executed is not None:
        notes.append(f"vehicle executed '{executed}' for a non-executable prediction (ignored)")
    if not plan.executable:
        notes.append(
            "non-executable prediction: scored O = 0 by rule, not through K "
            f"({int((valid & post).sum())} valid post-transient frames)"
        )
    excluded = [
        {"frame": int(fr), "reason": r}
        for fr, r in zip(frames["frame"], reason, strict=True)
        if r is not None
    ]
    counts = pd.Series([e["reason"] for e in excluded], dtype=object).value_counts()
    report = {
        "episode_id": log.episode_id,
        "folder": str(log.folder),
        "platform": ep["platform"],
        "labelled": log.labelled,
        "clock": clock,
        "sync_tolerance_s": settings.sync_tolerance_s,
        "mocap_rate_hz": log.mocap_rate_hz,
        "mocap_occluded_samples": {
            log.vehicle.name: log.vehicle.n_occluded,
            log.target.name: log.target.n_occluded,
        },
        "mocap_duplicate_samples": {
            log.vehicle.name: log.vehicle.n_duplicate,
            log.target.name: log.target.n_duplicate,
        },
        "n_frames": int(n),
        "n_valid": int(valid.sum()),
        "n_excluded": len(excluded),
        "excluded_by_reason": {str(k): int(v) for k, v in sorted(counts.items())},
        "excluded_frames": excluded,
        "missing_masks": missing_mask,
        "max_sync_dt_s": float(np.nanmax(np.maximum(vdt, tdt)[valid])) if valid.any() else None,
        "n_post_transient_valid": int((valid & post).sum()),
        "post_transient_valid_fraction": valid_fraction,
        "mocap_stream_coverage": coverage,
        "thresholds": {k: getattr(settings, k) for k in MERGE_THRESHOLDS},
        "notes": notes,
    }
    return table, meta, report


def merge_folder(
    folder: str | Path, episode_out: str | Path, report_out: str | Path, settings: MergeSettings
) -> dict:
    """Read, merge and write one labelled recording (folder or bag); returns the merge report."""
    log = read_recording(folder, settings.bag)
    if not log.labelled:
        raise MergeError(f"{folder}: unlabelled recording (no requested_primitive/task_text)")
    table, meta, report = merge_log(log, settings)
    write_parquet(
        episode_out,
        pa.Table.from_pandas(table, schema=EPISODE_SCHEMA, preserve_index=False),
        metadata={"episode": meta},
    )
    write_json(report_out, report)
    return report


REASONS = ("corrupt", "duplicate_timestamp", "unsynchronised_vehicle", "unsynchronised_target")


def merge_report_table(reports: list[dict], unlabelled: list[str], hw_label: str):
    """The merge report: per recording, what was excluded and why."""
    table = Table(
        name="merge_report",
        caption=(
            f"Hardware log merge ({hw_label}): frames excluded from N per recording "
            "and why; unlabelled recordings are excluded from all paired analyses."
        ),
        columns=[
            "Recording", "Status", "Frames", "Valid", *REASONS, "Missing masks",
            "Occluded mocap samples", "Duplicate mocap samples", "Clock offset (s)", "Offset source",
        ],
    )  # fmt: skip
    for r in sorted(reports, key=lambda r: r["episode_id"]):
        by = r["excluded_by_reason"]
        table.add(
            r["episode_id"], "merged", r["n_frames"], r["n_valid"],
            *(by.get(k, 0) for k in REASONS), len(r["missing_masks"]),
            sum(r["mocap_occluded_samples"].values()), sum(r["mocap_duplicate_samples"].values()),
            f"{r['clock']['offset_s']:.4f}", r["clock"]["source"],
        )  # fmt: skip
    for eid in sorted(unlabelled):
        table.add(eid, "excluded: unlabelled recording", *["--"] * (len(table.columns) - 2))
    limits = {tuple(sorted(r["thresholds"].items())) for r in reports if "thresholds" in r}
    if len(limits) == 1:
        limit = dict(limits.pop())
        table.notes = (
            "Merged only if each mocap stream spans at least "
            f"{limit['min_stream_coverage']:.0%} of the recording's frames and at least "
            f"{limit['min_valid_fraction']:.0%} of its post-transient frames are valid "
            "(hardware.merge); a recording short of either stops the merge, so no merged "
            "recording scores K = 0 for want of scored frames.",
        )
    return table


def start_camera_in_target_frame(log: HardwareLog, settings: MergeSettings) -> np.ndarray:
    """Camera optical centre at execution start, in the target-reference frame.

    What a simulated counterpart of a real recording starts from: the same
    target-relative initial layout, whatever the pool's own mocap frame.
    """
    clock = clock_offset(log, settings)
    t0 = np.array([float(log.episode["execution_start_vehicle_s"]) + clock["offset_s"]])
    up = log.episode.get("mocap_up_axis", "y")
    vi, _ = _asof(t0, log.vehicle, settings.sync_tolerance_s)
    ti, _ = _asof(t0, log.target, settings.sync_tolerance_s)
    if vi[0] < 0 or ti[0] < 0:
        raise MergeError(f"{log.folder}/mocap.csv: no vehicle/target pose at execution start")
    v_pos, v_rot = mocap_to_world(log.vehicle.pos[vi], log.vehicle.quat_xyzw[vi], up)
    g_pos, g_rot = mocap_to_world(log.target.pos[ti], log.target.quat_xyzw[ti], up)
    cam, _ = camera_pose(v_pos, v_rot, log.calibration)
    ref = g_pos[0] + g_rot[0] @ log.geometry.reference_point
    return g_rot[0].T @ (cam[0] - ref)
