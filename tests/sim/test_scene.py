"""The generated MJCF pool: what the config asks for ends up in the compiled model."""

import numpy as np
import pytest

from coralplan.sim import corals, optics, scene
from coralplan.sim.episode import PoolSim, initial_frame
from coralplan.sim.manifest import build_manifest

from .simcfg import config


def test_scene_compiles_with_vehicle_targets_and_camera():
    sim = config(vehicle={"current_mps": [0.1, 0.0, 0.0]})["sim"]
    m = scene.compile_model(sim)
    rov = m.body(scene.VEHICLE)
    assert m.body_mass[rov.id] == pytest.approx(11.0)
    assert m.nu == 8
    np.testing.assert_allclose(m.actuator_ctrlrange, [[-28.0, 36.0]] * 8)
    cam = m.camera(scene.CAMERA)
    assert m.cam_fovy[cam.id] == pytest.approx(64.0)
    assert m.geom_fluid[m.geom(f"{scene.VEHICLE}_hull").id][0] == 1  # ellipsoid fluid model on
    np.testing.assert_allclose(m.opt.wind, [0.1, 0.0, 0.0])
    assert m.opt.density == pytest.approx(1000.0)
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
