"""Waypoint geometry of the shared motion interface (no physics)."""

import numpy as np
import pytest

from coralplan.sim.mapper import Mapper, Obstacle, Pose, Workspace, look_yaw, vehicle_from_camera

from .simcfg import config

CAM = np.array([0.235, 0.0, 0.0])
TILT = 20.0


def _mapper(params=None, ws=None):
    p = params or config()["sim"]["mapper"]
    ws = ws or Workspace(np.array([-5.0, -3.0, 0.175]), np.array([5.0, 3.0, 1.9]))
    return Mapper(p, CAM, TILT, ws)


def _yaw_pose(yaw_deg, pos=(0.5, -0.2, 0.1)):
    y = np.radians(yaw_deg)
    return Pose(np.array(pos), np.array([np.cos(y / 2), 0, 0, np.sin(y / 2)]))


@pytest.mark.parametrize("yaw", [0.0, 37.0, -120.0])
def test_orbit_is_a_standoff_arc_in_the_target_frame(yaw):
    m = _mapper()
    tgt = _yaw_pose(yaw)
    start = tgt.to_world(np.array([1.0 * np.cos(np.radians(20)), 0, np.sin(np.radians(20))]))
    traj = m.plan("orbit", tgt, start)
    rel = traj.cam_target[1:]
    # Camera-to-target distance is the standoff everywhere on the arc.
    np.testing.assert_allclose(np.linalg.norm(rel, axis=1), 1.0, atol=1e-9)
    # Elevation equals the camera tilt: the target sits on the optical axis.
    elev = np.degrees(np.arcsin(rel[:, 2] / np.linalg.norm(rel, axis=1)))
    np.testing.assert_allclose(elev, TILT, atol=1e-9)
    az = np.degrees(np.unwrap(np.arctan2(rel[:, 1], rel[:, 0])))
    assert az[-1] - az[0] == pytest.approx(180.0)
    # Target-relative: the same waypoints in the target frame whatever its yaw.
    np.testing.assert_allclose(traj.cam_world, tgt.to_world(traj.cam_target), atol=1e-12)
    # Timing: constant speed along the arc.
    seg = np.linalg.norm(np.diff(traj.cam_world[1:], axis=0), axis=1) / np.diff(traj.times[1:])
    np.testing.assert_allclose(seg, 0.2, rtol=1e-9)


def test_patch_hovers_at_030_m():
    m = _mapper()
    tgt = _yaw_pose(0.0, pos=(0, 0, 0.2))
    start = np.array([1.0, 0.0, 0.55])
    traj = m.plan("patch", tgt, start)
    d = np.linalg.norm(traj.cam_world[1:] - tgt.pos, axis=1)
    np.testing.assert_allclose(d, 0.30, atol=1e-9)
    assert traj.times[-1] - traj.t_primitive == pytest.approx(10.0)


def test_patch_raises_elevation_to_clear_the_floor():
    m = _mapper()
    tgt = _yaw_pose(0.0, pos=(0, 0, 0.03))  # a flat encrusting colony
    traj = m.plan("patch", tgt, np.array([1.0, 0.0, 0.4]))
    cam = traj.cam_world[-1]
    assert np.linalg.norm(cam - tgt.pos) == pytest.approx(0.30)
    assert cam[2] >= 0.175 - 1e-9
    assert any("elevation raised" in n for n in traj.notes)


def test_survey_transect_axis_span_and_offset():
    m = _mapper()
    tgt = _yaw_pose(90.0, pos=(0, 0, 0.1))
    start = tgt.to_world(np.array([0.0, 0.9, 0.4]))
    traj = m.plan("survey", tgt, start)
    np.testing.assert_allclose(traj.survey_axis, [1, 0, 0])
    rel = traj.cam_target[1:]
    s = rel @ traj.survey_axis
    assert s.max() - s.min() == pytest.approx(4.4)
    np.testing.assert_allclose(rel[:, 1], 0.9)  # offset towards the start side
    np.testing.assert_allclose(rel[:, 2], 0.6)


def test_survey_shifts_to_fit_between_walls():
    ws = Workspace(np.array([-3.0, -3.0, 0.175]), np.array([3.0, 3.0, 1.9]))
    m = _mapper(ws=ws)
    tgt = _yaw_pose(0.0, pos=(2.0, 0.0, 0.1))
    traj = m.plan("survey", tgt, np.array([1.0, 0.5, 0.5]))
    veh = vehicle_from_camera(traj.cam_world, look_yaw(traj.cam_world, tgt.pos), CAM)
    assert ws.feasible(veh[1:]).all()
    s = traj.cam_target[1:, 0]
    assert s.max() - s.min() == pytest.approx(4.4)
    assert any("shifted" in n for n in traj.notes)


def test_orbit_is_cut_by_another_colony_and_prefers_the_longer_side():
    # A colony 1.4 m from the target at azimuth +60 deg blocks the ccw sweep early.
    tgt = _yaw_pose(0.0, pos=(0, 0, 0.1))
    other = Obstacle(
        np.array([1.4 * np.cos(np.radians(60)), 1.4 * np.sin(np.radians(60)), 0.1]), 0.2
    )
    ws = Workspace(np.array([-5.0, -3.0, 0.175]), np.array([5.0, 3.0, 1.9]), (other,), 0.31, 0.35)
    traj = _mapper(ws=ws).plan("orbit", tgt, tgt.to_world(np.array([0.94, 0, 0.34])))
    veh = vehicle_from_camera(traj.cam_world, look_yaw(traj.cam_world, tgt.pos), CAM)
    assert ws.feasible(veh[1:]).all()
    rel = traj.cam_target[1:]
    az = np.degrees(np.unwrap(np.arctan2(rel[:, 1], rel[:, 0])))
    assert az[-1] < az[0]  # went clockwise, away from the colony
    assert any("clockwise" in n for n in traj.notes)


def test_unsupported_primitive_has_no_motion():
    with pytest.raises(ValueError, match="top_view"):
        _mapper().plan("top_view", _yaw_pose(0.0), np.array([1.0, 0, 0.5]))
