"""The generated MJCF pool: what the config asks for ends up in the compiled model."""

import numpy as np
import pytest

from coralplan.sim import scene
from coralplan.sim.episode import PoolSim, initial_frame
from coralplan.sim.manifest import build_manifest
from coralplan.world import corals, optics

from .simcfg import config


def test_scene_compiles_with_vehicle_targets_and_camera():
    sim = config(vehicle={"mass_kg": 12.0, "thruster_tau_s": 0.05})["sim"]
    m = scene.compile_model(sim)
    rov = m.body(scene.VEHICLE)
    assert m.body_mass[rov.id] == pytest.approx(12.0)
    np.testing.assert_allclose(m.body_inertia[rov.id], sim["vehicle"]["inertia_kgm2"])
    assert m.nu == 8
    # Thrust targets within the T200 curve's ends (2.92 / 3.71 kgf at 12 V), lagged.
    np.testing.assert_allclose(m.actuator_ctrlrange, [[-28.6, 36.4]] * 8, atol=0.2)
    np.testing.assert_allclose(m.actuator_dynprm[:, 0], 0.05)
    cam = m.camera(scene.CAMERA)
    assert m.cam_fovy[cam.id] == pytest.approx(64.0)
    # No MuJoCo fluid forces: the damping is the published model, applied by the vehicle.
    assert m.opt.density == 0 and m.opt.viscosity == 0
    # Slide x, y, z + ball (a free joint would ignore the added-mass armature).
    assert [m.joint(f"{scene.VEHICLE}_{a}").type for a in "xyz"] == [2, 2, 2]
    assert m.joint(f"{scene.VEHICLE}_rot").type == 1
    for tid in corals.POOL_TARGETS:
        assert len([g for g in corals.geom_names(tid)]) == corals.N_PATCHES
        m.geom(corals.geom_names(tid)[0])  # named target-instance geoms exist


def test_lighting_levels_switch_lamps():
    m = scene.compile_model(config()["sim"])
    lamps = scene.lamp_ids(m)
    scene.apply_lighting(m, "lamps")
    on = m.light_diffuse[lamps].copy()
    scene.apply_lighting(m, "headlight")
    assert (on > m.light_diffuse[lamps]).all()
    assert m.vis.headlight.diffuse[0] == pytest.approx(
        optics.LIGHTING["headlight"].headlight_diffuse
    )


def test_turbidity_changes_the_frame_and_lighting_too():
    cfg = config(ci=True)["sim"]
    pool = PoolSim(cfg)
    try:
        row = build_manifest(cfg).iloc[0].to_dict()
        clear = initial_frame(pool, {**row, "turbidity": "clear"}).astype(float)
        high = initial_frame(pool, {**row, "turbidity": "high"}).astype(float)
        lamps = initial_frame(pool, {**row, "lighting": "lamps"}).astype(float)
        assert clear.std() > high.std()  # backscatter washes contrast out
        assert np.abs(lamps - clear).mean() > 1.0
    finally:
        pool.close()
