"""The coral asset library: MJCF compiles, geometry is deterministic and
consistent with what MuJoCo renders, and colours follow health."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest
from scipy.spatial import cKDTree

from coralplan.world import corals
from coralplan.world.corals import GROWTH_FORMS, HEALTH_STATES, N_PATCHES, POOL_TARGETS, Colony


@pytest.mark.parametrize("form", GROWTH_FORMS)
def test_every_growth_form_compiles_and_matches_geometry(form):
    colony = Colony(form, "partial_bleaching", seed=11, scale=0.35)
    model = mujoco.MjModel.from_xml_string(colony.mjcf_model("c"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    world = []
    for name in corals.geom_names("c"):
        g = model.geom(name)
        mesh = model.geom_dataid[g.id]
        adr, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        rot = data.geom_xmat[g.id].reshape(3, 3)
        world.append(model.mesh_vert[adr : adr + n] @ rot.T + data.geom_xpos[g.id])
    world = np.concatenate(world)
    # The body sits at the origin with no rotation: MuJoCo's compiled mesh lies
    # exactly on the colony's body-frame vertices (the reference geometry).
    lo, hi = colony.vertices.min(0), colony.vertices.max(0)
    np.testing.assert_allclose(world.min(0), lo, atol=1e-6)
    np.testing.assert_allclose(world.max(0), hi, atol=1e-6)
    tree = cKDTree(colony.vertices)
    assert tree.query(world)[0].max() < 1e-6
    assert cKDTree(world).query(colony.vertices[np.unique(colony.faces)])[0].max() < 1e-6
    assert colony.triangles().shape == (len(colony.faces), 3, 3)
    assert abs(colony.footprint_radius - 0.175) < 1e-3
    assert 0 < colony.height
    ref = colony.reference_point()
    assert np.all(np.linalg.norm(colony.vertices - ref, axis=1) <= colony.bounding_radius + 1e-12)
    assert model.site("c_ref").id >= 0
    assert np.bincount(colony.face_patch, minlength=N_PATCHES).min() > 0


def test_geometry_is_deterministic_and_seed_dependent():
    a = Colony("branching", seed=3).mjcf_assets("a")
    assert a == Colony("branching", seed=3).mjcf_assets("a")
    assert a != Colony("branching", seed=4).mjcf_assets("a")


def test_mocap_body_and_prefix():
    c = Colony("massive", seed=1)
    xml = (
        f"<mujoco><asset>{c.mjcf_assets('m1')}</asset><worldbody>"
        f"{c.mjcf_body('t1', pos=(1, 2, 0), yaw=0.5, prefix='m1', mocap=True)}"
        f"{c.mjcf_body('t2', pos=(-1, 0, 0), prefix='m1')}</worldbody></mujoco>"
    )
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.nmocap == 1
    assert model.body("t1").mocapid[0] == 0
    np.testing.assert_allclose(model.body("t1").pos, [1, 2, 0])


def _whiteness(rgba):
    rgb = rgba[:, :3]
    return float(rgb.min(axis=1).mean())


def _saturation(rgba):
    rgb = rgba[:, :3]
    return float((rgb.max(axis=1) - rgb.min(axis=1)).mean())


def test_health_drives_colour():
    stats = {h: [] for h in HEALTH_STATES}
    for seed in range(40):
        c = Colony("table", seed=seed)
        for h in HEALTH_STATES:
            stats[h].append(c.rgba(h))
    white = {h: np.mean([_whiteness(x) for x in v]) for h, v in stats.items()}
    sat = {h: np.mean([_saturation(x) for x in v]) for h, v in stats.items()}
    assert white["healthy"] < white["partial_bleaching"] < white["severe_bleaching"]
    assert white["dead"] < white["partial_bleaching"]
    # Dead skeleton is grey-green: less saturated than living pigment.
    assert sat["dead"] < sat["healthy"]
    # Partial bleaching always leaves both white and pigmented patches.
    for rgba in stats["partial_bleaching"]:
        is_white = rgba[:, :3].min(axis=1) > 0.8
        assert 0 < is_white.sum() < N_PATCHES


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="growth form"):
        Colony("cauliflower")
    with pytest.raises(ValueError, match="health"):
        Colony("massive", "sick")
    with pytest.raises(ValueError, match="scale"):
        Colony("massive", scale=0)


def test_pool_targets():
    assert list(POOL_TARGETS) == ["T1", "T2", "T3", "T4"]
    assert len({c.growth_form for c in POOL_TARGETS.values()}) == 4
    assert len({c.health for c in POOL_TARGETS.values()}) == 4
    assert POOL_TARGETS["T1"].mjcf_assets("x") == Colony(
        "massive", "healthy", 101, 0.40
    ).mjcf_assets("x")
