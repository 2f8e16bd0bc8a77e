"""The plant against what its published parameters imply (computed here from the
parameters, not typed in): added-mass accelerations, terminal velocities under
linear + quadratic damping, the T200 deadband and lag, saturation counting."""

import numpy as np
import pytest

from coralplan.sim.episode import PoolSim
from coralplan.sim.scene import T200Curve
from coralplan.sim.vehicle import WaypointController

from .simcfg import config


def _pool(**overrides):
    cfg = config(ci=True, **overrides)["sim"]
    pool = PoolSim(cfg)
    pool.vehicle.set_pose(pool.data, np.array([0.0, 0.0, 1.0]), 0.0)
    pool.mj.mj_forward(pool.model, pool.data)
    return cfg, pool


def _push(pool, wrench_body, seconds, forces=True):
    """Constant body wrench through xfrc_applied (the plant's own forces optional)."""
    veh, m, d = pool.vehicle, pool.model, pool.data
    for _ in range(int(round(seconds / m.opt.timestep))):
        if forces:
            veh.apply_forces(d)
        else:
            d.xfrc_applied[veh.body] = 0
        rot = d.xmat[veh.body].reshape(3, 3)
        d.xfrc_applied[veh.body, :3] += rot @ wrench_body[:3]
        d.xfrc_applied[veh.body, 3:] += rot @ wrench_body[3:]
        # Weight and buoyancy cancelled so only the pushed axis moves.
        d.xfrc_applied[veh.body, 2] += veh.mass * 9.81 - (veh.buoyancy if forces else 0)
        pool.mj.mj_step(m, d)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_added_mass_acceleration_from_rest(axis):
    cfg, pool = _pool()
    added = np.asarray(cfg["vehicle"]["added_mass"])
    # Surge and sway sit on world slides and share their mean.
    m_a = 0.5 * (added[0] + added[1]) if axis < 2 else added[2]
    force = np.zeros(6)
    force[axis] = 10.0
    _push(pool, force, 0.2, forces=False)
    _, _, vel, _ = pool.vehicle.state(pool.data)
    expected = 10.0 / (cfg["vehicle"]["mass_kg"] + m_a) * 0.2
    assert vel[axis] == pytest.approx(expected, rel=2e-3)
    pool.close()


def test_added_inertia_in_yaw():
    cfg, pool = _pool()
    torque = np.array([0, 0, 0, 0, 0, 0.5])
    _push(pool, torque, 0.2, forces=False)
    _, _, _, omega = pool.vehicle.state(pool.data)
    izz = cfg["vehicle"]["inertia_kgm2"][2] + cfg["vehicle"]["added_mass"][5]
    assert omega[2] == pytest.approx(0.5 / izz * 0.2, rel=2e-3)
    pool.close()


@pytest.mark.parametrize(("axis", "force"), [(0, 20.0), (1, 15.0), (2, 12.0)])
def test_terminal_velocity_from_linear_and_quadratic_damping(axis, force):
    cfg, pool = _pool()
    dl = cfg["vehicle"]["damping_linear"][axis]
    dq = cfg["vehicle"]["damping_quadratic"][axis]
    # F = dl v + dq v^2  ->  v = (-dl + sqrt(dl^2 + 4 dq F)) / (2 dq)
    v_term = (-dl + np.sqrt(dl * dl + 4 * dq * force)) / (2 * dq)
    wrench = np.zeros(6)
    wrench[axis] = force
    _push(pool, wrench, 8.0)
    _, rot, vel, _ = pool.vehicle.state(pool.data)
    assert (rot.T @ vel)[axis] == pytest.approx(v_term, rel=0.01)
    pool.close()


def test_buoyancy_is_rho_g_v_and_rights_the_vehicle():
    cfg, pool = _pool()
    veh, m, d = pool.vehicle, pool.model, pool.data
    assert veh.buoyancy == pytest.approx(1000 * 9.81 * cfg["vehicle"]["displaced_volume_m3"])
    d.qpos[veh.qpos + 3 : veh.qpos + 7] = [np.cos(0.15), np.sin(0.15), 0, 0]  # 17 deg roll
    for _ in range(4000):  # 20 s unpowered
        veh.apply_forces(d)
        pool.mj.mj_step(m, d)
    _, rot, vel, _ = veh.state(d)
    assert abs(np.degrees(np.arctan2(rot[2, 1], rot[2, 2]))) < 3.0
    # Slightly heavy (rho V < m): sinks at the heave terminal velocity of the net weight.
    net = veh.mass * 9.81 - veh.buoyancy
    dl, dq = cfg["vehicle"]["damping_linear"][2], cfg["vehicle"]["damping_quadratic"][2]
    v_term = (-dl + np.sqrt(dl * dl + 4 * dq * net)) / (2 * dq)
    assert vel[2] == pytest.approx(-v_term, rel=0.05)
    pool.close()


def test_t200_deadband_soft_rise_and_ends():
    curve = T200Curve(12.0)
    u = np.linspace(-1, 1, 2001)
    f = curve(u)
    assert np.all(np.diff(f) >= -1e-9)  # monotonic
    dead = np.abs(u) < 0.09  # 1464..1536 us
    assert np.all(f[dead] == 0.0)
    assert curve.limits_n[1] == pytest.approx(3.71 * 9.80665, rel=0.01)
    assert curve.limits_n[0] == pytest.approx(-2.92 * 9.80665, rel=0.01)
    # Soft: the gain just past the deadband is well below the gain near full command.
    slope = np.gradient(f, u)
    assert slope[(u > 0.12) & (u < 0.15)].mean() < 0.6 * slope[(u > 0.9) & (u < 0.99)].mean()
    with pytest.raises(ValueError, match="supply_voltage_v"):
        T200Curve(16.0)


def test_thruster_first_order_lag():
    cfg, pool = _pool()
    veh, d = pool.vehicle, pool.data
    tau = cfg["vehicle"]["thruster_tau_s"]
    target = veh.thrusters.apply(d, np.full(8, 0.8))
    dt = pool.model.opt.timestep
    n = int(round(tau / dt))
    for _ in range(n):
        pool.mj.mj_step(pool.model, d)
    # After one time constant: 1 - 1/e of the step.
    np.testing.assert_allclose(veh.thrusters.thrust(d), target * (1 - np.exp(-n * dt / tau)),
                               rtol=1e-3)  # fmt: skip
    pool.close()


def test_saturation_is_counted():
    cfg = config(ci=True)["sim"]
    ctrl = WaypointController(cfg, 0.02)
    ctrl.command(np.full(8, 5.0))
    assert ctrl.saturated_ticks == 0
    u = ctrl.command(np.array([100.0, 0, 0, 0, 0, 0, 0, -100.0]))
    assert ctrl.saturated_ticks == 1
    assert ctrl.saturated_per_thruster.tolist() == [1, 0, 0, 0, 0, 0, 0, 1]
    assert u[0] == 1.0 and u[-1] == -1.0
