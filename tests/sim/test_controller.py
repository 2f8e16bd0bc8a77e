"""The waypoint controller: allocation, its design rule, the shaped reference, circle
tracking and an approach-and-hold in the MuJoCo physics."""

import math

import numpy as np
import pytest

from coralplan.sim.episode import (
    Hooks,
    PerfectNavigation,
    PoolSim,
    disturbances,
    reference_path,
    rest_to_rest,
    run_mission,
)
from coralplan.sim.mapper import Trajectory, look_yaw, vehicle_from_camera
from coralplan.sim.navigation import Estimate
from coralplan.sim.scene import thrusters
from coralplan.sim.vehicle import (
    Allocator,
    Reference,
    WaypointController,
    design_gains,
    natural_frequency,
    nominal_mass,
)

from .simcfg import config


def test_allocation_reproduces_feasible_wrenches_and_commands_saturate():
    cfg = config()["sim"]
    alloc = Allocator(cfg["vehicle"])
    assert alloc.matrix.shape == (6, len(thrusters(cfg["vehicle"]))) == (6, 8)
    wrench = np.array([10.0, -5.0, 8.0, 0.5, -0.3, 1.2])
    np.testing.assert_allclose(alloc.matrix @ alloc(wrench), wrench, atol=1e-9)
    # Beyond the published thrust the commands clip at full scale.
    ctrl = WaypointController(cfg, 0.02)
    u = ctrl.command(alloc(np.array([1e4, 0, 0, 0, 0, 0])))
    assert np.abs(u).max() == 1.0 and ctrl.saturated_ticks == 1


def test_tracks_a_circle_with_its_nominal_model():
    """1 m circle at 0.2 m/s on perfect navigation: the nominal model (no added mass,
    rounded drag, neutral trim) still keeps the camera within the mission's tracking
    tolerance of the commanded path after a 3 s transient, and the heading within 5 deg."""
    cfg = config(ci=True)["sim"]
    pool = PoolSim(cfg)
    centre = np.array([0.0, 0.0, 0.6])
    phi = np.linspace(0, np.pi, 37)
    cam = centre + np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], 1)
    times = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(cam, axis=0), axis=1) / 0.2)])
    traj = Trajectory("orbit", times, cam, cam - centre, centre, 0.0)
    dt = 0.02
    path = reference_path(traj, np.array(cfg["camera"]["pos_m"]), dt,
                          cfg["controller"]["reference"])  # fmt: skip
    t, cam_ref, veh_ref, vel, acc = path.t, path.cam, path.veh, path.vel, path.acc
    yaw, rate = path.yaw, path.yaw_rate
    pool.reset("T1", cam[0])
    pool.vehicle.set_pose(pool.data, veh_ref[0], yaw[0])
    pool.mj.mj_forward(pool.model, pool.data)
    ctrl = WaypointController(cfg, dt)
    veh = pool.vehicle
    err, head = [], []
    for k in range(len(t)):
        if t[k] > 3.0:
            err.append(np.linalg.norm(pool.data.cam_xpos[pool.cam_id] - cam_ref[k]))
            _, rot, _, _ = pool.vehicle.state(pool.data)
            head.append(np.degrees(np.arctan2(rot[1, 0], rot[0, 0]) - yaw[k]))
        est = Estimate(*veh.state(pool.data))
        u = ctrl(est, Reference(veh_ref[k], vel[k], acc[k], float(yaw[k]), float(rate[k])))
        veh.thrusters.apply(pool.data, u)
        for _ in range(4):
            veh.apply_forces(pool.data)
            pool.mj.mj_step(pool.model, pool.data)
    err = np.array(err)
    head = (np.array(head) + 180) % 360 - 180
    assert err.max() < cfg["mission"]["tracking_tolerance_m"], err.max()
    assert np.abs(head).max() < 5.0
    pool.close()


def test_gains_follow_the_design_rule():
    """Fossen's pole placement on the nominal effective mass per axis (rigid + added):
    omega_b = 0.644 omega_n at zeta = 1, kp = m omega_n^2, kd = 2 zeta omega_n m,
    ki = omega_n kp / integral_ratio."""
    ctrl = config()["sim"]["controller"]
    w = natural_frequency(ctrl["bandwidth_hz"], 1.0)
    assert 2 * math.pi * ctrl["bandwidth_hz"] / w == pytest.approx(0.6436, abs=1e-4)
    g = design_gains({**ctrl, "damping": 1.0})
    m = nominal_mass(ctrl["nominal"])
    a = ctrl["nominal"]["added_mass"]
    np.testing.assert_allclose(
        m, ctrl["nominal"]["mass_kg"] + np.array([(a[0] + a[1]) / 2] * 2 + [a[2]])
    )
    np.testing.assert_allclose(g.kp, m * w * w)
    np.testing.assert_allclose(g.kd, 2 * w * m)
    np.testing.assert_allclose(g.ki, g.kp * w / ctrl["integral_ratio"])


