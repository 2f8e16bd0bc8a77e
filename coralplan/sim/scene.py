"""The MuJoCo pool scene, generated from `config["sim"]` as readable MJCF.

World frame: x along the pool's length, y across, z up; the floor is z = 0 and
the pool's centre is the origin. The scene holds

- the pool: a tiled floor plane and four wall boxes (`pool.*`);
- the four coral targets of `coralplan.world.corals.POOL_TARGETS`, placed on the
  floor at the `layout.targets` positions (bodies named by target id, each with
  a `<id>_ref` site at the target reference point and a collision-only convex
  hull geom `<id>_collision`, so the vehicle hull collides with colonies as it
  does with the walls and the floor; `layout.rationale` is written beside them);
- `rov`: the BlueROV2 Heavy (`vehicle.*`): a box hull (the Heavy's frame,
  0.457 x 0.575 x 0.254 m) carrying the published rigid-body mass and inertia
  on slide x / y / z + ball joints; the ball's armature is the added inertia
  per body axis, and three fixed tendons `rov_added_{surge,sway,heave}` over the
  world slides carry the translational added masses along the body axes
  (`coralplan.sim.vehicle.Vehicle` sets their armature and keeps their
  coefficients on the body axes every step), eight
  thruster sites driven by first-order-lag actuators (`filterexact`, time
  constant `thruster_tau_s`; ctrl = thrust target in N within the T200 curve's
  ends), four vectored horizontal thrusters and four vertical ones (the
  "heavy" layout), two forward lamps and the forward camera `rov_cam`.

MuJoCo's fluid model is off (density and viscosity 0): damping, buoyancy and
the tether are the published model, applied by `coralplan.sim.vehicle` through
`xfrc_applied` every step. Lighting and turbidity change per
episode without recompiling: `apply_lighting` sets a level of
`coralplan.world.optics.LIGHTING` (ambient, headlight, vehicle lamps); the water
acts on rendered images (`optics.apply_water`). The pool's overhead light is
fixed (`pool.overhead_light`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from coralplan.world import corals, optics

WATER_DENSITY = 1000.0  # kg/m^3, fresh-water pool
GRAVITY = 9.81
CAMERA = "rov_cam"
VEHICLE = "rov"
LAMPS = ("lamp_port", "lamp_stbd")

# T200 at 12 V: cubic fits PWM(f) (us, f in kgf) of the Blue Robotics performance
# table, forward and reverse halves (docs/vehicle_model.md). Between the halves'
# zero-thrust ends lies the deadband.
T200_12V_PWM_FORWARD = (1540.0, 159.9, -31.19, 3.771)  # c0 + c1 f + c2 f^2 + c3 f^3
T200_12V_PWM_REVERSE = (1461.0, 199.2, 47.59, 7.359)
T200_12V_MAX_KGF = (-2.92, 3.71)
KGF = 9.80665
PWM_NEUTRAL_US, PWM_SPAN_US = 1500.0, 400.0


@dataclass(frozen=True)
class Thruster:
    name: str
    pos: np.ndarray  # body frame, metres
    axis: np.ndarray  # unit thrust direction, body frame


def thrusters(vehicle: dict[str, Any]) -> list[Thruster]:
    """The eight thrusters of the BlueROV2 heavy layout, scaled to the hull.

    Horizontal thrusters sit near the hull corners at 45 deg (vectored, so any
    planar force and yaw torque is reachable); vertical ones sit at the corners
    too, so heave, roll and pitch are all actuated.
    """
    lx, ly, _ = (0.5 * s for s in vehicle["size_m"])
    hx, hy = 0.7 * lx, 0.65 * ly
    c = np.sqrt(0.5)
    out = []
    # Forward-left, forward-right, aft-left, aft-right; directions give +x thrust
    # for a positive command on all four, with alternating lateral components.
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        axis = np.array([c, -sx * sy * c, 0.0])
        out.append(Thruster(f"thr_h{i}", np.array([sx * hx, sy * hy, 0.0]), axis))
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        out.append(
            Thruster(
                f"thr_v{i}", np.array([sx * 0.55 * lx, sy * 0.95 * ly, 0.0]), np.array([0, 0, 1.0])
            )
        )
    return out


class T200Curve:
    """Thrust (N) of one T200 for a normalised command u in [-1, 1] at a supply voltage."""

    def __init__(self, supply_voltage_v: float):
        if abs(float(supply_voltage_v) - 12.0) > 1e-9:
            raise ValueError(
                f"config key 'sim.vehicle.supply_voltage_v': {supply_voltage_v} V has no "
                "thrust table; only the Blue Robotics 12 V T200 curve is implemented"
            )
        lo, hi = T200_12V_MAX_KGF
        f_fwd = np.linspace(0.0, hi, 400)
        f_rev = np.linspace(lo, 0.0, 400)
        pwm_fwd = np.polyval(T200_12V_PWM_FORWARD[::-1], f_fwd)
        pwm_rev = np.polyval(T200_12V_PWM_REVERSE[::-1], f_rev)
        # Monotonic PWM(f) on both halves (positive derivative everywhere), so the
        # table inverts by interpolation; the gap between the halves is zero thrust.
        self.pwm = np.concatenate([pwm_rev, pwm_fwd])
        self.thrust = np.concatenate([f_rev, f_fwd]) * KGF
        self.deadband_us = (float(pwm_rev[-1]), float(pwm_fwd[0]))
        self.limits_n = (float(self(np.array([-1.0]))[0]), float(self(np.array([1.0]))[0]))

    def __call__(self, u: np.ndarray) -> np.ndarray:
        # np.minimum(np.maximum(...)) is np.clip without its Python-level wrapper.
        pwm = PWM_NEUTRAL_US + PWM_SPAN_US * np.minimum(np.maximum(u, -1.0), 1.0)
        out = np.interp(pwm, self.pwm, self.thrust)
        lo, hi = self.deadband_us
        out[(pwm > lo) & (pwm < hi)] = 0.0
        return out


def camera_xyaxes(tilt_deg: float) -> np.ndarray:
    """MJCF `xyaxes` of a camera looking along body +x, tilted down by `tilt_deg`.

    A MuJoCo camera looks along its -z axis with +y up in the image.
    """
    t = np.radians(tilt_deg)
    return np.array([0.0, -1.0, 0.0, np.sin(t), 0.0, np.cos(t)])


def _f(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in np.atleast_1d(values))


def _xml_comment(text: str) -> str:
    """Text safe inside an XML comment (which may not contain '--')."""
    out = " ".join(str(text).split())
    while "--" in out:
        out = out.replace("--", "-")
    return out


def target_bodies(sim: dict[str, Any]) -> dict[str, tuple[corals.Colony, np.ndarray, float]]:
    """target id -> (colony, floor position (x, y, 0), yaw in radians)."""
    out = {}
    for tid, (x, y, yaw_deg) in sim["layout"]["targets"].items():
        if tid not in corals.POOL_TARGETS:
            raise KeyError(
                f"config key 'sim.layout.targets.{tid}': not in corals.POOL_TARGETS "
                f"({', '.join(corals.POOL_TARGETS)})"
            )
        out[tid] = (corals.POOL_TARGETS[tid], np.array([x, y, 0.0]), np.radians(yaw_deg))
    return out


def colony_footprints(sim: dict[str, Any]) -> dict[str, np.ndarray]:
    """target id -> (N, 2) world-frame polygon: the convex hull of the colony mesh seen
    from above (what the vehicle collides with, `<id>_collision`), for plots."""
    from scipy.spatial import ConvexHull

    out = {}
    for tid, (colony, pos, yaw) in target_bodies(sim).items():
        xy = colony.vertices[:, :2]
        ring = xy[ConvexHull(xy).vertices]
        c, s = np.cos(yaw), np.sin(yaw)
        out[tid] = ring @ np.array([[c, s], [-s, c]]) + pos[:2]
    return out


def colony_spheres(sim: dict[str, Any]) -> list[tuple[np.ndarray, float]]:
    """(centre in world (3,), radius) per colony: the bounding sphere about its
    reference point that holds the whole mesh (what the tether rests on and what
    hides mocap markers; `coralplan.sim.vehicle.Tether`, `navigation.MarkerOcclusion`)."""
    return [
        (pos + colony.reference_point(), colony.bounding_radius)
        for colony, pos, _ in target_bodies(sim).values()
    ]


def build_mjcf(sim: dict[str, Any]) -> str:
    """The pool scene as MJCF text (deterministic in the config)."""
    pool, veh, cam = sim["pool"], sim["vehicle"], sim["camera"]
    hl, hw, depth = pool["length_m"] / 2, pool["width_m"] / 2, pool["depth_m"]
    wt = pool["wall_thickness_m"] / 2
    size = np.asarray(veh["size_m"]) / 2

    lo, hi = T200Curve(veh["supply_voltage_v"]).limits_n
    bodies = target_bodies(sim)

    assets = [
        '<texture name="tiles" type="2d" builtin="checker" width="256" height="256" '
        'rgb1="0.78 0.84 0.86" rgb2="0.66 0.74 0.78" mark="edge" markrgb="0.5 0.56 0.6"/>',
        '<material name="floor" texture="tiles" texrepeat="20 12" texuniform="false"/>',
        '<material name="wall" rgba="0.62 0.76 0.82 1"/>',
        '<material name="hull" rgba="0.12 0.12 0.14 1"/>',
    ]
    for tid, (colony, _, _) in bodies.items():
        assets.append(colony.mjcf_assets(tid, collision=True))

    walls = []
    for name, pos, half in (
        ("wall_xneg", (-hl - wt, 0, depth / 2), (wt, hw + 2 * wt, depth / 2)),
        ("wall_xpos", (hl + wt, 0, depth / 2), (wt, hw + 2 * wt, depth / 2)),
        ("wall_yneg", (0, -hw - wt, depth / 2), (hl, wt, depth / 2)),
        ("wall_ypos", (0, hw + wt, depth / 2), (hl, wt, depth / 2)),
    ):
        walls.append(
            f'<geom name="{name}" type="box" pos="{_f(pos)}" size="{_f(half)}" material="wall"/>'
        )

    coral_bodies = [
        colony.mjcf_body(tid, pos=pos, yaw=yaw, collide=True)
        for tid, (colony, pos, yaw) in bodies.items()
    ]

    sites = [
        f'<site name="{t.name}" pos="{_f(t.pos)}" zaxis="{_f(t.axis)}" size="0.02" group="4"/>'
        for t in thrusters(veh)
    ]
    motors = [
        f'<general name="{t.name}" site="{t.name}" gear="0 0 1 0 0 0" dyntype="filterexact" '
        f'dynprm="{_f(veh["thruster_tau_s"])}" gainprm="1" ctrllimited="true" '
        f'ctrlrange="{_f([lo, hi])}"/>'
        for t in thrusters(veh)
    ]
    cam_pos = np.asarray(cam["pos_m"], float)
    lamp_y = 0.6 * size[1]
    lamps = [
        f'<light name="{name}" pos="{_f([cam_pos[0], sy * lamp_y, cam_pos[2] - 0.03])}" '
        f'dir="{_f([np.cos(np.radians(cam["tilt_deg"])), 0, -np.sin(np.radians(cam["tilt_deg"]))])}"'
        f' cutoff="{_f(veh["lamp_cutoff_deg"])}" exponent="8" attenuation="1 0 0.3"'
        f' diffuse="0 0 0" specular="0 0 0" castshadow="false"/>'
        for name, sy in zip(LAMPS, (1, -1), strict=True)
    ]
    start = [0.0, 0.0, 0.0]  # slide joints measure from the body origin: keep it at 0

    return f"""<mujoco model="coralplan_pool">
  <!-- Generated by coralplan.sim.scene from config["sim"]; edit the config, not this file. -->
  <compiler angle="radian" autolimits="true"/>
  <!-- density/viscosity 0: no MuJoCo fluid forces (the vehicle's damping is applied). -->
  <option timestep="{_f(sim["timestep_s"])}" density="0" viscosity="0"
          gravity="0 0 {_f(-GRAVITY)}" integrator="implicitfast"/>
  <visual>
    <global offwidth="{cam["width"]}" offheight="{cam["height"]}"/>
    <headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <!-- Clip planes scale with the extent (10 m): near 1 cm so a 0.30 m hover
         never clips the colony, far 20 m beyond the pool. -->
    <map znear="0.001" zfar="2"/>
  </visual>
  <statistic extent="{_f(2 * hl)}" center="0 0 {_f(depth / 2)}"/>
  <asset>
    {chr(10).join("    " + a for a in assets).strip()}
  </asset>
  <worldbody>
    <!-- Pool: floor at z = 0, walls {_f(pool["length_m"])} m x {_f(pool["width_m"])} m, {_f(depth)} m deep. -->
    <light name="pool_ambient" directional="true" pos="0 0 {_f(depth + 3)}" dir="0.2 0.1 -1"
           diffuse="{_f([pool["overhead_light"]] * 3)}" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="{_f([hl, hw, 0.05])}" material="floor"/>
    {chr(10).join("    " + w for w in walls).strip()}
    <!-- Coral targets (coralplan.sim.corals.POOL_TARGETS), layout {_xml_comment(sim["layout"]["id"])}:
         {_xml_comment(sim["layout"].get("rationale") or "")} -->
    {chr(10).join(coral_bodies)}
    <!-- BlueROV2 Heavy: {_f(veh["mass_kg"])} kg; added inertia as ball armature, added mass on the body-axis tendons. -->
    <body name="{VEHICLE}" pos="{_f(start)}">
      <joint name="{VEHICLE}_x" type="slide" axis="1 0 0" pos="0 0 0"/>
      <joint name="{VEHICLE}_y" type="slide" axis="0 1 0" pos="0 0 0"/>
      <joint name="{VEHICLE}_z" type="slide" axis="0 0 1" pos="0 0 0"/>
      <joint name="{VEHICLE}_rot" type="ball" pos="0 0 0"/>
      <inertial pos="0 0 0" mass="{_f(veh["mass_kg"])}" diaginertia="{_f(veh["inertia_kgm2"])}"/>
      <geom name="{VEHICLE}_hull" type="box" size="{_f(size)}" material="hull" group="1"/>
      {chr(10).join("      " + s for s in sites).strip()}
      <camera name="{CAMERA}" pos="{_f(cam_pos)}" xyaxes="{_f(camera_xyaxes(cam["tilt_deg"]))}"
              fovy="{_f(cam["fovy_deg"])}"/>
      {chr(10).join("      " + s for s in lamps).strip()}
    </body>
  </worldbody>
  <actuator>
    {chr(10).join("    " + m for m in motors).strip()}
  </actuator>
  <!-- Added mass along the body axes: armature on a tendon whose coefficients are
       the body axis in world components (rewritten every step by the plant). -->
  <tendon>
    {chr(10).join("    " + t for t in added_mass_tendons(veh["added_mass"])).strip()}
  </tendon>
</mujoco>
"""


ADDED_MASS_TENDONS = tuple(f"{VEHICLE}_added_{axis}" for axis in ("surge", "sway", "heave"))


def added_mass_tendons(added_mass) -> list[str]:
    """Fixed tendons over the vehicle's world slides, one per body axis (coefficients
    of the identity at yaw 0), with the surge / sway / heave added mass as armature.
    The armature must be in the compiled model: with none, MuJoCo marks the body
    "simple" and keeps its mass matrix diagonal, dropping the cross terms a rotated
    tendon adds (measured, MuJoCo 4.0.1)."""
    out = []
    for i, name in enumerate(ADDED_MASS_TENDONS):
        joints = "".join(
            f'<joint joint="{VEHICLE}_{ax}" coef="{1 if j == i else 0}"/>'
            for j, ax in enumerate("xyz")
        )
        out.append(f'<fixed name="{name}" armature="{_f(added_mass[i])}">{joints}</fixed>')
    return out


def compile_model(sim: dict[str, Any]):
    import mujoco

    return mujoco.MjModel.from_xml_string(build_mjcf(sim))


def lamp_ids(model) -> list[int]:
    """Light ids of the vehicle lamps (what `optics.apply_lighting` switches)."""
    return [model.light(name).id for name in LAMPS]


def apply_lighting(model, level: str) -> None:
    """Set one of the three lighting levels of `optics.LIGHTING` (no recompile)."""
    optics.apply_lighting(model, level, lamp_ids(model))
