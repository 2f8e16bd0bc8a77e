"""The BlueROV2 Heavy plant, its T200 thrusters, the disturbances and the controller.

Plant (`Vehicle`, parameters in `config.sim.vehicle`, sources in docs/vehicle_model.md):
- rigid body: mass and diagonal inertia on slide x / slide y / slide z + ball
  joints (a free joint ignores armature in MuJoCo 4). Added mass is Fossen's
  diagonal M_A in the body frame: the ball's armature holds the added inertia
  (its DOFs are body axes); the translational added masses (surge and sway kept
  apart) are the armature of three fixed tendons over the world slides whose
  coefficients are the body axes in world components, rewritten every step, so
  MuJoCo's mass matrix holds R diag(X, Y, Z) R^T.
- hydrodynamics (`Vehicle.apply_forces`, every physics step, through
  `xfrc_applied`): linear plus quadratic damping per body axis on the velocity
  relative to the water, `-(D_l + D_q |nu_r|) nu_r`; the added-mass
  Coriolis/centripetal force `-C_A(nu_r) nu_r` (Fossen 2011, eq. 6.43 for a
  diagonal M_A; this includes the Munk moment) plus `M_A (omega x v_r)`, the
  rate of the rotating world-frame added mass that MuJoCo does not know about
  (its tendon coefficients change outside its equations); buoyancy `rho g V`
  at the centre of buoyancy `cob_above_com_m` above the centre of mass
  (restoring roll/pitch torque); the tether wrench. MuJoCo's own fluid model is off
  (density and viscosity 0 in the scene), so the damping is the published model.
- thrusters (`Thrusters`): normalised command u in [-1, 1] -> PWM 1500 + 400 u ->
  thrust by the T200 curve at 12 V (`scene.T200Curve`: hard deadband near 1500 us,
  then a soft rise), then a first-order lag `thruster_tau_s` (MuJoCo `filterexact`).

Disturbances: `GaussMarkovCurrent` (seeded per episode) and `Tether` (a
hand-tended cable of a paid-out length from its deck anchor to an attachment
point off the centre of mass: the tender's pull, a stop when the length runs
out, drag that grows with the paid-out length, and snags on colonies).

Controller (`WaypointController`): position PID per world axis with
conditional integration (a force-limited integral that stops growing while a
thruster saturates, is frozen while the reference waits and returns to its
station-keeping value when a moving segment ends) and velocity, acceleration and
drag feed-forward, plus attitude PD, acting on a navigation estimate
(`coralplan.sim.navigation`), with its own NOMINAL model (`config.sim.controller.
nominal`): the published rigid and added mass and drag, rounded, a neutral trim
and a linear thrust map. Gains by pole placement on that model from a bandwidth
and damping ratio (`design_gains`; the rule is in docs/vehicle_model.md).
Desired thrusts become commands through the nominal linear thrust map (deadband
offset, published maximum thrust), clipped to [-1, 1]; clipped ticks are
counted (saturation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coralplan.scoring.geometry import quat_to_mat
from coralplan.sim.scene import (
    ADDED_MASS_TENDONS,
    GRAVITY,
    VEHICLE,
    WATER_DENSITY,
    T200Curve,
    thrusters,
)


def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def euler_zyx(rot) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a body->world rotation matrix (array or nested rows)."""
    (r00, _, _), (r10, _, _), (r20, r21, r22) = rot.tolist() if hasattr(rot, "tolist") else rot
    # numpy's arctan2/arcsin on the scalars (not math's: the same bits as ever);
    # min/max is np.clip on a float.
    yaw = float(np.arctan2(r10, r00))
    pitch = float(-np.arcsin(min(max(r20, -1.0), 1.0)))
    roll = float(np.arctan2(r21, r22))
    return roll, pitch, yaw


# ---------------------------------------------------------------- thrusters


class Allocator:
    """Pseudo-inverse thrust allocation for the eight-thruster layout (unclipped)."""

    def __init__(self, vehicle: Mapping[str, Any]):
        ts = thrusters(vehicle)
        self.names = [t.name for t in ts]
        self.matrix = np.stack([np.concatenate([t.axis, np.cross(t.pos, t.axis)]) for t in ts], 1)
        if np.linalg.matrix_rank(self.matrix) < 6:
            raise ValueError("thruster layout cannot produce every body wrench (rank < 6)")
        self.pinv = np.linalg.pinv(self.matrix)

    def __call__(self, wrench_body: np.ndarray) -> np.ndarray:
        return self.pinv @ wrench_body


