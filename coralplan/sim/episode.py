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
    veh_x, veh_y, veh_z, veh_yaw_deg  float64  vehicle centre and heading (true)
    nav_x, nav_y, nav_z, nav_yaw_deg  float64  the same from the navigation estimate
                                               the controller acted on
    phase            string   approach | primitive | tail | idle

Key-value metadata `coralplan.episode` (`io.read_parquet_metadata(p)["episode"]`):
episode_id, platform ("sim"), planner, target, turbidity, lighting,
reference_primitive (null for unlabelled), task_text, labelled, raw_text,
plan {primitive, view, priority, task_type}, predicted_primitive,
executable, executed_primitive, survey_axis (target frame, or null), layout_id,
seed; and, simulator only: accepted, n_fields, t_primitive_s, duration_s,
mapper_notes, camera {width, height, fovy_deg, rate_hz, tilt_deg}, and the
mission run (`mission_meta`): termination (completed | timeout), t_end_s,
duration_s (= t_end_s), t_primitive_s (when the approach was accepted; null if
never), t_primitive_nominal_s, nominal_duration_s, segments [{segment, t_start_s,
t_end_s, budget_s, status: completed | timeout | not_started}],
thruster_saturation {ticks, fraction, per_thruster}, integral_at_limit {ticks,
fraction} (ticks after the accepted approach with an integral component at its
limit), sim_time_s, physics_steps. The nominal times are the shaped reference's.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from coralplan.scoring import geometry, masks
from coralplan.sim import scene
from coralplan.sim.mapper import (
    Mapper,
    Pose,
    Trajectory,
    look_yaw,
    vehicle_from_camera,
    workspace_from_config,
)
from coralplan.sim.navigation import Estimate, MocapNavigation
from coralplan.sim.vehicle import (
    GaussMarkovCurrent,
    Reference,
    Tether,
    Vehicle,
    WaypointController,
    wrap_angle,
)
from coralplan.world import camera, corals, optics

LOG_COLUMNS = [
    "frame", "t", "valid", "invalid_reason", "post_transient",
    "cam_x", "cam_y", "cam_z", "cam_qw", "cam_qx", "cam_qy", "cam_qz",
    "tgt_x", "tgt_y", "tgt_z", "tgt_qw", "tgt_qx", "tgt_qy", "tgt_qz",
    "distance_m", "azimuth_deg", "survey_s_m", "mask_h", "mask_w", "obs_rle", "ref_rle",
    "cmd_x", "cmd_y", "cmd_z", "veh_x", "veh_y", "veh_z", "veh_yaw_deg",
    "nav_x", "nav_y", "nav_z", "nav_yaw_deg", "phase",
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
        self.k = camera.intrinsics_cv(c["fovy_deg"], c["width"], c["height"])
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
            self._renderer = shared_context_renderer(self.model, *self.shape)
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
        geom_ids = self.targets[target].geom_ids
        if hasattr(r, "instance_mask"):  # the same mask without the (H, W, 2) id image
            r.update_scene(self.data, camera=self.cam_id)
            return r.instance_mask(geom_ids)
        r.enable_segmentation_rendering()
        r.update_scene(self.data, camera=self.cam_id)
        seg = r.render()
        r.disable_segmentation_rendering()
        return segmentation_mask(seg, geom_ids)

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.data.cam_xpos[self.cam_id]), np.array(self.data.cam_xmat[self.cam_id])

    def reference_mask(self, target: str) -> np.ndarray:
        pos, xmat = self.camera_pose()
        info, factor = self.targets[target], int(self.sim["camera"]["ref_supersample"])
        return camera.project_mask(info.triangles_world, pos, xmat, self.k, self.shape, factor)


# One OpenGL context per process and image size, shared by the renderers of every
# pool a batch compiles (the twin's 36 perturbed pools): on the software rasteriser a
# fresh context costs about 0.3 s before its first frame (shader set-up), a new
# MuJoCo render context in a warm one about 0.02 s. The pixels are the same.
_GL_CONTEXTS: dict[tuple[int, int], Any] = {}


