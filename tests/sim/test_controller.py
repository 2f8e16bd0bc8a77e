"""The waypoint controller tracks a circle in the MuJoCo physics."""

import numpy as np

from coralplan.sim.episode import PoolSim, reference_path
from coralplan.sim.mapper import Trajectory
from coralplan.sim.scene import thrusters
from coralplan.sim.vehicle import Allocator, Reference, WaypointController

from .simcfg import config


def test_allocation_reproduces_feasible_wrenches():
    veh = config()["sim"]["vehicle"]
    alloc = Allocator(veh)
    assert alloc.matrix.shape == (6, len(thrusters(veh))) == (6, 8)
    wrench = np.array([10.0, -5.0, 8.0, 0.5, -0.3, 1.2])
    np.testing.assert_allclose(alloc.matrix @ alloc(wrench), wrench, atol=1e-9)
    # Beyond the limits the thrusts saturate.
    assert np.all(alloc(np.array([1e4, 0, 0, 0, 0, 0])) <= veh["thrust_limits_n"][1])


def test_buoyancy_makes_the_vehicle_near_neutral_and_self_righting():
    cfg = config(ci=True)["sim"]
    pool = PoolSim(cfg)
    veh, m, d = pool.vehicle, pool.model, pool.data
    veh.set_pose(d, np.array([0.0, 0.0, 1.0]), 0.0)
    d.qpos[veh.qpos + 3 : veh.qpos + 7] = [np.cos(0.15), np.sin(0.15), 0, 0]  # 17 deg roll
    for _ in range(2000):  # 10 s unpowered
        veh.apply_buoyancy(d)
        pool.mj.mj_step(m, d)
    pos, rot, vel, _ = veh.state(d)
    roll = np.degrees(np.arctan2(rot[2, 1], rot[2, 2]))
    assert abs(roll) < 5.0  # righted by the centre of buoyancy above the centre of mass
    assert 0 < vel[2] < 0.2  # 1 % positive buoyancy: a slow rise, held back by drag
    pool.close()


def test_tracks_a_circle_within_5_cm():
    """1 m circle at 0.2 m/s: after a 3 s transient the camera stays within 5 cm of
    the commanded path (RMS within 3 cm) and the heading within 5 deg of the target."""
    cfg = config(ci=True)["sim"]
    pool = PoolSim(cfg)
    centre = np.array([0.0, 0.0, 0.6])
    phi = np.linspace(0, np.pi, 37)
    cam = centre + np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], 1)
    times = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(cam, axis=0), axis=1) / 0.2)])
    traj = Trajectory("orbit", times, cam, cam - centre, centre, 0.0)
    dt = 0.02
    t, cam_ref, veh_ref, vel, acc, yaw, rate = reference_path(
        traj, np.array(cfg["camera"]["pos_m"]), dt, times[-1]
    )
    pool.reset("T1", cam[0])
    pool.vehicle.set_pose(pool.data, veh_ref[0], yaw[0])
    pool.mj.mj_forward(pool.model, pool.data)
    ctrl = WaypointController(pool.vehicle, cfg["controller"], dt)
    err, head = [], []
    for k in range(len(t)):
        if t[k] > 3.0:
            err.append(np.linalg.norm(pool.data.cam_xpos[pool.cam_id] - cam_ref[k]))
            _, rot, _, _ = pool.vehicle.state(pool.data)
            head.append(np.degrees(np.arctan2(rot[1, 0], rot[0, 0]) - yaw[k]))
        ctrl(pool.data, Reference(veh_ref[k], vel[k], acc[k], float(yaw[k]), float(rate[k])))
        for _ in range(4):
            pool.vehicle.apply_buoyancy(pool.data)
            pool.mj.mj_step(pool.model, pool.data)
    err = np.array(err)
    head = (np.array(head) + 180) % 360 - 180
    assert err.max() < 0.05, err.max()
    assert np.sqrt(np.mean(err**2)) < 0.03
    assert np.abs(head).max() < 5.0
    pool.close()
