"""One simulated episode: start pose -> on-board frame -> plan -> motion -> frozen log.

Frozen episode log (one Parquet per episode, written once, never rewritten;
the schema is the contract of docs/contracts.md, shared with hardware). One row
per logged camera frame (`sim.camera.rate_hz`), execution start t = 0:

    frame            int32    frame index
    t                float64  seconds since execution start
    valid            bool     false for corrupted/unsynchronised frames (never in simulation)
    invalid_reason   string   null when valid
    post_transient   bool     false during the approach to the primitive's first
                              waypoint and `episode.transient_s` after it (not scored)
    cam_x, cam_y, cam_z                 camera optical centre, world (m)
    cam_qw, cam_qx, cam_qy, cam_qz      camera orientation (MuJoCo camera frame), world
    tgt_x, tgt_y, tgt_z                 target reference point, world (m)
    tgt_qw, tgt_qx, tgt_qy, tgt_qz      target orientation, world
    distance_m       float64  camera optical centre to target reference point
    azimuth_deg      float64  target-relative camera azimuth in (-180, 180]
    survey_s_m       float64  target-relative camera position on the commanded survey
                              axis (NaN when the executed primitive is not survey)
    mask_h, mask_w   int32    mask shape
    obs_rle          list<int32>  observed mask: target-instance segmentation (RLE)
    ref_rle          list<int32>  projected reference mask, clipped to the image (RLE)
  added by the simulator (extra columns are allowed by the contract):
    cmd_x, cmd_y, cmd_z  float64  commanded camera position at t, world (m)
    veh_x, veh_y, veh_z, veh_yaw_deg  float64  vehicle centre and heading
    phase            string   approach | primitive | tail | idle

Key-value metadata `coralplan.episode` (`io.read_parquet_metadata(p)["episode"]`):
episode_id, platform ("sim"), planner, target, turbidity, lighting,
reference_primitive (null for unlabelled), task_text, labelled, raw_text,
plan {primitive, view, priority, task_type}, predicted_primitive,
executable, executed_primitive, survey_axis (target frame, or null), layout_id,
seed; and, simulator only: accepted, n_fields, t_primitive_s, duration_s,
mapper_notes, camera {width, height, fovy_deg, rate_hz, tilt_deg}, sim_time_s,
physics_steps.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from coralplan.scoring import geometry, masks
from coralplan.sim import camera as cam_mod
from coralplan.sim import corals, optics, scene
from coralplan.sim.mapper import (
    Mapper,
    Pose,
    Trajectory,
    look_yaw,
    vehicle_from_camera,
    workspace_from_config,
)
from coralplan.sim.vehicle import Reference, Vehicle, WaypointController

LOG_COLUMNS = [
    "frame", "t", "valid", "invalid_reason", "post_transient",
    "cam_x", "cam_y", "cam_z", "cam_qw", "cam_qx", "cam_qy", "cam_qz",
    "tgt_x", "tgt_y", "tgt_z", "tgt_qw", "tgt_qx", "tgt_qy", "tgt_qz",
    "distance_m", "azimuth_deg", "survey_s_m", "mask_h", "mask_w", "obs_rle", "ref_rle",
    "cmd_x", "cmd_y", "cmd_z", "veh_x", "veh_y", "veh_z", "veh_yaw_deg", "phase",
]  # fmt: skip

# Headless rendering unless the caller chose a backend (read when mujoco is imported).
os.environ.setdefault("MUJOCO_GL", "egl")

META_KEYS = [
    "episode_id", "platform", "planner", "target", "turbidity", "lighting",
    "reference_primitive", "task_text", "labelled", "raw_text", "plan",
    "predicted_primitive", "executable", "executed_primitive", "survey_axis",
    "layout_id", "seed",
]  # fmt: skip


@dataclass
class TargetInfo:
    body: int
    geom_ids: np.ndarray
    pose: Pose  # target-reference pose: reference point + body orientation
    triangles_world: np.ndarray
    bounding_radius: float


class PoolSim:
    """A compiled pool with its vehicle, controller handles and a renderer."""

    def __init__(self, sim: dict[str, Any], xml: str | None = None):
        import mujoco

        self.mj = mujoco
        self.sim = sim
        self.model = mujoco.MjModel.from_xml_string(xml or scene.build_mjcf(sim))
        self.data = mujoco.MjData(self.model)
        self.vehicle = Vehicle(self.model, sim["vehicle"])
        self.cam_id = self.model.camera(scene.CAMERA).id
        c = sim["camera"]
        self.shape = (int(c["height"]), int(c["width"]))
        self.k = cam_mod.intrinsics_cv(c["fovy_deg"], c["width"], c["height"])
        mujoco.mj_forward(self.model, self.data)
        self.targets: dict[str, TargetInfo] = {}
        for tid, (colony, _, _) in scene.target_bodies(sim).items():
            body = self.model.body(tid).id
            rot = np.array(self.data.xmat[body]).reshape(3, 3)
            pos = np.array(self.data.xpos[body])
            ref = np.array(self.data.site_xpos[self.model.site(f"{tid}_ref").id])
            self.targets[tid] = TargetInfo(
                body=body,
                geom_ids=np.array([self.model.geom(g).id for g in corals.geom_names(tid)]),
                pose=Pose(ref, np.array(self.data.xquat[body])),
                triangles_world=colony.triangles() @ rot.T + pos,
                bounding_radius=colony.bounding_radius,
            )
        self._renderer = None

    # ---------------------------------------------------------------- setup
    @property
    def renderer(self):
        if self._renderer is None:
            self._renderer = self.mj.Renderer(self.model, *self.shape)
        return self._renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def mapper(self, target: str) -> Mapper:
        colonies = {t: (i.pose.pos, i.bounding_radius) for t, i in self.targets.items()}
        ws = workspace_from_config(self.sim, target, colonies)
        c = self.sim["camera"]
        return Mapper(self.sim["mapper"], np.asarray(c["pos_m"]), c["tilt_deg"], ws)

    def start_camera(self, target: str, seed: int) -> np.ndarray:
        """Start camera position: facing the target from the pool centre's side at the
        start standoff, on the camera's optical axis, with a seeded perturbation."""
        ep = self.sim["episode"]
        info = self.targets[target]
        rng = np.random.default_rng(seed)
        to_centre = -info.pose.pos[:2]
        phi = np.arctan2(to_centre[1], to_centre[0]) if np.linalg.norm(to_centre) > 1e-9 else 0.0
        phi += np.radians(ep["start_jitter_deg"]) * rng.standard_normal()
        tilt = np.radians(self.sim["camera"]["tilt_deg"])
        d = ep["start_standoff_m"]
        offset = d * np.array(
            [np.cos(tilt) * np.cos(phi), np.cos(tilt) * np.sin(phi), np.sin(tilt)]
        )
        return info.pose.pos + offset + ep["start_jitter_m"] * rng.standard_normal(3)

    def reset(self, target: str, cam_start: np.ndarray) -> None:
        self.mj.mj_resetData(self.model, self.data)
        yaw = float(look_yaw(cam_start, self.targets[target].pose.pos)[0])
        veh = vehicle_from_camera(
            cam_start, np.array([yaw]), np.asarray(self.sim["camera"]["pos_m"])
        )
        self.vehicle.set_pose(self.data, veh[0], yaw)
        self.mj.mj_forward(self.model, self.data)

    # -------------------------------------------------------------- sensing
    def render_rgb(self, turbidity: str) -> np.ndarray:
        """On-board RGB frame with the water's image formation applied."""
        r = self.renderer
        r.update_scene(self.data, camera=self.cam_id)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(self.data, camera=self.cam_id)
        depth = r.render().copy()
        r.disable_depth_rendering()
        far = self.model.vis.map.zfar * self.model.stat.extent
        rng = optics.depth_to_range(depth, self.sim["camera"]["fovy_deg"], far=far)
        return optics.apply_water(rgb, rng, optics.TURBIDITY[turbidity])

    def observed_mask(self, target: str) -> np.ndarray:
        r = self.renderer
        r.enable_segmentation_rendering()
        r.update_scene(self.data, camera=self.cam_id)
        seg = r.render()
        r.disable_segmentation_rendering()
        return cam_mod.segmentation_mask(seg, self.targets[target].geom_ids)

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.data.cam_xpos[self.cam_id]), np.array(self.data.cam_xmat[self.cam_id])

    def reference_mask(self, target: str) -> np.ndarray:
        pos, xmat = self.camera_pose()
        info, factor = self.targets[target], int(self.sim["camera"]["ref_supersample"])
        return cam_mod.project_mask(info.triangles_world, pos, xmat, self.k, self.shape, factor)