def shared_context_renderer(model, height: int, width: int):
    """A `mujoco.Renderer` of `model` whose OpenGL context is the process's shared one
    (closing it frees only its MuJoCo render context). mujoco.Renderer has no public
    way to take a context, so this sets up the same attributes as its __init__
    (mujoco 4.0); with any other mujoco, or no OpenGL context class, a plain Renderer."""
    import mujoco
    from mujoco.rendering.classic import gl_context

    glc = getattr(gl_context, "GLContext", None)
    if not mujoco.__version__.startswith("4.0.") or not isinstance(glc, type):
        return mujoco.Renderer(model, height, width)
    return _shared_renderer_class()(model, height, width, glc)


@functools.cache
def _shared_renderer_class():
    import mujoco

    class SharedContextRenderer(mujoco.Renderer):
        def __init__(self, model, height: int, width: int, glc) -> None:
            self._gl_context = None
            self._mjr_context = None
            if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
                raise ValueError(
                    f"image {width}x{height} exceeds the model's offscreen framebuffer "
                    f"({model.vis.global_.offwidth}x{model.vis.global_.offheight})"
                )
            self._width, self._height, self._model = width, height, model
            self._scene = mujoco.MjvScene(model=model, maxgeom=10000)
            self._scene_option = mujoco.MjvOption()
            self._rect = mujoco.MjrRect(0, 0, width, height)
            key = (width, height)
            if key not in _GL_CONTEXTS:
                _GL_CONTEXTS[key] = glc(width, height)
            self._gl_context = _GL_CONTEXTS[key]
            self._gl_context.make_current()
            self._mjr_context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._mjr_context)
            self._mjr_context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
            self._depth_rendering = False
            self._segmentation_rendering = False
            self._segment_tables: dict[tuple, np.ndarray] = {}
            self._segment_context = None

        def instance_mask(self, geom_ids: np.ndarray) -> np.ndarray:
            """`segmentation_mask(render() in segmentation mode, geom_ids)` of the scene
            last updated, through a per-segment lookup table instead of the (H, W, 2)
            object id/type image and `np.isin` (a third of an observed mask's cost).
            The render, the colour decoding and the vertical flip are render()'s, into
            a framebuffer without multisampling (`_segmentation_context`)."""
            flags = self._scene.flags.copy()
            offscreen = mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value
            try:
                self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
                self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
                self._gl_context.make_current()
                con = self._segmentation_context()
                mujoco.mjr_setBuffer(offscreen, con)
                rgb = np.empty((self._height, self._width, 3), dtype=np.uint8)
                mujoco.mjr_render(self._rect, self._scene, con)
                mujoco.mjr_readPixels(rgb, None, self._rect, con)
            finally:
                np.copyto(self._scene.flags, flags)
                mujoco.mjr_setBuffer(offscreen, self._mjr_context)
            rgb = rgb.astype(np.uint32)
            segid = rgb[:, :, 0] + rgb[:, :, 1] * (2**8) + rgb[:, :, 2] * (2**16)
            return np.ascontiguousarray(np.flipud(self._segment_table(geom_ids)[segid]))

        def _segmentation_context(self):
            """A render context of the model without multisampling, for segmentation:
            its id image is the multisampled context's, pixel for pixel (tested; the
            ids are flat colours, not blended at edges), without rasterising and
            resolving `offsamples` samples a pixel, about half an observed mask's
            render and read time. The RGB frames keep the model's multisampling."""
            quality = self._model.vis.quality
            if quality.offsamples == 0:
                return self._mjr_context
            if self._segment_context is None:
                samples = quality.offsamples
                quality.offsamples = 0
                try:
                    self._segment_context = mujoco.MjrContext(
                        self._model, mujoco.mjtFontScale.mjFONTSCALE_150.value
                    )
                finally:
                    quality.offsamples = samples
            return self._segment_context

        def _segment_table(self, geom_ids: np.ndarray) -> np.ndarray:
            """Segment id + 1 -> whether that segment is one of the target's geoms (0,
            the background, and segments of no visible geom: false). Kept per scene
            composition (each scene geom's segment, object type and id) and target:
            the scene is rebuilt every frame but almost always the same, and the
            table costs ten times its key."""
            geoms = self._scene.geoms[: self._scene.ngeom]
            key = (
                tuple(np.asarray(geom_ids).tolist()),
                tuple((g.segid, g.objtype, g.objid) for g in geoms),
            )
            table = self._segment_tables.get(key)
            if table is None:
                visible = [g for g in geoms if g.segid != -1]
                geom = int(mujoco.mjtObj.mjOBJ_GEOM)
                table = np.zeros(self._scene.ngeom + 1, bool)
                table[np.array([g.segid + 1 for g in visible], np.int32)] = np.array(
                    [g.objtype == geom and g.objid in geom_ids for g in visible], bool
                )
                table.flags.writeable = False
                self._segment_tables[key] = table
            return table

        def close(self) -> None:
            if self._mjr_context:
                with self._gl_context.as_current():
                    self._mjr_context.free()
                    if self._segment_context is not None:
                        self._segment_context.free()
            self._mjr_context = None
            self._segment_context = None
            self._gl_context = None  # the shared context stays for the next pool

    return SharedContextRenderer


