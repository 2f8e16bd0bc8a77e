"""Frames, poses and the projected reference mask of the registered target geometry.

Camera convention here is OpenCV's (x right, y down, z forward). The episode
log stores MuJoCo's camera convention (looking along -z, y up):
R_mujoco = R_opencv @ diag(1, -1, -1).
"""

from __future__ import annotations

import numpy as np

from coralplan.hardware.logformat import Y_UP_TO_Z_UP, Calibration, TargetGeometry
from coralplan.scoring.geometry import mat_to_quat, quat_to_mat
from coralplan.world.camera import project_camera_triangles

OPENCV_TO_MUJOCO_CAM = np.diag([1.0, -1.0, -1.0])


def xyzw_to_wxyz(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def mocap_to_world(pos: np.ndarray, quat_xyzw: np.ndarray, up_axis: str):
    """Motive positions/quaternions -> world (z up) positions and rotation matrices."""
    rot = quat_to_mat(xyzw_to_wxyz(quat_xyzw))
    pos = np.asarray(pos, float)
    if up_axis == "z":
        return pos, rot
    a = Y_UP_TO_Z_UP
    return pos @ a.T, a @ rot @ a.T


def world_to_mocap(pos: np.ndarray, rot: np.ndarray, up_axis: str = "y"):
    """Inverse of `mocap_to_world`: world positions/rotations -> Motive (pos, quat_xyzw)."""
    pos = np.asarray(pos, float)
    rot = np.asarray(rot, float)
    if up_axis == "y":
        a = Y_UP_TO_Z_UP
        pos, rot = pos @ a, a.T @ rot @ a
    wxyz = mat_to_quat(rot)
    return pos, np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def camera_pose(veh_pos: np.ndarray, veh_rot: np.ndarray, calib: Calibration):
    """World camera optical centres (n,3) and OpenCV camera-to-world rotations (n,3,3)."""
    r_vc = quat_to_mat(calib.q_vehicle_camera)
    cam_pos = veh_pos + np.einsum("nij,j->ni", veh_rot, calib.t_vehicle_camera)
    cam_rot = np.einsum("nij,jk->nik", veh_rot, r_vc)
    return cam_pos, cam_rot


def valid_normalised_radius(calib: Calibration) -> float:
    """Largest normalised image radius where the radial distortion stays monotonic.

    Beyond it the polynomial folds back and far-off geometry would be drawn into
    the image; points are clamped to this radius before distortion.
    """
    k = np.zeros(14)
    d = np.asarray(calib.dist_coeffs, float).ravel()
    k[: d.size] = d
    k1, k2, k3 = k[0], k[1], k[4]
    num = [k1, k2, k3]
    den = [k[5], k[6], k[7]]
    fx, fy = calib.camera_matrix[0, 0], calib.camera_matrix[1, 1]
    corner = np.hypot(calib.width / fx, calib.height / fy)  # generous bound of the image
    r = np.linspace(0.0, 4.0 * corner + 1.0, 4001)
    r2 = r * r
    radial = (1 + num[0] * r2 + num[1] * r2**2 + num[2] * r2**3) / (
        1 + den[0] * r2 + den[1] * r2**2 + den[2] * r2**3
    )
    rd = r * radial
    bad = np.flatnonzero(np.diff(rd) <= 0)
    return float(r[bad[0]]) if bad.size else float(r[-1])


def project_mask(
    geometry: TargetGeometry,
    tgt_pos: np.ndarray,
    tgt_rot: np.ndarray,
    cam_pos: np.ndarray,
    cam_rot_cv: np.ndarray,
    calib: Calibration,
    r_max: float | None = None,
    supersample: int = 1,
) -> np.ndarray:
    """Reference mask (H, W) bool: union of the projected triangles, clipped to the image.

    The simulator's projection (`coralplan.world.camera.project_camera_triangles`: near
    clipping, one `fillConvexPoly` per triangle, `supersample` as
    `sim.camera.ref_supersample`) with the calibration's intrinsics and distortion;
    points are clamped to the distortion's valid radius `r_max` before distorting.
    """
    world = tgt_pos + geometry.vertices @ tgt_rot.T
    cam = (world - cam_pos) @ cam_rot_cv  # = R^T (X - c), row-wise
    r_max = valid_normalised_radius(calib) if r_max is None else r_max
    return project_camera_triangles(
        cam[geometry.triangles],
        np.asarray(calib.camera_matrix, float),
        (calib.height, calib.width),
        supersample,
        dist=np.asarray(calib.dist_coeffs, float),
        r_max=r_max,
    )
