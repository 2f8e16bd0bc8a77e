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
            veh.align_added_mass(d)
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
    m_a = cfg["vehicle"]["added_mass"][axis]  # surge, sway and heave apart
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


def _coasting_pool(vel_body, omega, yaw=0.3):
    """The plant with no damping, neutral trim and the centre of buoyancy at the centre
    of mass, moving at a body velocity: nothing but inertia acts."""
    base = config(ci=True)["sim"]["vehicle"]
    volume = base["mass_kg"] / 1000.0
    cfg, pool = _pool(
        vehicle={"damping_linear": [0.0] * 6, "damping_quadratic": [0.0] * 6,
                 "displaced_volume_m3": volume, "cob_above_com_m": 0.0},
        tether={"enabled": False},
    )  # fmt: skip
    d = pool.data
    pool.vehicle.set_pose(d, np.array([0.0, 0.0, 1.0]), yaw)
    pool.mj.mj_forward(pool.model, d)
    rot = pool.vehicle.rotation(d)
    d.qvel[pool.vehicle.qvel : pool.vehicle.qvel + 3] = rot @ np.asarray(vel_body, float)
    d.qvel[pool.vehicle.qvel + 3 : pool.vehicle.qvel + 6] = omega
    return cfg, pool


def _kinetic_energy(cfg, pool):
    """Rigid plus added-mass kinetic energy, 1/2 nu^T (M_RB + M_A) nu, body frame."""
    veh = cfg["vehicle"]
    _, rot, vel, omega = pool.vehicle.state(pool.data)
    nu = np.concatenate([rot.T @ vel, omega])
    m = np.concatenate([[veh["mass_kg"]] * 3, veh["inertia_kgm2"]]) + np.asarray(veh["added_mass"])
    return 0.5 * float(nu @ (m * nu))


def test_added_mass_coriolis_conserves_energy_in_free_coasting():
    """Fossen's C_A(nu) does no work: with surge and sway added masses apart, a body
    coasting with every velocity component keeps its total kinetic energy while its
    motion couples (the Munk moment turns it)."""
    drift = {}
    for name in ("C_A", "without"):
        cfg, pool = _coasting_pool([0.3, -0.2, 0.1], [0.2, -0.3, 0.5])
        veh, m, d = pool.vehicle, pool.model, pool.data
        if name == "without":  # the same inertia, the Coriolis terms dropped
            veh.added = [0.0] * 6
        e0 = _kinetic_energy(cfg, pool)
        energies, omegas = [], []
        for _ in range(int(round(5.0 / m.opt.timestep))):
            veh.apply_forces(d)
            pool.mj.mj_step(m, d)
            energies.append(_kinetic_energy(cfg, pool))
            omegas.append(veh.body_rates(d).copy())
        pool.close()
        drift[name] = np.abs(np.array(energies) - e0).max() / e0
        # The motion is not trivially constant: the body rates change by far more.
        assert np.ptp(np.array(omegas), axis=0).max() > 0.1
    # Conserved up to the explicit 5 ms step's first-order error (0.3 % measured);
    # without the terms the rotating added mass pumps energy in (45 % measured).
    assert drift["C_A"] <= 0.01
    assert drift["without"] > 0.1


def test_surge_and_sway_added_masses_act_along_the_body_axes():
    """A body-frame push at any heading meets its own axis's added mass (the tendons
    follow the body axes)."""
    for yaw in (0.0, 0.7, 2.0):
        for axis in (0, 1):
            cfg, pool = _pool()
            pool.vehicle.set_pose(pool.data, np.array([0.0, 0.0, 1.0]), yaw)
            pool.mj.mj_forward(pool.model, pool.data)
            force = np.zeros(6)
            force[axis] = 10.0
            _push(pool, force, 0.2, forces=False)
            _, rot, vel, _ = pool.vehicle.state(pool.data)
            pool.close()
            expected = 10.0 / (cfg["vehicle"]["mass_kg"] + cfg["vehicle"]["added_mass"][axis]) * 0.2
            assert (rot.T @ vel)[axis] == pytest.approx(expected, rel=3e-3)