def segmentation_mask(seg: np.ndarray, geom_ids: np.ndarray) -> np.ndarray:
    """Observed mask from a MuJoCo segmentation render (H, W, 2: object id, type): pixels
    whose geom belongs to the target colony's body (target-instance segmentation; only
    visible pixels)."""
    import mujoco

    is_geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    return is_geom & np.isin(seg[..., 0], geom_ids)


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


def rest_to_rest(length: float, speed: float, accel: float, dt: float) -> np.ndarray:
    """Arc length at every tick of a rest-to-rest trapezoidal speed profile: cruise at
    `speed`, accelerate and brake at `accel` (triangular when too short to cruise)."""
    if length <= 1e-9:
        return np.zeros(1)
    v = min(speed, float(np.sqrt(length * accel)))
    ta = v / accel
    total = length / v + ta
    t = np.append(np.arange(0.0, total, dt), total)
    s = np.where(
        t < ta,
        0.5 * accel * t**2,
        np.where(t < total - ta, v * (t - 0.5 * ta), length - 0.5 * accel * (total - t) ** 2),
    )
    return np.clip(s, 0.0, length)


def _along(knots: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points at arc lengths `s` along the polyline `knots` (M, 3)."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    return np.stack([np.interp(s, cum, knots[:, j]) for j in range(3)], 1)


@dataclass
class ReferencePath:
    """Dense controller references at the control rate, indexed by the path parameter
    (ticks of the shaped nominal schedule); `i_prim` is the tick where the approach
    ends at rest on the primitive's first waypoint."""

    t: np.ndarray
    cam: np.ndarray
    veh: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    i_prim: int

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def reference_path(
    traj: Trajectory, cam_offset: np.ndarray, dt: float, shaping: dict[str, Any]
) -> ReferencePath:
    """The shaped reference of a trajectory (`sim.controller.reference`).

    The approach (start -> first waypoint) and the primitive (first -> last
    waypoint) are each flown rest to rest along their polyline: a trapezoidal
    speed profile at the mapper's speed (the segment's length over its nominal
    time) with acceleration `accel_mps2`, then a moving average over
    `accel_mps2 / jerk_mps3` seconds, which bounds the jerk and rounds the
    polyline's corners. Each segment is padded with rest so that the smoothing
    keeps it starting and ending at rest on its waypoints. A primitive without
    length (patch) holds its waypoint for its nominal time."""
    accel = float(shaping["accel_mps2"])
    n_j = max(1, int(round(accel / float(shaping["jerk_mps3"]) / dt)))
    rest = n_j // 2 + 1
    i_first = int(np.searchsorted(traj.times, traj.t_primitive - 1e-9))
    blocks = []
    for knots, t0, t1 in (
        (traj.cam_world[: i_first + 1], 0.0, traj.t_primitive),
        (traj.cam_world[i_first:], traj.t_primitive, traj.duration),
    ):
        length = float(np.sum(np.linalg.norm(np.diff(knots, axis=0), axis=1)))
        if length <= 1e-9:  # a hold: its nominal time at rest
            blocks.append(np.repeat(knots[:1], int(round((t1 - t0) / dt)) + 1, 0))
            continue
        s = rest_to_rest(length, length / (t1 - t0), accel, dt)
        s = np.concatenate([np.zeros(rest), s, np.full(rest, length)])
        blocks.append(_along(knots, s))
    cam = _smooth(np.concatenate(blocks), n_j)
    i_prim = len(blocks[0]) - 1
    t = dt * np.arange(len(cam))
    yaw = np.unwrap(look_yaw(cam, traj.look_at))
    veh = vehicle_from_camera(cam, yaw, cam_offset)
    vel = np.gradient(veh, dt, axis=0) if len(veh) > 1 else np.zeros_like(veh)
    acc = np.gradient(vel, dt, axis=0) if len(veh) > 1 else np.zeros_like(veh)
    yaw_rate = np.gradient(yaw, dt) if len(yaw) > 1 else np.zeros_like(yaw)
    return ReferencePath(t, cam, veh, vel, acc, yaw, yaw_rate, i_prim)


def hold_trajectory(start_cam: np.ndarray, look_at: np.ndarray, hold_s: float) -> Trajectory:
    rel = np.stack([start_cam, start_cam])
    return Trajectory("hold", np.array([0.0, hold_s]), rel, rel * 0, np.asarray(look_at), 0.0)


@dataclass
class Mission:
    """Outcome of one mission run (what the episode metadata reports)."""

    termination: str  # completed | timeout
    t_end_s: float
    t_primitive_start_s: float | None  # when the approach was accepted
    segments: list[dict[str, Any]]
    steps: int
    control_ticks: int
    saturated_ticks: int
    saturated_per_thruster: list[int]
    t_primitive_nominal_s: float  # the shaped reference's schedule (ReferencePath)
    nominal_duration_s: float
    # Ticks after the accepted approach with an integral component at its limit.
    integral_at_limit_ticks: int = 0
    hold_ticks: int = 0  # ticks after the accepted approach


@dataclass
class Hooks:
    """What differs between the simulator and the twin around one shared mission loop."""

    frame: Any  # frame(t, cmd_cam, nav_estimate, phase) at the camera rate
    actuate: Any = None  # actuate(u) -> (u, per-thruster gain): the twin's latency/gains


class PerfectNavigation:
    """The true state as the navigation estimate (benchmarks and tests of the
    controller; the episodes use `MocapNavigation`)."""

    def __init__(self, pool: PoolSim):
        self.pool = pool

    def prime(self, pos_true, rot_true) -> None:  # noqa: ARG002
        return None

    def due(self, t: float) -> bool:  # noqa: ARG002
        return False

    def estimate(self, t: float, omega_true: np.ndarray) -> Estimate:  # noqa: ARG002
        return Estimate(*self.pool.vehicle.state(self.pool.data))


def static_force(pool: PoolSim) -> np.ndarray:
    """Steady external force on the vehicle at rest where it is (world, N): weight,
    buoyancy, the tether's pull and the current's drag."""
    veh, d = pool.vehicle, pool.data
    qvel = np.array(d.qvel[veh.qvel : veh.qvel + 6])
    d.qvel[veh.qvel : veh.qvel + 6] = 0.0
    veh.apply_forces(d)
    d.qvel[veh.qvel : veh.qvel + 6] = qvel
    weight = pool.model.body_subtreemass[veh.body] * scene.GRAVITY
    return np.array(d.xfrc_applied[veh.body][:3]) - np.array([0.0, 0.0, weight])


def control_substeps(sim: dict[str, Any]) -> int:
    """Physics steps per control tick (`control_hz` at `timestep_s`, at least one)."""
    return max(1, int(round(1.0 / (sim["control_hz"] * sim["timestep_s"]))))


def run_mission(
    pool: PoolSim,
    traj: Trajectory,
    executed: str | None,
    nav: MocapNavigation,
    current: GaussMarkovCurrent,
    hooks: Hooks,
    controller_sim: dict[str, Any] | None = None,
) -> Mission:
    """Fly one primitive with waypoint acceptance and time budgets (`sim.mission`).

    The reference is driven by progress, not by a clock: the path parameter
    advances one control tick only while the navigation estimate is within
    `tracking_tolerance_m` of the reference, so a slow or lagging vehicle takes
    longer. The approach ends when the vehicle is within `acceptance_radius_m`
    and `heading_tolerance_deg` of the primitive's first waypoint; the primitive
    ends the same way at its last waypoint, then `episode.tail_s` of hold. Each
    segment has its time budget, `budget_factor` x its shaped nominal duration +
    `budget_margin_s`; running past it ends the episode with termination "timeout". A non-executable
    plan holds the start pose for `episode.idle_s`.
    `controller_sim` is the sim config the controller reads (the twin passes the
    nominal one); the plant is `pool`.
    """
    sim = pool.sim
    mis, ep = sim["mission"], sim["episode"]
    dt_phys = sim["timestep_s"]
    nsub = control_substeps(sim)
    dt = nsub * dt_phys
    n_cam = max(1, int(round(1.0 / (sim["camera"]["rate_hz"] * dt))))
    cam_offset = np.asarray(sim["camera"]["pos_m"], float)
    csim = controller_sim or sim
    path = reference_path(traj, cam_offset, dt, csim["controller"]["reference"])
    cam_ref, veh_ref, vel_ref, acc_ref = path.cam, path.veh, path.vel, path.acc
    yaw_ref, rate_ref = path.yaw, path.yaw_rate
    ctrl = WaypointController(csim, dt)
    veh, m, d = pool.vehicle, pool.model, pool.data
    i_end = len(veh_ref) - 1
    i_prim = path.i_prim
    # Whether the primitive moves the reference (orbit, survey; not a patch hover).
    prim_moves = bool(np.ptp(veh_ref[i_prim:], axis=0).max() > 1e-6)
    tol, acc_r = mis["tracking_tolerance_m"], mis["acceptance_radius_m"]
    head_tol = np.radians(mis["heading_tolerance_deg"])
    idle = executed is None
    # Budgets: budget_factor x the segment's shaped nominal duration + budget_margin_s.
    t_nom_prim = float(path.t[i_prim])
    budgets = {
        "approach": mis["budget_factor"] * t_nom_prim + mis["budget_margin_s"],
        "primitive": mis["budget_factor"] * (path.duration - t_nom_prim) + mis["budget_margin_s"],
    }
    budget = ep["idle_s"] if idle else budgets["approach"]
    segment = "idle" if idle else "approach"
    seg_start, i, k, steps = 0.0, 0, 0, 0
    hold_ticks = at_limit = 0
    was_waiting = False
    t_prim = t_done = None
    segments: list[dict[str, Any]] = []
    termination = "completed"
    nav.prime(np.array(d.qpos[veh.qpos : veh.qpos + 3]), veh.rotation(d))
    # The vehicle held its start pose before execution (as the navigation stream
    # had settled): its integral starts at the force that held it there.
    veh.current = current.v + current.mean
    ctrl.prime(static_force(pool), veh.rotation(d), veh.thrusters.curve)

    def distance(est, j: int) -> float:
        # np.linalg.norm of a 3-vector is sqrt(dot): the same sum on Python floats.
        dx, dy, dz = (est.pos - veh_ref[j]).tolist()
        return math.sqrt(dx * dx + dy * dy + dz * dz)

    def accepted(est, j: int) -> bool:
        yaw = np.arctan2(est.rot[1, 0], est.rot[0, 0])
        return bool(distance(est, j) <= acc_r and abs(wrap_angle(yaw_ref[j] - yaw)) <= head_tol)

    # The per-step calls, bound once (the loop runs every physics step).
    mj_step, apply_forces, due = pool.mj.mj_step, veh.apply_forces, nav.due
    qpos = d.qpos[veh.qpos : veh.qpos + 3]
    near_limit = [v - 1e-9 for v in ctrl.ilim.tolist()]  # ctrl.ilim - 1e-9

    while True:
        t = k * dt
        est = nav.estimate(t, veh.body_rates(d))
        if k % n_cam == 0:
            hooks.frame(t, cam_ref[i], est, segment)
        # Segment bookkeeping (on the navigation estimate, as on the vehicle).
        if segment == "idle" and t >= budget:
            segments.append(_segment("idle", 0.0, t, budget, "completed"))
            break
        # The integral is reset when a segment that moved the reference ends: what
        # it integrated was that motion's model error, not a steady disturbance.
        if segment == "approach" and i >= i_prim and accepted(est, i_prim):
            segments.append(_segment("approach", seg_start, t, budget, "completed"))
            segment, seg_start, t_prim = "primitive", t, t
            budget = budgets["primitive"]
            ctrl.reset()
            ctrl.hold()
        elif segment == "primitive" and i >= i_end and accepted(est, i_end):
            segments.append(_segment(executed, seg_start, t, budget, "completed"))
            segment, seg_start, t_done = "tail", t, t
            if prim_moves:
                ctrl.reset()
        if segment == "tail" and t - t_done >= ep["tail_s"]:
            break
        if segment in ("approach", "primitive") and t - seg_start > budget:
            name = "approach" if segment == "approach" else executed
            segments.append(_segment(name, seg_start, t, budget, "timeout"))
            if segment == "approach":
                segments.append(_segment(executed, None, None, budgets["primitive"],
                                         "not_started"))  # fmt: skip
            termination = "timeout"
            break
        # Progress: the reference waits for a vehicle outside the tracking tolerance.
        limit = i_prim if segment == "approach" else i_end
        ahead = not idle and segment != "tail" and i < limit
        moving = ahead and distance(est, i) <= tol
        ff = 1.0 if moving else 0.0
        ref = Reference(
            veh_ref[i], ff * vel_ref[i], ff * acc_ref[i], float(yaw_ref[i]), ff * float(rate_ref[i])
        )
        # While the reference waits for the vehicle the integral is frozen at its
        # station-keeping value: a stopped reference, like a segment's end.
        waiting = ahead and not moving
        if waiting and not was_waiting:
            ctrl.reset()
        was_waiting = waiting
        u = ctrl(est, ref, integrate=not waiting)
        if segment in ("primitive", "tail"):
            hold_ticks += 1
            at_limit += any(
                abs(v) >= lim for v, lim in zip(ctrl.integral.tolist(), near_limit, strict=True)
            )
        gain = 1.0
        if hooks.actuate is not None:
            u, gain = hooks.actuate(u)
        veh.thrusters.apply(d, u, gain)
        veh.current = current.step(dt)
        for _ in range(nsub):
            if due(steps * dt_phys):
                nav.sample(steps * dt_phys, np.array(qpos), veh.rotation(d))
            apply_forces(d)
            mj_step(m, d)
            steps += 1
        if moving:
            i += 1
        k += 1
    return Mission(
        termination=termination,
        t_end_s=float(k * dt),
        t_primitive_start_s=t_prim,
        segments=segments,
        steps=steps,
        control_ticks=k,
        saturated_ticks=int(ctrl.saturated_ticks),
        saturated_per_thruster=[int(v) for v in ctrl.saturated_per_thruster],
        t_primitive_nominal_s=float(path.t[i_prim]),
        nominal_duration_s=path.duration,
        integral_at_limit_ticks=int(at_limit),
        hold_ticks=int(hold_ticks),
    )


def _segment(name, t0, t1, budget, status) -> dict[str, Any]:
    r = lambda v: None if v is None else round(float(v), 6)  # noqa: E731
    return {"segment": name, "t_start_s": r(t0), "t_end_s": r(t1), "budget_s": float(budget),
            "status": status}  # fmt: skip


def disturbances(sim: dict[str, Any], seed: int, current_mean=None):
    """Seeded per-episode navigation noise and current, and the tether (`sim.navigation`,
    `sim.current`, `sim.tether`). The streams are independent of the start-pose draw."""
    colonies = scene.colony_spheres(sim)
    nav = MocapNavigation(sim["navigation"], np.random.default_rng([seed, 0x4E41]), colonies)
    cur = dict(sim["current"])
    if current_mean is not None:
        cur["mean_mps"] = current_mean
    current = GaussMarkovCurrent(cur, np.random.default_rng([seed, 0xC0]))
    return nav, current, Tether(sim["tether"], colonies)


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
    nav, current, tether = disturbances(sim, int(row["seed"]))
    pool.vehicle.tether = tether

    frames: list[dict[str, Any]] = []

    def on_frame(t, cmd, est, segment):
        frames.append(_log_frame(pool, tid, len(frames), t, cmd, est, segment))

    mission = run_mission(pool, traj, executed, nav, current, Hooks(frame=on_frame))

    df = pd.DataFrame(frames)
    t0 = mission.t_primitive_start_s
    df["post_transient"] = (
        False if t0 is None else (df["t"] >= t0 + ep["transient_s"]) & (df["phase"] != "idle")
    )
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
        "mapper_notes": list(traj.notes),
        "camera": {
            k: sim["camera"][k] for k in ("width", "height", "fovy_deg", "rate_hz", "tilt_deg")
        },
        **mission_meta(mission, traj, pool.sim),
    }
    return df, meta