class Thrusters:
    """The plant's eight T200s: command -> thrust target of the lagged actuators."""

    def __init__(self, model, vehicle: Mapping[str, Any]):
        self.ids = np.array([model.actuator(t.name).id for t in thrusters(vehicle)])
        self.act = np.asarray(model.actuator_actadr[self.ids])
        self.curve = T200Curve(vehicle["supply_voltage_v"])

    def apply(self, data, u: np.ndarray, gain: np.ndarray | float = 1.0) -> np.ndarray:
        thrust = self.curve(u) * gain
        data.ctrl[self.ids] = thrust
        return thrust

    def thrust(self, data) -> np.ndarray:
        """Delivered thrust now (the lag's state)."""
        return np.array(data.act[self.act])


# ------------------------------------------------------------- disturbances


class GaussMarkovCurrent:
    """Horizontal current: mean + first-order Gauss-Markov per axis (UUV Simulator law)
    v <- (1 - dt mu) v + noise_amp U(-1/2, 1/2), each axis clamped to +-limit_mps."""

    def __init__(self, params: Mapping[str, Any], rng: np.random.Generator):
        self.mean = np.asarray(params["mean_mps"], float)
        self.mu = float(params["mu_per_s"])
        self.amp = float(params["noise_amp_mps"])
        self.limit = float(params["limit_mps"])
        self.rng = rng
        self.v = np.zeros(3)

    def step(self, dt: float) -> np.ndarray:
        # Python floats, elementwise as the array law (the same bits, a tenth the cost).
        nx, ny, _ = self.rng.random(3).tolist()
        a, lim, decay = self.amp, self.limit, 1.0 - dt * self.mu
        vx, vy, vz = self.v.tolist()
        v = [
            min(max(decay * vx + a * (nx - 0.5), -lim), lim),
            min(max(decay * vy + a * (ny - 0.5), -lim), lim),
            min(max(decay * vz + 0.0, -lim), lim),
        ]
        self.v = np.array(v)
        mx, my, mz = self.mean.tolist()
        return np.array([mx + v[0], my + v[1], mz + v[2]])