def initial_frame(pool: PoolSim, row: dict[str, Any]) -> np.ndarray:
    """The on-board frame the planner sees at the start of episode `row`."""
    scene.apply_lighting(pool.model, row["lighting"])
    pool.reset(row["target"], pool.start_camera(row["target"], int(row["seed"])))
    return pool.render_rgb(row["turbidity"])


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average along axis 0 with edge padding (continuous velocity)."""
    if n <= 1:
        return x
    pad = np.concatenate([np.repeat(x[:1], n, 0), x, np.repeat(x[-1:], n, 0)])
    kernel = np.ones(n) / n
    out = np.stack([np.convolve(pad[:, j], kernel, mode="same") for j in range(x.shape[1])], 1)
    return out[n:-n]


def reference_path(traj: Trajectory, cam_offset: np.ndarray, dt: float, duration: float):
    """Dense controller references (vehicle frame targets) at the control rate."""
    t = np.arange(0.0, duration + 1e-9, dt)
    cam = np.stack([np.interp(t, traj.times, traj.cam_world[:, j]) for j in range(3)], 1)
    cam = _smooth(cam, max(1, int(round(0.5 / dt))))
    yaw = np.unwrap(look_yaw(cam, traj.look_at))
    veh = vehicle_from_camera(cam, yaw, cam_offset)
    vel = np.gradient(veh, dt, axis=0)
    acc = np.gradient(vel, dt, axis=0)
    yaw_rate = np.gradient(yaw, dt)
    return t, cam, veh, vel, acc, yaw, yaw_rate


def hold_trajectory(start_cam: np.ndarray, look_at: np.ndarray, hold_s: float) -> Trajectory:
    rel = np.stack([start_cam, start_cam])
    return Trajectory("hold", np.array([0.0, hold_s]), rel, rel * 0, np.asarray(look_at), 0.0)


def run_episode(
    pool: PoolSim, row: dict[str, Any], plan: dict[str, Any], planner: str
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Execute one episode; returns (frame log, metadata). `plan` is the parsed plan
    row of the planning job (raw_text, primitive, view, priority, task_type,
    accepted, n_fields, executable)."""
    sim = pool.sim
    row, plan = plain(row), plain(plan)
    tid = row["target"]
    info = pool.targets[tid]
    scene.apply_lighting(pool.model, row["lighting"])
    cam_start = pool.start_camera(tid, int(row["seed"]))
    pool.reset(tid, cam_start)

    executable = bool(plan["executable"])
    executed = plan["primitive"] if executable else None
    if executed is not None:
        traj = pool.mapper(tid).plan(executed, info.pose, cam_start)
    else:
        traj = hold_trajectory(cam_start, info.pose.pos, sim["episode"]["idle_s"])
    ep = sim["episode"]
    duration = traj.duration + ep["tail_s"]

    dt_phys = sim["timestep_s"]
    nsub = max(1, int(round(1.0 / (sim["control_hz"] * dt_phys))))
    dt_ctrl = nsub * dt_phys
    n_cam = max(1, int(round(1.0 / (sim["camera"]["rate_hz"] * dt_ctrl))))
    cam_offset = np.asarray(sim["camera"]["pos_m"], float)
    t_ref, cam_ref, veh_ref, vel_ref, acc_ref, yaw_ref, rate_ref = reference_path(
        traj, cam_offset, dt_ctrl, duration
    )
    ctrl = WaypointController(pool.vehicle, sim["controller"], dt_ctrl)
    m, d = pool.model, pool.data

    frames: list[dict[str, Any]] = []
    steps = 0
    for k in range(len(t_ref)):
        t = float(t_ref[k])
        if k % n_cam == 0:
            frames.append(_log_frame(pool, tid, len(frames), t, traj, cam_ref[k], executed, ep))
        ref = Reference(veh_ref[k], vel_ref[k], acc_ref[k], float(yaw_ref[k]), float(rate_ref[k]))
        ctrl(d, ref)
        for _ in range(nsub):
            pool.vehicle.apply_buoyancy(d)
            pool.mj.mj_step(m, d)
            steps += 1

    df = pd.DataFrame(frames)
    cam_p = df[["cam_x", "cam_y", "cam_z"]].to_numpy()
    tgt_p = df[["tgt_x", "tgt_y", "tgt_z"]].to_numpy()
    tgt_q = df[["tgt_qw", "tgt_qx", "tgt_qy", "tgt_qz"]].to_numpy()
    df["distance_m"] = geometry.camera_target_distance(cam_p, tgt_p)
    df["azimuth_deg"] = geometry.target_azimuth_deg(cam_p, tgt_p, tgt_q)
    axis = traj.survey_axis if executed == "survey" else None
    df["survey_s_m"] = geometry.survey_axis_position(cam_p, tgt_p, tgt_q, axis)
    df = _typed(df)

    meta = {
        "episode_id": row["episode_id"],
        "platform": "sim",
        "planner": planner,
        "target": tid,
        "turbidity": row["turbidity"],
        "lighting": row["lighting"],
        "reference_primitive": row["reference_primitive"],
        "task_text": row["task_text"],
        "labelled": bool(row["labelled"]),
        "raw_text": plan["raw_text"],
        "plan": {s: plan.get(s) for s in ("primitive", "view", "priority", "task_type")},
        "predicted_primitive": plan["primitive"],
        "executable": executable,
        "executed_primitive": executed,
        "survey_axis": None if axis is None else [float(v) for v in axis],
        "layout_id": sim["layout"]["id"],
        "seed": int(row["seed"]),
        "accepted": bool(plan["accepted"]),
        "n_fields": int(plan["n_fields"]),
        "t_primitive_s": float(traj.t_primitive),
        "duration_s": float(duration),
        "mapper_notes": list(traj.notes),
        "camera": {
            k: sim["camera"][k] for k in ("width", "height", "fovy_deg", "rate_hz", "tilt_deg")
        },
        "sim_time_s": float(steps * dt_phys),
        "physics_steps": int(steps),
    }
    return df, meta