def mission_meta(mission: Mission, traj: Trajectory, sim: dict[str, Any]) -> dict[str, Any]:
    """Metadata of a mission run, shared by the simulator and the twin."""
    ticks = max(1, mission.control_ticks)
    return {
        "termination": mission.termination,
        "t_end_s": mission.t_end_s,
        "duration_s": mission.t_end_s,
        "t_primitive_s": mission.t_primitive_start_s,
        "t_primitive_nominal_s": mission.t_primitive_nominal_s,
        "nominal_duration_s": mission.nominal_duration_s,
        "segments": mission.segments,
        "thruster_saturation": {
            "ticks": mission.saturated_ticks,
            "fraction": mission.saturated_ticks / ticks,
            "per_thruster": mission.saturated_per_thruster,
        },
        "integral_at_limit": {
            "ticks": mission.integral_at_limit_ticks,
            "fraction": mission.integral_at_limit_ticks / max(1, mission.hold_ticks),
        },
        "sim_time_s": float(mission.steps * sim["timestep_s"]),
        "physics_steps": int(mission.steps),
    }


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


def _log_frame(pool, tid, index, t, cmd, est, segment) -> dict[str, Any]:
    pos, xmat = pool.camera_pose()
    quat = geometry.mat_to_quat(xmat)
    info = pool.targets[tid]
    obs = pool.observed_mask(tid)
    ref = pool.reference_mask(tid)
    vpos, vrot, _, _ = pool.vehicle.state(pool.data)
    phase = segment if segment in ("approach", "idle", "tail") else "primitive"
    return {
        "frame": index,
        "t": t,
        "valid": True,
        "invalid_reason": None,
        "post_transient": False,  # set once the primitive's start is known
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
        "nav_x": est.pos[0], "nav_y": est.pos[1], "nav_z": est.pos[2],
        "nav_yaw_deg": float(np.degrees(np.arctan2(est.rot[1, 0], est.rot[0, 0]))),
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
