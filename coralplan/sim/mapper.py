"""The shared motion interface: an inspection primitive -> target-relative waypoints.

Used by the simulator (target-reference pose from the scene state) and by the
hardware stage (target-reference pose from motion capture); nothing here
depends on MuJoCo.

Waypoints are positions of the camera's optical centre, first built in the
target frame (origin at the target reference point, z up, x along the target's
own x axis), then instantiated in the world with the target-reference pose.
Along every primitive the vehicle yaws so that the camera looks at the target
reference point; the fixed downward camera tilt sets the elevation of the
standoff waypoints, so the target stays on the optical axis.

- orbit: a circular standoff arc at `orbit.standoff_m` (camera-to-target
  distance) sweeping `orbit.arc_deg` of target-relative azimuth from the start
  azimuth, counter-clockwise unless the clockwise sweep is longer once walls
  and other colonies are respected.
- patch: a hover at `patch.standoff_m` (0.30 m) for `patch.hold_s`, on the start
  azimuth.
- survey: a straight transect of `survey.length_m` along the commanded axis
  (target frame), offset `survey.lateral_offset_m` sideways (towards the start
  pose) and `survey.height_m` above the reference point, centred on the target
  where the pool allows.

Walls and colonies: the vehicle centre must stay `wall_margin_m` inside the
walls and above the floor, and its bounding sphere `colony_clearance_m` away
from every other colony's bounding sphere. An orbit arc is cut at the first
violating waypoint; a survey transect is shifted along its axis to fit and only
shortened when no shift fits; a patch hover or standoff whose vehicle would hit
the floor is raised (steeper elevation) at the same camera-to-target distance.
`Trajectory.notes` records every such adaptation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coralplan.scoring.geometry import quat_to_mat

SUPPORTED = ("orbit", "patch", "survey")


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the world frame: position (m) and quaternion (w, x, y, z)."""

    pos: np.ndarray
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))

    @property
    def rot(self) -> np.ndarray:
        return quat_to_mat(self.quat)

    def to_world(self, rel: np.ndarray) -> np.ndarray:
        return np.asarray(rel, float) @ self.rot.T + np.asarray(self.pos, float)

    def to_local(self, world: np.ndarray) -> np.ndarray:
        return (np.asarray(world, float) - np.asarray(self.pos, float)) @ self.rot


@dataclass(frozen=True)
class Obstacle:
    """Another colony: a bounding sphere about its reference point (world frame)."""

    centre: np.ndarray
    radius: float


