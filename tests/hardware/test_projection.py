"""Axis conversion and the projected reference mask against a known camera."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coralplan.hardware import projection as P
from coralplan.hardware.logformat import TargetGeometry
from coralplan.world import camera, corals

from .conftest import R_VEHICLE_CAMERA, calibration, square_geometry


def test_motive_y_up_round_trip_and_up_axis():
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(5, 3))
    rot = Rotation.random(5, random_state=1).as_matrix()
    p_m, q_m = P.world_to_mocap(pos, rot)
    p_w, r_w = P.mocap_to_world(p_m, q_m, "y")
    np.testing.assert_allclose(p_w, pos, atol=1e-12)
    np.testing.assert_allclose(r_w, rot, atol=1e-12)
    # Motive's +Y (up) is the world's +Z.
    up, _ = P.mocap_to_world(np.array([[0.0, 1.0, 0.0]]), np.array([[0, 0, 0, 1.0]]), "y")
    np.testing.assert_allclose(up, [[0, 0, 1]])


def test_square_projects_to_its_known_footprint():
    calib = calibration()
    cam_pos, cam_rot = P.camera_pose(np.zeros((1, 3)), np.eye(3)[None], calib)
    np.testing.assert_allclose(cam_pos[0], [0.2, 0, 0])
    np.testing.assert_allclose(cam_rot[0], R_VEHICLE_CAMERA)
    mask = P.project_mask(
        square_geometry(), np.array([1.2, 0, 0]), np.eye(3), cam_pos[0], cam_rot[0], calib
    )
    ys, xs = np.nonzero(mask)
    assert (ys.min(), ys.max(), xs.min(), xs.max()) == (50, 70, 70, 90)


def test_distortion_matches_opencv_and_is_clipped_to_the_image():
    calib = calibration(dist=(-0.3, 0.05, 0.0, 0.0, 0.0))
    cam_pos, cam_rot = P.camera_pose(np.zeros((1, 3)), np.eye(3)[None], calib)
    # A small square off-centre: its mask centre is where OpenCV puts its centre.
    centre = np.array([1.2, 0.25, 0.15])
    mask = P.project_mask(square_geometry(0.01), centre, np.eye(3), cam_pos[0], cam_rot[0], calib)
    pt_cam = (centre - cam_pos[0]) @ cam_rot[0]
    uv, _ = cv2.projectPoints(pt_cam[None], np.zeros(3), np.zeros(3), calib.camera_matrix,
                              calib.dist_coeffs)  # fmt: skip
    ys, xs = np.nonzero(mask)
    assert xs.mean() == pytest.approx(uv[0, 0, 0], abs=0.6)
    assert ys.mean() == pytest.approx(uv[0, 0, 1], abs=0.6)
    # A huge square straddling the image fills it (clipped), a square behind the
    # camera draws nothing.
    big = P.project_mask(square_geometry(5.0), np.array([1.2, 0, 0]), np.eye(3),
                         cam_pos[0], cam_rot[0], calib)  # fmt: skip
    assert big.shape == (120, 160) and big.all()
    behind = P.project_mask(square_geometry(), np.array([-1.0, 0, 0]), np.eye(3),
                            cam_pos[0], cam_rot[0], calib)  # fmt: skip
    assert not behind.any()


def test_triangle_crossing_the_near_plane_is_clipped_not_dropped():
    calib = calibration()
    cam_pos, cam_rot = P.camera_pose(np.zeros((1, 3)), np.eye(3)[None], calib)
    # A floor strip from behind the camera to 2 m ahead, 0.3 m below the lens.
    v = np.array([[-0.5, -0.2, -0.3], [2.0, -0.2, -0.3], [2.0, 0.2, -0.3], [-0.5, 0.2, -0.3]])
    geom = TargetGeometry("T", np.zeros(3), v, np.array([[0, 1, 2], [0, 2, 3]]))
    mask = P.project_mask(geom, np.zeros(3), np.eye(3), cam_pos[0], cam_rot[0], calib)
    assert mask[-1].any() and not mask[0].any()  # bottom rows filled, top rows empty


def test_valid_radius_of_barrel_distortion():
    assert P.valid_normalised_radius(calibration()) > 3.0
    r = P.valid_normalised_radius(calibration(dist=(-0.3, 0.0, 0, 0, 0)))
    assert r == pytest.approx(1 / np.sqrt(0.9), rel=1e-2)  # d/dr r(1 - 0.3 r^2) = 0


@pytest.mark.parametrize("supersample", [1, 4])
def test_same_reference_mask_as_the_simulator_without_distortion(supersample):
    """The hardware projection reproduces the simulator's, pixel for pixel."""
    colony = corals.POOL_TARGETS["T2"]  # branching: thin structures
    k = camera.intrinsics_cv(64.0, 160, 120)
    calib = calibration()
    calib.camera_matrix = k
    geom = TargetGeometry("T2", colony.reference_point(), colony.vertices, colony.faces)
    # Camera 1 m from the colony, looking at its reference point along +x.
    cam_pos = np.array([-1.0, 0.05, 0.3])
    r_cv = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    ours = P.project_mask(geom, np.zeros(3), np.eye(3), cam_pos, r_cv, calib, None, supersample)
    xmat = r_cv @ P.OPENCV_TO_MUJOCO_CAM
    sims = camera.project_mask(colony.triangles(), cam_pos, xmat, k, (120, 160), supersample)
    assert ours.sum() > 100
    np.testing.assert_array_equal(ours, sims)


@pytest.mark.parametrize("f", [2, 3, 4, 5])
def test_majority_vote_is_the_block_sum(f):
    rng = np.random.default_rng(f)
    for p in (0.05, 0.5, 0.95):
        big = (rng.random((7 * f, 9 * f)) < p).astype(np.uint8)
        block = big.reshape(7, f, 9, f).sum(axis=(1, 3)) * 2 >= f * f
        assert np.array_equal(camera._majority(big, f), block)


def test_projection_is_opencv_projection_bit_for_bit():
    # The reference mask's projection replaces cv2.projectPoints: the fixed-point
    # vertices, so every mask, stay the same only if every bit does.
    rng = np.random.default_rng(0)
    n = 100_000
    near = np.column_stack([rng.normal(0, 50, (n, 2)), rng.uniform(camera.NEAR_M, 0.05, n)])
    far = np.column_stack([rng.normal(0, 3, (n, 2)), rng.uniform(0.05, 20.0, n)])
    plane = np.column_stack([rng.normal(0, 1, (n, 2)), np.ones(n)])
    dists = [None] + [rng.normal(0, 0.1, m) for m in (4, 5, 8, 12, 14)]
    for f in (1, 4):
        k = camera.intrinsics_cv(64.0, 160 * f, 120 * f)
        k[1, 1] *= 1.01
        for pts in (near, far, plane):
            for dist in dists:
                uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), k, dist)
                ours = camera._project_points(pts, k, dist)
                assert np.array_equal(ours.view(np.int64), uv.reshape(-1, 2).view(np.int64))
