"""The vehicle cannot pass through a wall or a colony: pushed at one, it stops at the contact."""

import numpy as np
import pytest

from coralplan.sim import scene
from coralplan.sim.episode import PoolSim
from coralplan.world import corals

from .simcfg import config

PUSH_N = 15.0  # about three times the thrust a primitive needs, far below the 8 x 36 N available
PUSH_S = 8.0  # long enough to arrive against the published damping
DEPTH_HOLD_N = 8.0


@pytest.fixture(scope="module")
def pool():
    p = PoolSim(config(ci=True)["sim"])
    yield p
    p.close()


def _push(pool, start, yaw, force):
    """Place the vehicle at `start` facing `yaw`, push it with `force` (world, N) for
    PUSH_S seconds with buoyancy and damping on. Returns (vehicle positions, names of geoms the hull
    touched, deepest hull contact penetration in m)."""
    m, d = pool.model, pool.data
    pool.mj.mj_resetData(m, d)
    pool.vehicle.set_pose(d, np.asarray(start, float), yaw)
    pool.mj.mj_forward(m, d)
    body = pool.vehicle.body
    touched, path, depth = set(), [], 0.0
    for _ in range(int(PUSH_S / m.opt.timestep)):
        pool.vehicle.apply_forces(d)
        d.xfrc_applied[body, :3] += force
        pool.mj.mj_step(m, d)
        path.append(np.array(d.xpos[body]))
        for c in d.contact[: d.ncon]:
            for g, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if m.geom_bodyid[g] == body and m.geom(other).name != "floor":
                    touched.add(m.geom(other).name)
                    depth = max(depth, -float(c.dist))
    return np.array(path), touched, depth


def test_colony_geoms_collide_only_through_the_hidden_hull():
    m = scene.compile_model(config()["sim"])
    for tid in corals.POOL_TARGETS:
        hull = m.geom(f"{tid}_collision")
        assert m.geom_contype[hull.id] == 1 and m.geom_conaffinity[hull.id] == 1
        assert m.geom_group[hull.id] == corals.COLLISION_GROUP  # not rendered or segmented
        for name in corals.geom_names(tid):
            g = m.geom(name)
            assert m.geom_contype[g.id] == 0 and m.geom_conaffinity[g.id] == 0
    assert m.geom_contype[m.geom(f"{scene.VEHICLE}_hull").id] == 1


def test_vehicle_stops_at_a_wall(pool):
    sim = pool.sim
    half_len = sim["vehicle"]["size_m"][0] / 2
    wall_x = sim["pool"]["length_m"] / 2
    path, touched, depth = _push(pool, [wall_x - 1.0, 0.0, 1.0], 0.0, np.array([PUSH_N, 0, 0]))
    assert touched == {"wall_xpos"} and depth < 0.01
    # Never through the wall (a few mm of contact penetration), and it got there.
    assert path[:, 0].max() < wall_x - half_len + 0.01
    assert path[-1, 0] > wall_x - half_len - 0.05
    assert abs(path[-1, 0] - path[-int(0.5 / pool.model.opt.timestep), 0]) < 0.005  # at rest


@pytest.mark.parametrize("tid", sorted(corals.POOL_TARGETS))
def test_vehicle_stops_at_a_colony(pool, tid):
    """Drive the hull, bottom just above the floor, straight at a colony's centre, with a
    downward force standing in for depth hold."""
    colony = corals.POOL_TARGETS[tid]
    centre = np.array(pool.data.xpos[pool.targets[tid].body])
    half = np.asarray(pool.sim["vehicle"]["size_m"]) / 2
    # Approach from the pool-centre side, so no wall or other colony is in the way.
    to_centre = -centre[:2] / np.linalg.norm(centre[:2])
    start = np.array([*(centre[:2] + 1.2 * to_centre), half[2] + 0.02])
    yaw = float(np.arctan2(-to_centre[1], -to_centre[0]))
    force = np.array([*(-PUSH_N * to_centre), -DEPTH_HOLD_N])
    path, touched, depth = _push(pool, start, yaw, force)
    assert touched == {f"{tid}_collision"}
    assert depth < 0.01  # the hull never sinks into the colony
    gap = np.linalg.norm(path[:, :2] - centre[:2], axis=1)
    bottom = path[:, 2] - half[2]
    # Never through it: wherever the vehicle centre is over the colony, the hull is on top.
    over = gap < 0.5 * colony.footprint_radius
    assert (bottom[over] > colony.height - 0.01).all()
    if colony.height >= 0.1:
        # Taller than the hull's low front edge can climb: it stops at the front face.
        # Without the hull geom it would run through the centre (gap -> 0) and on.
        assert gap.min() > half[0] + 0.5 * colony.footprint_radius
        assert gap[-1] < half[0] + colony.footprint_radius + 0.05  # and it got there