def test_shaped_reference_respects_its_limits_and_rests_at_waypoints():
    cfg = config()["sim"]
    shaping = cfg["controller"]["reference"]
    dt = 0.02
    s = rest_to_rest(1.0, 0.25, shaping["accel_mps2"], dt)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) >= -1e-12)
    assert np.diff(s).max() / dt <= 0.25 + 1e-9
    # A 1 m approach then a 1 m straight primitive, both rest to rest.
    cam = np.array([[0.0, 0, 1], [1.0, 0, 1], [2.0, 0, 1]])
    traj = Trajectory("survey", np.array([0.0, 4.0, 8.0]), cam, cam, np.array([1.0, 5.0, 0]), 4.0)
    path = reference_path(traj, np.zeros(3), dt, shaping)
    speed = np.linalg.norm(path.vel, axis=1)
    accel = np.linalg.norm(path.acc, axis=1)
    jerk = np.abs(np.diff(path.acc[:, 0])) / dt
    assert speed.max() <= 0.25 + 1e-6
    assert accel.max() <= shaping["accel_mps2"] + 1e-6
    assert jerk.max() <= shaping["jerk_mps3"] * 1.05
    np.testing.assert_allclose(path.cam[path.i_prim], cam[1], atol=1e-9)
    np.testing.assert_allclose(path.cam[-1], cam[2], atol=1e-9)
    assert speed[path.i_prim] < 1e-9 and speed[0] < 1e-9 and speed[-1] < 1e-9


@pytest.mark.parametrize("target", ["T2", "T4"])
def test_approach_and_hold_in_still_water(target):
    """The plant (added mass, T200 curve, thruster lag, 1 N heavy) in still water
    (no tether, no current) on perfect navigation: the patch approach overshoots the
    hover point by at most 2 cm, the hold stays within 2 cm of it over the scored
    frames, and the integral never sits at its limit after the approach."""
    cfg = config(tether={"enabled": False},
                 current={"noise_amp_mps": 0.0})["sim"]  # fmt: skip
    pool = PoolSim(cfg)
    try:
        info = pool.targets[target]
        cam0 = pool.start_camera(target, 7)
        pool.reset(target, cam0)
        traj = pool.mapper(target).plan("patch", info.pose, cam0)
        _, current, tether = disturbances(cfg, 7)
        pool.vehicle.tether = tether
        rows = []

        def frame(t, cmd, est, segment):  # noqa: ARG001
            rows.append((t, pool.vehicle.state(pool.data)[0]))

        mission = run_mission(pool, traj, "patch", PerfectNavigation(pool), current,
                              Hooks(frame=frame))  # fmt: skip
    finally:
        pool.close()
    assert mission.termination == "completed"
    hc = traj.cam_world[-1]
    hover = vehicle_from_camera(hc, look_yaw(hc, info.pose.pos), np.asarray(cfg["camera"]["pos_m"]))
    t = np.array([r[0] for r in rows])
    pos = np.stack([r[1] for r in rows])
    axis = (hover[0] - pos[0]) / np.linalg.norm(hover[0] - pos[0])
    assert ((pos - hover[0]) @ axis).max() <= 0.02
    scored = t >= mission.t_primitive_start_s + cfg["episode"]["transient_s"]
    assert scored.sum() > 40
    assert np.linalg.norm(pos[scored] - hover[0], axis=1).max() <= 0.02
    assert mission.integral_at_limit_ticks == 0


def test_a_vehicle_waiting_at_the_clamp_is_caught():
    """The at-limit count is what the hold test reads: an integral driven to its
    limit by a persistent error is counted on every tick (a controller that waits at
    its clamp fails the test above)."""
    cfg = config()["sim"]
    ctrl = WaypointController(cfg, 0.02)
    est = Estimate(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3))
    ref = Reference(np.array([0.04, 0.0, 0.0]), np.zeros(3), np.zeros(3), 0.0)
    for _ in range(5000):
        ctrl(est, ref)
    assert ctrl.integral[0] == pytest.approx(ctrl.ilim[0])
    # Outside the integration band, or while the reference waits, it does not grow.
    ctrl2 = WaypointController(cfg, 0.02)
    far = Reference(np.array([0.2, 0.0, 0.0]), np.zeros(3), np.zeros(3), 0.0)
    for _ in range(500):
        ctrl2(est, far)
        ctrl2(est, ref, integrate=False)
    assert not np.any(ctrl2.integral)