@dataclass(frozen=True)
class Workspace:
    """Where the vehicle centre may go: an axis-aligned box and sphere obstacles."""

    lo: np.ndarray  # (3,) lower bounds of the vehicle centre
    hi: np.ndarray  # (3,) upper bounds
    obstacles: tuple[Obstacle, ...] = ()
    vehicle_radius: float = 0.0
    clearance: float = 0.0

    def feasible(self, vehicle_pos: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(vehicle_pos)
        ok = np.all((p >= self.lo) & (p <= self.hi), axis=1)
        for obs in self.obstacles:
            gap = np.linalg.norm(p - obs.centre, axis=1) - obs.radius - self.vehicle_radius
            ok &= gap >= self.clearance
        return ok


@dataclass
class Trajectory:
    """Timed camera waypoints of one primitive, plus what scoring needs.

    `times[0] == 0` is the start pose; `t_primitive` is when the first
    waypoint of the primitive proper is reached (the end of the approach).
    """

    primitive: str
    times: np.ndarray  # (N,)
    cam_world: np.ndarray  # (N, 3) camera optical-centre waypoints, world frame
    cam_target: np.ndarray  # (N, 3) the same in the target frame
    look_at: np.ndarray  # (3,) target reference point, world frame
    t_primitive: float
    survey_axis: np.ndarray | None = None  # target frame, unit, survey only
    notes: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def look_yaw(cam: np.ndarray, target: np.ndarray) -> np.ndarray:
    d = np.asarray(target, float) - np.atleast_2d(cam)
    return np.arctan2(d[:, 1], d[:, 0])


def vehicle_from_camera(cam: np.ndarray, yaw: np.ndarray, cam_offset: np.ndarray) -> np.ndarray:
    """Vehicle centre for camera positions `cam` (N, 3) at headings `yaw` (level attitude)."""
    cam = np.atleast_2d(cam)
    c, s = np.cos(yaw), np.sin(yaw)
    off = np.stack(
        [c * cam_offset[0] - s * cam_offset[1], s * cam_offset[0] + c * cam_offset[1]], 1
    )
    return cam - np.concatenate([off, np.full((len(cam), 1), cam_offset[2])], 1)


class Mapper:
    """Instantiate primitives for one vehicle/camera in one workspace.

    `params` is `config.sim.mapper`; `camera_pos` the optical centre in the
    vehicle body frame and `camera_tilt_deg` its fixed downward tilt.
    """

    def __init__(
        self,
        params: dict[str, Any],
        camera_pos: np.ndarray,
        camera_tilt_deg: float,
        workspace: Workspace,
    ):
        self.p = params
        self.cam_offset = np.asarray(camera_pos, float)
        self.tilt = np.radians(camera_tilt_deg)
        self.ws = workspace

    # ----------------------------------------------------------------- checks
    def _vehicle_ok(self, cam_world: np.ndarray, look_at: np.ndarray) -> np.ndarray:
        cam_world = np.atleast_2d(cam_world)
        veh = vehicle_from_camera(cam_world, look_yaw(cam_world, look_at), self.cam_offset)
        return self.ws.feasible(veh)

    def _elevation(self, target: Pose, standoff: float, notes: list[str]) -> float:
        """The tilt, raised when the vehicle would otherwise sit below its floor bound."""
        z_min = self.ws.lo[2] + self.cam_offset[2]
        need = (z_min - target.pos[2]) / standoff
        if need > np.sin(self.tilt):
            elev = float(np.arcsin(min(need, 1.0)))
            notes.append(f"elevation raised to {np.degrees(elev):.1f} deg to clear the floor")
            return elev
        return float(self.tilt)

    # ------------------------------------------------------------- primitives
    def plan(self, primitive: str, target: Pose, start_cam: np.ndarray) -> Trajectory:
        """Trajectory of `primitive` for a target at pose `target` from camera at `start_cam`."""
        if primitive not in SUPPORTED:
            raise ValueError(f"primitive {primitive!r} has no motion; supported: {SUPPORTED}")
        start_rel = target.to_local(start_cam)
        notes: list[str] = []
        axis = None
        if primitive == "orbit":
            rel, speed = self._orbit(target, start_rel, notes), self.p["orbit"]["speed_mps"]
        elif primitive == "patch":
            rel, speed = self._patch(target, start_rel, notes), None
        else:
            rel, axis = self._survey(target, start_rel, notes)
            speed = self.p["survey"]["speed_mps"]
        # Approach: straight from the start to the first waypoint.
        approach = float(np.linalg.norm(rel[0] - start_rel)) / self.p["approach_speed_mps"]
        if speed is None:  # patch: hover at one waypoint
            rel = np.stack([rel[0], rel[0]])
            seg = np.array([self.p["patch"]["hold_s"]])
        else:
            seg = np.linalg.norm(np.diff(rel, axis=0), axis=1) / speed
        times = np.concatenate([[0.0, approach], approach + np.cumsum(seg)])
        rel = np.concatenate([start_rel[None], rel])
        return Trajectory(
            primitive=primitive,
            times=times,
            cam_world=target.to_world(rel),
            cam_target=rel,
            look_at=np.asarray(target.pos, float),
            t_primitive=approach,
            survey_axis=axis,
            notes=notes,
        )

    def _orbit(self, target: Pose, start_rel: np.ndarray, notes: list[str]) -> np.ndarray:
        o = self.p["orbit"]
        d = o["standoff_m"]
        elev = self._elevation(target, d, notes)
        phi0 = float(np.arctan2(start_rel[1], start_rel[0]))
        n = max(1, int(np.ceil(o["arc_deg"] / o["waypoint_step_deg"])))
        sweep = np.radians(o["arc_deg"]) * np.arange(n + 1) / n
        best = None
        for sign in (1.0, -1.0):  # counter-clockwise first: it wins ties
            phi = phi0 + sign * sweep
            rel = d * np.stack(
                [
                    np.cos(elev) * np.cos(phi),
                    np.cos(elev) * np.sin(phi),
                    np.full_like(phi, np.sin(elev)),
                ],
                1,
            )
            ok = self._vehicle_ok(target.to_world(rel), target.pos)
            keep = int(np.argmin(ok)) if not ok.all() else len(ok)
            if best is None or keep > best[0]:
                best = (keep, rel, sign)
        keep, rel, sign = best
        if keep < 2:
            notes.append("orbit: no feasible arc from the start azimuth; hover at the start")
            return rel[:1]
        if keep < len(rel):
            notes.append(
                f"orbit arc cut to {np.degrees(sweep[keep - 1]):.0f} deg by walls/colonies"
            )
        if sign < 0:
            notes.append("orbit runs clockwise (longer feasible sweep)")
        return rel[:keep]

    def _patch(self, target: Pose, start_rel: np.ndarray, notes: list[str]) -> np.ndarray:
        d = self.p["patch"]["standoff_m"]
        elev = self._elevation(target, d, notes)
        phi = float(np.arctan2(start_rel[1], start_rel[0]))
        rel = d * np.array([[np.cos(elev) * np.cos(phi), np.cos(elev) * np.sin(phi), np.sin(elev)]])
        if not self._vehicle_ok(target.to_world(rel), target.pos).all():
            notes.append(
                "patch hover pose violates walls/colonies; kept (the colony is the target)"
            )
        return rel

    def _survey(
        self, target: Pose, start_rel: np.ndarray, notes: list[str]
    ) -> tuple[np.ndarray, np.ndarray]:
        s = self.p["survey"]
        axis = np.array([s["axis"][0], s["axis"][1], 0.0])
        if np.linalg.norm(axis) == 0:
            raise ValueError("config key 'sim.mapper.survey.axis' has no horizontal component")
        axis /= np.linalg.norm(axis)
        side = np.array([-axis[1], axis[0], 0.0])
        if side @ start_rel < 0:  # offset towards the start pose
            side = -side
        base = side * s["lateral_offset_m"] + np.array([0, 0, s["height_m"]])
        length, step = s["length_m"], s["waypoint_step_m"]
        # Feasibility of the infinite line, sampled every centimetre.
        reach = 2 * length
        grid = np.arange(-reach, reach + 1e-9, 0.01)
        ok = self._vehicle_ok(target.to_world(base + grid[:, None] * axis), target.pos)
        lo, hi = _best_window(grid, ok, length)
        if hi - lo < length - 1e-6:
            notes.append(f"survey shortened to {hi - lo:.2f} m by walls/colonies")
        elif abs(lo + length / 2) > 1e-6:
            notes.append(f"survey shifted by {lo + length / 2:+.2f} m along its axis to fit")
        n = max(1, int(np.ceil((hi - lo) / step)))
        pos = np.linspace(lo, hi, n + 1)
        # Start at the end nearer the start pose.
        if abs(pos[-1] - start_rel @ axis) < abs(pos[0] - start_rel @ axis):
            pos = pos[::-1]
        return base + pos[:, None] * axis, axis


def _best_window(grid: np.ndarray, ok: np.ndarray, length: float) -> tuple[float, float]:
    """The feasible window of `length` closest to centred on 0, else the longest run."""
    runs = []
    i = 0
    while i < len(ok):
        if ok[i]:
            j = i
            while j + 1 < len(ok) and ok[j + 1]:
                j += 1
            runs.append((grid[i], grid[j]))
            i = j + 1
        else:
            i += 1
    if not runs:
        return 0.0, 0.0
    best = None
    for a, b in runs:
        if b - a >= length - 1e-9:
            lo = float(np.clip(-length / 2, a, b - length))
            cost = abs(lo + length / 2)
            if best is None or cost < best[0]:
                best = (cost, lo, lo + length)
    if best is not None:
        return best[1], best[2]
    a, b = max(runs, key=lambda r: r[1] - r[0])
    return float(a), float(b)


def workspace_from_config(sim: dict[str, Any], target_id: str, colonies: dict) -> Workspace:
    """The pool workspace for episodes on `target_id`: walls, floor, other colonies.

    `colonies` maps target id -> (reference point in world (3,), bounding radius).
    """
    pool, veh, mp = sim["pool"], sim["vehicle"], sim["mapper"]
    half = np.asarray(veh["size_m"], float) / 2
    margin = mp["wall_margin_m"]
    lo = np.array([-pool["length_m"] / 2 + margin, -pool["width_m"] / 2 + margin, half[2] + 0.05])
    hi = np.array(
        [pool["length_m"] / 2 - margin, pool["width_m"] / 2 - margin, pool["depth_m"] - half[2]]
    )
    obstacles = tuple(
        Obstacle(np.asarray(c, float), float(r))
        for tid, (c, r) in colonies.items()
        if tid != target_id
    )
    return Workspace(lo, hi, obstacles, float(np.linalg.norm(half)), mp["colony_clearance_m"])