class Tether:
    """The hand-tended tether's wrench on the vehicle (world frame, about the centre of
    mass), quasi-static (docs/vehicle_model.md, "Tether").

    The line runs straight from the deck `anchor_m` to the attachment point
    `attachment_m` (body frame, off the centre of mass, so the wrench has a
    moment), held by the tender's constant pull `pull_n` (an ASSUMPTION). Colony
    contact: if the straight line passes through a colony's bounding sphere it
    rests on that sphere (a frictionless point contact at the sphere's surface
    nearest the line, the colony closest to the vehicle), and the tension at the
    vehicle points to that contact instead of the anchor. When the path (through
    the contact) is longer than the paid-out `length_m` the line is taut: a stop
    of stiffness `stop_stiffness_n_per_m` adds to the tension (zero while slack).
    Drag: the paid-out length moves with a speed rising linearly from the anchor
    (still) to the vehicle, normal to the line, per metre 0.5 rho Cd d |v_n| v_n;
    the vehicle takes its moment-balance share about the anchor, a quarter of
    0.5 rho Cd d L |v_n| v_n with v_n the attachment point's velocity relative to
    the water normal to the line at the vehicle.
    """

    def __init__(self, params: Mapping[str, Any], colonies=()):
        self.anchor = [float(v) for v in params["anchor_m"]]
        self.attach = [float(v) for v in params["attachment_m"]]
        self.pull = float(params["pull_n"])
        self.length = float(params["length_m"])
        self.stiffness = float(params["stop_stiffness_n_per_m"])
        self.drag_per_m = 0.5 * WATER_DENSITY * params["drag_coefficient"] * params["diameter_m"]
        self.enabled = bool(params["enabled"])
        # Colonies' bounding spheres: (cx, cy, cz, r).
        self.colonies = [(*map(float, c), float(r)) for c, r in colonies]
        # A line with both ends above every sphere's top misses them all (exact).
        self.top = max((c[2] + c[3] for c in self.colonies), default=-math.inf)
        self.last: dict[str, float] = {}

    def _contact(self, p, a):
        """The colony contact point of the line p -> a nearest p, or None."""
        dx, dy, dz = a[0] - p[0], a[1] - p[1], a[2] - p[2]
        dd = dx * dx + dy * dy + dz * dz
        best = None
        for cx, cy, cz, r in self.colonies:
            s = 0.0 if dd < 1e-12 else ((cx - p[0]) * dx + (cy - p[1]) * dy + (cz - p[2]) * dz) / dd
            s = min(1.0, max(0.0, s))
            qx, qy, qz = p[0] + s * dx - cx, p[1] + s * dy - cy, p[2] + s * dz - cz
            dist = math.sqrt(qx * qx + qy * qy + qz * qz)
            if dist < r and (best is None or s < best[0]):
                if dist < 1e-9:  # the line through the centre: over the top
                    qx, qy, qz, dist = 0.0, 0.0, 1.0, 1.0
                best = (s, (cx + r * qx / dist, cy + r * qy / dist, cz + r * qz / dist))
        return None if best is None else best[1]

    def wrench(self, pos, rot, vel_rel, omega) -> tuple[list[float], list[float]]:
        """(force, torque) in the world frame about the centre of mass, for the vehicle
        at `pos` with rotation `rot` (3x3 nested, body -> world), its water-relative
        velocity `vel_rel` (world) and body rates `omega`."""
        b = self.attach
        # Attachment point offset in the world frame, r = R b.
        rx = rot[0][0] * b[0] + rot[0][1] * b[1] + rot[0][2] * b[2]
        ry = rot[1][0] * b[0] + rot[1][1] * b[1] + rot[1][2] * b[2]
        rz = rot[2][0] * b[0] + rot[2][1] * b[1] + rot[2][2] * b[2]
        p = (pos[0] + rx, pos[1] + ry, pos[2] + rz)
        a = self.anchor
        k = self._contact(p, a) if min(p[2], a[2]) <= self.top else None
        via = a if k is None else k
        ux, uy, uz = via[0] - p[0], via[1] - p[1], via[2] - p[2]
        first = math.sqrt(ux * ux + uy * uy + uz * uz)
        path = first
        if k is not None:
            path += math.sqrt(sum((a[i] - k[i]) ** 2 for i in range(3)))
        if first < 1e-9:
            self.last = {"path_m": path, "tension_n": 0.0, "snag": float(k is not None)}
            return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        ux, uy, uz = ux / first, uy / first, uz / first
        tension = self.pull + (self.stiffness * (path - self.length) if path > self.length else 0.0)
        # Attachment velocity: v + omega_world x r (omega_world = R omega).
        wx = rot[0][0] * omega[0] + rot[0][1] * omega[1] + rot[0][2] * omega[2]
        wy = rot[1][0] * omega[0] + rot[1][1] * omega[1] + rot[1][2] * omega[2]
        wz = rot[2][0] * omega[0] + rot[2][1] * omega[1] + rot[2][2] * omega[2]
        vx = vel_rel[0] + wy * rz - wz * ry
        vy = vel_rel[1] + wz * rx - wx * rz
        vz = vel_rel[2] + wx * ry - wy * rx
        along = vx * ux + vy * uy + vz * uz
        nx, ny, nz = vx - along * ux, vy - along * uy, vz - along * uz
        c = -0.25 * self.drag_per_m * self.length * math.sqrt(nx * nx + ny * ny + nz * nz)
        fx, fy, fz = tension * ux + c * nx, tension * uy + c * ny, tension * uz + c * nz
        self.last = {"path_m": path, "tension_n": tension, "snag": float(k is not None)}
        return [fx, fy, fz], [ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx]

    def force(self, pos: np.ndarray, vel_rel: np.ndarray) -> np.ndarray:
        """The force alone, for the vehicle level at `pos` and not rotating."""
        f, _ = self.wrench(pos, np.eye(3).tolist(), vel_rel, (0.0, 0.0, 0.0))
        return np.array(f)