def plain(d: dict[str, Any]) -> dict[str, Any]:
    """numpy/pandas scalars -> Python values; NaN and pandas NA -> None (JSON-safe)."""
    out = {}
    for k, v in d.items():
        if hasattr(v, "item") and not isinstance(v, (list, dict)):
            v = v.item()
        if v is pd.NA or (isinstance(v, float) and v != v):
            v = None
        out[k] = v
    return out


def _log_frame(pool, tid, index, t, traj, cmd, executed, ep) -> dict[str, Any]:
    pos, xmat = pool.camera_pose()
    quat = geometry.mat_to_quat(xmat)
    info = pool.targets[tid]
    obs = pool.observed_mask(tid)
    ref = pool.reference_mask(tid)
    vpos, vrot, _, _ = pool.vehicle.state(pool.data)
    if executed is None:
        phase = "idle"
    elif t < traj.t_primitive:
        phase = "approach"
    elif t <= traj.duration:
        phase = "primitive"
    else:
        phase = "tail"
    return {
        "frame": index,
        "t": t,
        "valid": True,
        "invalid_reason": None,
        "post_transient": bool(t >= traj.t_primitive + ep["transient_s"]),
        "cam_x": pos[0], "cam_y": pos[1], "cam_z": pos[2],
        "cam_qw": quat[0], "cam_qx": quat[1], "cam_qy": quat[2], "cam_qz": quat[3],
        "tgt_x": info.pose.pos[0], "tgt_y": info.pose.pos[1], "tgt_z": info.pose.pos[2],
        "tgt_qw": info.pose.quat[0], "tgt_qx": info.pose.quat[1],
        "tgt_qy": info.pose.quat[2], "tgt_qz": info.pose.quat[3],
        "distance_m": np.nan, "azimuth_deg": np.nan, "survey_s_m": np.nan,
        "mask_h": pool.shape[0], "mask_w": pool.shape[1],
        "obs_rle": masks.rle_encode(obs),
        "ref_rle": masks.rle_encode(ref),
        "cmd_x": cmd[0], "cmd_y": cmd[1], "cmd_z": cmd[2],
        "veh_x": vpos[0], "veh_y": vpos[1], "veh_z": vpos[2],
        "veh_yaw_deg": float(np.degrees(np.arctan2(vrot[1, 0], vrot[0, 0]))),
        "phase": phase,
    }  # fmt: skip


def _typed(df: pd.DataFrame) -> pd.DataFrame:
    """Column order and dtypes of the contract (int32 indices, list<int32> RLE)."""
    out = df[LOG_COLUMNS].copy()
    for col in ("frame", "mask_h", "mask_w"):
        out[col] = out[col].astype(np.int32)
    for col in ("valid", "post_transient"):
        out[col] = out[col].astype(bool)
    out["invalid_reason"] = out["invalid_reason"].astype(object)
    return out


def log_table(df: pd.DataFrame):
    """The frame log as an Arrow table with the contract's exact types."""
    import pyarrow as pa

    fields = []
    for col in LOG_COLUMNS:
        if col in ("frame", "mask_h", "mask_w"):
            typ = pa.int32()
        elif col in ("valid", "post_transient"):
            typ = pa.bool_()
        elif col in ("invalid_reason", "phase"):
            typ = pa.string()
        elif col in ("obs_rle", "ref_rle"):
            typ = pa.list_(pa.int32())
        else:
            typ = pa.float64()
        fields.append(pa.field(col, typ))
    schema = pa.schema(fields)
    return pa.Table.from_pandas(df[LOG_COLUMNS], schema=schema, preserve_index=False)
