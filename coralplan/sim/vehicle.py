"""Vehicle physics beyond MuJoCo's own, and the waypoint controller.

- Buoyancy (`apply_buoyancy`): neither MuJoCo fluid model adds it. A force of
  `buoyancy_ratio * m * g` upwards acts at the centre of buoyancy, which sits
  `cob_above_com_m` above the centre of mass; as a wrench at the centre of mass
  (what `xfrc_applied` takes) that is the force plus the restoring torque
  `(r_cob - r_com) x F`, which rights the vehicle in roll and pitch.
- Thrust allocation (`Allocator`): the 6x8 matrix B maps the eight thruster
  forces to the body wrench [F; tau]; the Moore-Penrose pseudo-inverse gives
  the minimum-norm thrusts for a desired wrench, clipped to the thruster limits.
- `WaypointController`: position PID (with velocity, acceleration and
  quadratic-drag feed-forward, the drag coefficients identified once by probing
  the fluid model like a tow test, and an anti-windup bound on the integral) and attitude PD in
  yaw, roll and pitch, with known net weight compensated. Gains come from a
  closed-loop natural frequency and damping ratio on the rigid-body mass and
  inertia (`config.sim.controller`), not from fitting any outcome.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coralplan.scoring.geometry import quat_to_mat
from coralplan.sim.scene import GRAVITY, VEHICLE, thrusters


def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class Allocator:
    """Pseudo-inverse thrust allocation for the eight-thruster layout."""

    def __init__(self, vehicle: dict[str, Any]):
        ts = thrusters(vehicle)
        self.names = [t.name for t in ts]
        self.matrix = np.stack([np.concatenate([t.axis, np.cross(t.pos, t.axis)]) for t in ts], 1)
        if np.linalg.matrix_rank(self.matrix) < 6:
            raise ValueError("thruster layout cannot produce every body wrench (rank < 6)")
        self.pinv = np.linalg.pinv(self.matrix)
        self.lo, self.hi = (float(v) for v in vehicle["thrust_limits_n"])

    def __call__(self, wrench_body: np.ndarray) -> np.ndarray:
        return np.clip(self.pinv @ wrench_body, self.lo, self.hi)


@dataclass
class Vehicle:
    """Handles into a compiled pool model for the vehicle body."""

    model: Any
    cfg: dict[str, Any]
    body: int = field(init=False)
    qpos: int = field(init=False)
    qvel: int = field(init=False)
    actuators: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.body = self.model.body(VEHICLE).id
        joint = self.model.joint(f"{VEHICLE}_free")
        self.qpos = int(joint.qposadr[0])
        self.qvel = int(joint.dofadr[0])
        self.actuators = np.array([self.model.actuator(t.name).id for t in thrusters(self.cfg)])
        self.mass = float(self.model.body_mass[self.body])
        self.inertia = np.array(self.model.body_inertia[self.body])
        self.drag = self._identify_drag()

    def _identify_drag(self, speed: float = 0.3) -> np.ndarray:
        """Quadratic drag coefficients (N s^2/m^2) along the body axes, identified by
        probing the fluid model once at `speed` in still water (as a tow test would)."""
        import mujoco

        data = mujoco.MjData(self.model)
        wind = np.array(self.model.opt.wind)
        self.model.opt.wind[:] = 0
        coef = np.zeros(3)
        try:
            for axis in range(3):
                data.qpos[self.qpos + 3 : self.qpos + 7] = [1, 0, 0, 0]
                data.qvel[:] = 0
                data.qvel[self.qvel + axis] = speed
                mujoco.mj_forward(self.model, data)
                coef[axis] = -data.qfrc_passive[self.qvel + axis] / speed**2
        finally:
            self.model.opt.wind[:] = wind
        return np.maximum(coef, 0.0)

    def set_pose(self, data, pos: np.ndarray, yaw: float) -> None:
        data.qpos[self.qpos : self.qpos + 3] = pos
        data.qpos[self.qpos + 3 : self.qpos + 7] = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        data.qvel[self.qvel : self.qvel + 6] = 0

    def state(self, data) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(position, rotation matrix body->world, linear velocity world, angular velocity body)."""
        pos = np.array(data.qpos[self.qpos : self.qpos + 3])
        rot = quat_to_mat(np.array(data.qpos[self.qpos + 3 : self.qpos + 7]))
        # Free joint: linear velocity in the world frame, angular in the body frame.
        vel = np.array(data.qvel[self.qvel : self.qvel + 3])
        omega = np.array(data.qvel[self.qvel + 3 : self.qvel + 6])
        return pos, rot, vel, omega

    def apply_buoyancy(self, data) -> None:
        force = np.array([0.0, 0.0, self.cfg["buoyancy_ratio"] * self.mass * GRAVITY])
        rot = np.array(data.xmat[self.body]).reshape(3, 3)
        lever = rot @ np.array([0.0, 0.0, self.cfg["cob_above_com_m"]])
        data.xfrc_applied[self.body, :3] = force
        data.xfrc_applied[self.body, 3:] = np.cross(lever, force)

    @property
    def net_weight(self) -> float:
        """Weight minus buoyancy (N, positive = sinks)."""
        return (1.0 - self.cfg["buoyancy_ratio"]) * self.mass * GRAVITY


@dataclass
class Reference:
    """Desired vehicle state at one instant (world frame)."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    yaw: float
    yaw_rate: float = 0.0


class WaypointController:
    def __init__(self, vehicle: Vehicle, ctrl: dict[str, Any], dt: float):
        self.vehicle = vehicle
        self.alloc = Allocator(vehicle.cfg)
        self.dt = dt
        m, inertia = vehicle.mass, vehicle.inertia
        w, wa, z = ctrl["omega_pos"], ctrl["omega_att"], ctrl["zeta"]
        self.kp = m * w * w
        self.kd = 2 * z * w * m
        self.ki = self.kp * ctrl["ki_pos"]
        self.ilim = ctrl["integral_limit_m"]
        self.kp_att = inertia * wa * wa
        self.kd_att = 2 * z * wa * inertia
        self.integral = np.zeros(3)

    def __call__(self, data, ref: Reference) -> np.ndarray:
        veh = self.vehicle
        pos, rot, vel, omega = veh.state(data)
        err = ref.pos - pos
        self.integral = np.clip(self.integral + err * self.dt, -self.ilim, self.ilim)
        force_w = (
            veh.mass * ref.acc
            + self.kp * err
            + self.kd * (ref.vel - vel)
            + self.ki * self.integral
            + np.array([0.0, 0.0, veh.net_weight])
        )
        # Attitude: yaw to the reference, roll and pitch to level (ZYX Euler).
        yaw = np.arctan2(rot[1, 0], rot[0, 0])
        pitch = -np.arcsin(np.clip(rot[2, 0], -1, 1))
        roll = np.arctan2(rot[2, 1], rot[2, 2])
        att_err = np.array([-roll, -pitch, wrap_angle(ref.yaw - yaw)])
        rate_ref = rot.T @ np.array([0.0, 0.0, ref.yaw_rate])
        torque_b = self.kp_att * att_err + self.kd_att * (rate_ref - omega)
        # Drag feed-forward on the reference velocity; a current is unknown to the
        # controller and left to the integral term.
        v_body = rot.T @ ref.vel
        force_b = rot.T @ force_w + veh.drag * np.abs(v_body) * v_body
        wrench = np.concatenate([force_b, torque_b])
        thrust = self.alloc(wrench)
        data.ctrl[veh.actuators] = thrust
        return thrust