# --------------------------------------------------------------------- plant


@dataclass
class Vehicle:
    """Handles into a compiled pool model for the vehicle body, and its hydrodynamics."""

    model: Any
    cfg: Mapping[str, Any]
    body: int = field(init=False)
    qpos: int = field(init=False)
    qvel: int = field(init=False)

    def __post_init__(self) -> None:
        self.body = self.model.body(VEHICLE).id
        first, ball = self.model.joint(f"{VEHICLE}_x"), self.model.joint(f"{VEHICLE}_rot")
        self.qpos = int(first.qposadr[0])
        self.qvel = int(first.dofadr[0])
        if int(ball.qposadr[0]) != self.qpos + 3 or int(ball.dofadr[0]) != self.qvel + 3:
            raise ValueError("vehicle joints must be slide x, y, z then the ball, in order")
        c = self.cfg
        added = [float(v) for v in c["added_mass"]]
        # Translational added mass on the body-axis tendons, none on the world slides;
        # the ball's DOFs are body axes and take the added inertia directly.
        tendons = [self.model.tendon(name).id for name in ADDED_MASS_TENDONS]
        adr = [int(self.model.tendon_adr[t]) for t in tendons]
        if adr != [adr[0] + 3 * i for i in range(3)] or any(
            int(self.model.tendon_num[t]) != 3 for t in tendons
        ):
            raise ValueError("added-mass tendons must be three contiguous 3-joint fixed tendons")
        self.model.tendon_armature[tendons] = added[:3]
        if self.model.body_simple[self.body] and len(set(added[:3])) > 1:
            raise ValueError(
                "the vehicle body is compiled as MuJoCo-simple (diagonal mass matrix): "
                "build the scene with the added masses (scene.build_mjcf) before setting them"
            )
        self.model.dof_armature[self.qvel : self.qvel + 6] = [0.0, 0.0, 0.0, *added[3:]]
        self.wrap_adr = adr[0]
        self.added = added
        # MuJoCo caches the armature-dependent constants (dof_M0): recompute them, or
        # the change has no effect (measured, MuJoCo 4.0.1).
        import mujoco

        mujoco.mj_setConst(self.model, mujoco.MjData(self.model))
        self.mass = float(self.model.body_mass[self.body])
        self.d_lin_l = [float(v) for v in c["damping_linear"]]
        self.d_quad_l = [float(v) for v in c["damping_quadratic"]]
        self.buoyancy = WATER_DENSITY * GRAVITY * float(c["displaced_volume_m3"])
        self.cob_z = float(c["cob_above_com_m"])
        self.thrusters = Thrusters(self.model, c)
        self.current_list = (0.0, 0.0, 0.0)  # world-frame water velocity (m/s)
        self.tether: Tether | None = None
        self.damping_scale = 1.0  # the twin's hull-drag error
        self._view_data = None

    def set_pose(self, data, pos: np.ndarray, yaw: float) -> None:
        data.qpos[self.qpos : self.qpos + 3] = pos
        data.qpos[self.qpos + 3 : self.qpos + 7] = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        data.qvel[self.qvel : self.qvel + 6] = 0

    def state(self, data) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """TRUE (position, rotation body->world, linear velocity world, angular velocity
        body): for logging and sensors only; the controller sees navigation."""
        pos = np.array(data.qpos[self.qpos : self.qpos + 3])
        rot = quat_to_mat(np.array(data.qpos[self.qpos + 3 : self.qpos + 7]))
        # Slides: world-frame linear velocity; ball joint: body-frame angular velocity.
        vel = np.array(data.qvel[self.qvel : self.qvel + 3])
        omega = np.array(data.qvel[self.qvel + 3 : self.qvel + 6])
        return pos, rot, vel, omega

    # Tendon i's coefficients on the world slides are body axis i in world components
    # (column i of R), so the mass matrix holds R diag(X, Y, Z) R^T.
    AXES = np.array([0, 3, 6, 1, 4, 7, 2, 5, 8])

    def align_added_mass(self, data) -> None:
        """Turn the added-mass tendons to the body axes (`apply_forces` does it every
        step; call this when stepping without it)."""
        self.model.wrap_prm[self.wrap_adr : self.wrap_adr + 9] = data.xmat[self.body][self.AXES]

    def apply_forces(self, data) -> None:
        """Damping, added-mass Coriolis, buoyancy and tether as a wrench at the centre of
        mass (world frame); the added-mass tendons follow the body axes.

        Called every physics step, so written on Python floats: numpy's per-call
        overhead on 3-vectors would triple the step's cost."""
        # data.xmat is the rotation at the start of the previous step. Used for the
        # tendons too: in free coasting it kept the energy within 0.3 % over 5 s at
        # 5 ms steps, better than the current or a half-step rotation (measured; the
        # explicit forces' error is first order in the step).
        xmat, qvel, qpos, out, wrap = self._views(data)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = xmat.tolist()
        wrap[:] = (r00, r10, r20, r01, r11, r21, r02, r12, r22)  # xmat[AXES]
        vx, vy, vz, p, q, r = qvel.tolist()
        cx, cy, cz = self.current_list
        wx, wy, wz = vx - cx, vy - cy, vz - cz
        # Body-frame velocity relative to the water (R^T v) and the body rates.
        nu = (
            r00 * wx + r10 * wy + r20 * wz,
            r01 * wx + r11 * wy + r21 * wz,
            r02 * wx + r12 * wy + r22 * wz,
            p, q, r,
        )  # fmt: skip
        k = -self.damping_scale
        l0, l1, l2, l3, l4, l5 = self.d_lin_l
        q0, q1, q2, q3, q4, q5 = self.d_quad_l
        u, v, w = nu[0], nu[1], nu[2]
        t = [
            k * (l0 + q0 * abs(u)) * u,
            k * (l1 + q1 * abs(v)) * v,
            k * (l2 + q2 * abs(w)) * w,
            k * (l3 + q3 * abs(p)) * p,
            k * (l4 + q4 * abs(q)) * q,
            k * (l5 + q5 * abs(r)) * r,
        ]
        # Added mass: -C_A(nu_r) nu_r (Fossen, diagonal M_A) and M_A (omega x v_r).
        ax, ay, az, ap, aq, ar = self.added
        au, av, aw = ax * u, ay * v, az * w
        bp, bq, br = ap * p, aq * q, ar * r
        t[0] += ax * (q * w - r * v) - (q * aw - r * av)
        t[1] += ay * (r * u - p * w) - (r * au - p * aw)
        t[2] += az * (p * v - q * u) - (p * av - q * au)
        t[3] -= (v * aw - w * av) + (q * br - r * bq)
        t[4] -= (w * au - u * aw) + (r * bp - p * br)
        t[5] -= (u * av - v * au) + (p * bq - q * bp)
        b, c = self.buoyancy, self.cob_z
        fx = r00 * t[0] + r01 * t[1] + r02 * t[2]
        fy = r10 * t[0] + r11 * t[1] + r12 * t[2]
        fz = r20 * t[0] + r21 * t[1] + r22 * t[2] + b
        # Buoyancy (0, 0, B) at R r_cob, r_cob = (0, 0, c): torque (c R12 B, -c R02 B, 0).
        mx = r00 * t[3] + r01 * t[4] + r02 * t[5] + c * r12 * b
        my = r10 * t[3] + r11 * t[4] + r12 * t[5] - c * r02 * b
        mz = r20 * t[3] + r21 * t[4] + r22 * t[5]
        tether = self.tether
        if tether is not None and tether.enabled:
            rows = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
            (tx, ty, tz), (ux, uy, uz) = tether.wrench(qpos.tolist(), rows, (wx, wy, wz), (p, q, r))
            fx, fy, fz = fx + tx, fy + ty, fz + tz
            mx, my, mz = mx + ux, my + uy, mz + uz
        out[:] = (fx, fy, fz, mx, my, mz)

    def _views(self, data):
        """Views of `data`'s vehicle rows (xmat, qvel, qpos, xfrc_applied) and the
        tendon coefficients, made once per MjData: MuJoCo's arrays never move."""
        if self._view_data is not data:
            a, b = self.qpos, self.qvel
            self._view_data = data
            self._view = (
                data.xmat[self.body],
                data.qvel[b : b + 6],
                data.qpos[a : a + 3],
                data.xfrc_applied[self.body],
                self.model.wrap_prm[self.wrap_adr : self.wrap_adr + 9],
            )
        return self._view

    @property
    def current(self) -> np.ndarray:
        return np.array(self.current_list)

    @current.setter
    def current(self, value) -> None:
        self.current_list = tuple(float(v) for v in value)

    def rotation(self, data) -> np.ndarray:
        """True body->world rotation (MuJoCo's, no quaternion conversion)."""
        return data.xmat[self.body].reshape(3, 3).copy()

    def body_rates(self, data) -> np.ndarray:
        return np.array(data.qvel[self.qvel + 3 : self.qvel + 6])


# ---------------------------------------------------------------- controller


@dataclass
class Reference:
    """Desired vehicle state at one instant (world frame)."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    yaw: float
    yaw_rate: float = 0.0


def natural_frequency(bandwidth_hz: float, zeta: float) -> float:
    """omega_n (rad/s) of a second-order loop with -3 dB bandwidth `bandwidth_hz` and
    damping ratio `zeta`: omega_b = omega_n sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 - 4 zeta^2
    + 2)) (Fossen 2011, Handbook of Marine Craft Hydrodynamics and Motion Control, 12.2)."""
    z2 = zeta * zeta
    return 2 * math.pi * bandwidth_hz / math.sqrt(1 - 2 * z2 + math.sqrt(4 * z2 * z2 - 4 * z2 + 2))


@dataclass(frozen=True)
class Gains:
    """Per-axis PID gains of the position loop (N/m, N s/m, N/(m s)) and the
    attitude PD gains (N m/rad, N m s/rad), from the design rule on the nominal model."""

    omega_n: float
    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    kp_att: np.ndarray
    kd_att: np.ndarray


def nominal_mass(nom: Mapping[str, Any]) -> np.ndarray:
    """Effective mass per world axis of the nominal model (kg): rigid mass plus added
    mass, surge and sway sharing their mean on x and y (as the plant's slides)."""
    a = [float(v) for v in nom["added_mass"]]
    horiz = 0.5 * (a[0] + a[1])
    return float(nom["mass_kg"]) + np.array([horiz, horiz, a[2]])


def design_gains(ctrl: Mapping[str, Any]) -> Gains:
    """Pole placement on the controller's NOMINAL model (Fossen's PID rule), per world
    axis with m its nominal effective mass (`nominal_mass`): kp = m omega_n^2, kd = 2 zeta omega_n m (the controller subtracts the nominal
    linear damping d per body axis from it: kd - d), ki = (omega_n / integral_ratio)
    kp (Fossen: integral_ratio 10);
    omega_n from the -3 dB bandwidth `bandwidth_hz` and `damping`. Attitude: PD
    with the same damping ratio at `attitude_bandwidth_hz` on the nominal inertia."""
    nom, z = ctrl["nominal"], float(ctrl["damping"])
    mass = nominal_mass(nom)
    inertia = np.asarray(nom["inertia_kgm2"], float)
    w = natural_frequency(float(ctrl["bandwidth_hz"]), z)
    wa = natural_frequency(float(ctrl["attitude_bandwidth_hz"]), z)
    kp = mass * w * w
    return Gains(
        omega_n=w,
        kp=kp,
        kd=2 * z * w * mass,
        ki=kp * w / float(ctrl["integral_ratio"]),
        kp_att=inertia * wa * wa,
        kd_att=2 * z * wa * inertia,
    )


class WaypointController:
    """Position PID with conditional integration and attitude PD on the navigation
    estimate, with the controller's nominal model (module note; docs/vehicle_model.md).

    The integral term is a force (N) per world axis, bounded by `integral_limit_n`
    (per axis).
    Conditional integration (Astrom and Hagglund 2006, Advanced PID Control, 3.5):
    an axis integrates only while its position error is within `integral_band_m`;
    it does not grow while the previous command saturated a thruster (ArduPilot
    AC_PID's limit flag: it may only shrink); it is frozen while the mission's
    reference waits for the vehicle (`integrate=False`). `hold` records the
    station-keeping integral when a moving segment starts and `reset` returns to
    it when the segment ends: what was integrated during the motion was that
    motion's model error, not a steady disturbance. `prime` starts it at the force
    that held the vehicle at its start pose before execution.
    """

    def __init__(self, sim: Mapping[str, Any], dt: float):
        ctrl, veh = sim["controller"], sim["vehicle"]
        nom = ctrl["nominal"]
        self.alloc = Allocator(veh)
        self.dt = dt
        self.mass = nominal_mass(nom)
        self.drag_lin = np.asarray(nom["drag_linear"], float)
        self.drag = np.asarray(nom["drag_quadratic"], float)
        self.net_weight = float(nom["net_weight_n"])
        self.deadband = float(nom["thrust_deadband_cmd"])
        self.t_rev, self.t_fwd = (abs(float(v)) for v in nom["max_thrust_n"])
        self.gains = g = design_gains(ctrl)
        self.kp, self.kd, self.ki = g.kp, g.kd, g.ki
        self.kp_att, self.kd_att = g.kp_att, g.kd_att
        self.ilim = np.asarray(ctrl["integral_limit_n"], float)
        self.band = float(ctrl["integral_band_m"])
        self.integral = np.zeros(3)  # N, world frame
        self.held = np.zeros(3)  # the station-keeping integral (`hold`)
        self.limited = False  # the last command saturated a thruster
        self.saturated_ticks = 0
        self.saturated_per_thruster = np.zeros(len(self.alloc.names), int)
        # The same constants as Python floats for the per-tick arithmetic (`__call__`).
        self.mass_l, self.kp_l, self.kd_l = self.mass.tolist(), self.kp.tolist(), self.kd.tolist()
        self.ki_l, self.ilim_l = self.ki.tolist(), self.ilim.tolist()
        self.kp_att_l, self.kd_att_l = self.kp_att.tolist(), self.kd_att.tolist()
        self.drag_lin_l, self.drag_l = self.drag_lin.tolist(), self.drag.tolist()

    def prime(self, force_w: np.ndarray, rot: np.ndarray, curve, iters: int = 200) -> None:
        """Start from the integral a vehicle holding still converges to: the one whose
        commands, through the plant's thrust `curve` (command -> N), balance the
        steady external force `force_w` (N, world) at attitude `rot`; within the
        limit. Solved by fixed-point iteration (the curve is monotone)."""
        want = -np.asarray(force_w, float)
        integral = want.copy()
        for _ in range(iters):
            u = np.clip(self.thrust_map(self.alloc(np.concatenate([rot.T @ integral, np.zeros(3)]))),
                        -1.0, 1.0)  # fmt: skip
            got = rot @ (self.alloc.matrix @ curve(u))[:3]
            integral = np.clip(integral + (want - got), -self.ilim, self.ilim)
        self.integral = integral
        self.held = integral.copy()

    def hold(self) -> None:
        """Record the station-keeping integral (a moving segment starts)."""
        self.held = self.integral.copy()

    def reset(self) -> None:
        """Back to the station-keeping integral (a moving segment ended)."""
        self.integral = self.held.copy()

    def thrust_map(self, thrust) -> np.ndarray:
        """The nominal linear map from desired thrust to command (unclipped)."""
        return np.array(self._map(np.asarray(thrust, float).tolist()))

    def _map(self, thrust: list[float]) -> list[float]:
        """`thrust_map` on Python floats: sign(f) (deadband + (1 - deadband) |f| / top)
        with top the published maximum of f's sign, 0 below 1e-6 of it."""
        db, fwd, rev = self.deadband, self.t_fwd, self.t_rev
        slope = 1 - db
        out = []
        for f in thrust:
            mag = abs(f) / (fwd if f >= 0 else rev)
            sign = 1.0 if f > 0 else (-1.0 if f < 0 else (0.0 if f == 0 else f))  # np.sign
            out.append(sign * (db + slope * mag if mag > 1e-6 else 0.0))
        return out

    def command(self, thrust: np.ndarray) -> np.ndarray:
        """Desired thrusts -> normalised commands by the nominal map (deadband offset,
        linear to the published maximum), clipped to [-1, 1] with saturation counted."""
        u = self._map(thrust.tolist())
        over = [abs(v) > 1.0 for v in u]
        self.limited = any(over)
        if self.limited:
            self.saturated_ticks += 1
            self.saturated_per_thruster += np.array(over)
        return np.array([min(max(v, -1.0), 1.0) for v in u])

    def __call__(self, est, ref: Reference, integrate: bool = True) -> np.ndarray:
        """Commands (8,) for a navigation estimate `est` (pos, rot, vel, omega).

        Every 3-vector step is written on Python floats in numpy's operation order
        (the same bits): `rot.T @ x` as r0i x0 + r1i x1 + r2i x2, which is what numpy
        computes for it; `rot @ x` stays numpy (its BLAS kernel fuses the products)."""
        rot = est.rot
        rows = rot.tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rows
        px, py, pz = est.pos.tolist()
        vx, vy, vz = est.vel.tolist()
        o0, o1, o2 = est.omega.tolist()
        gx, gy, gz = ref.pos.tolist()
        e = (gx - px, gy - py, gz - pz)
        if integrate:
            dt, band, limited = self.dt, self.band, self.limited
            new = []
            for ei, ki, si, lim in zip(
                e, self.ki_l, self.integral.tolist(), self.ilim_l, strict=True
            ):
                step = ki * ei * dt if abs(ei) <= band else 0.0
                if limited and step * si > 0:  # saturated: the integral may only shrink
                    step = 0.0
                new.append(min(max(si + step, -lim), lim))
            self.integral = np.array(new)
        # Fossen's kd = 2 zeta omega_n m - d: the nominal linear damping already
        # damps the velocity error (the drag is fed forward on the reference).
        wx, wy, wz = ref.vel.tolist()
        d0, d1, d2 = wx - vx, wy - vy, wz - vz
        dl0, dl1, dl2 = self.drag_lin_l
        back = (rot @ np.array([
            dl0 * (r00 * d0 + r10 * d1 + r20 * d2),
            dl1 * (r01 * d0 + r11 * d1 + r21 * d2),
            dl2 * (r02 * d0 + r12 * d1 + r22 * d2),
        ])).tolist()  # fmt: skip
        m, kp, kd, s = self.mass_l, self.kp_l, self.kd_l, self.integral.tolist()
        acc, dv, nw = ref.acc.tolist(), (d0, d1, d2), (0.0, 0.0, self.net_weight)
        f0, f1, f2 = (
            m[j] * acc[j] + kp[j] * e[j] + kd[j] * dv[j] - back[j] + s[j] + nw[j] for j in range(3)
        )
        roll, pitch, yaw = euler_zyx(rows)
        yaw_err = (ref.yaw - yaw + math.pi) % (2 * math.pi) - math.pi  # wrap_angle
        yr = ref.yaw_rate
        rr = (r00 * 0.0 + r10 * 0.0 + r20 * yr, r01 * 0.0 + r11 * 0.0 + r21 * yr,
              r02 * 0.0 + r12 * 0.0 + r22 * yr)  # fmt: skip
        ka, kr = self.kp_att_l, self.kd_att_l
        torque = [
            ka[0] * -roll + kr[0] * (rr[0] - o0),
            ka[1] * -pitch + kr[1] * (rr[1] - o1),
            ka[2] * yaw_err + kr[2] * (rr[2] - o2),
        ]
        # Drag feed-forward on the reference velocity with the nominal coefficients;
        # a current is unknown to the controller and left to the integral term.
        b0 = r00 * wx + r10 * wy + r20 * wz
        b1 = r01 * wx + r11 * wy + r21 * wz
        b2 = r02 * wx + r12 * wy + r22 * wz
        dq0, dq1, dq2 = self.drag_l
        wrench = [
            r00 * f0 + r10 * f1 + r20 * f2 + (dl0 + dq0 * abs(b0)) * b0,
            r01 * f0 + r11 * f1 + r21 * f2 + (dl1 + dq1 * abs(b1)) * b1,
            r02 * f0 + r12 * f1 + r22 * f2 + (dl2 + dq2 * abs(b2)) * b2,
            *torque,
        ]
        return self.command(self.alloc(np.array(wrench)))
