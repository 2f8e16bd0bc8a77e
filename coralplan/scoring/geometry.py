"""Target-relative viewing geometry of a camera (shared by sim and hardware).

World frame z is up. The target-relative azimuth is measured about the
target's vertical axis in the target's own frame, so it does not depend on
where the colony sits in the pool.
"""

from __future__ import annotations

import numpy as np


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrices from (..., 4) quaternions in (w, x, y, z) order."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        # One quaternion (the simulator's control loop): plain scalar arithmetic, about
        # five times faster than the stacked form below.
        w, x, y, z = q / np.linalg.norm(q)
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def mat_to_quat(rot: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 4) unit quaternions (w, x, y, z), w >= 0."""
    import mujoco

    mats = np.asarray(rot, float).reshape(-1, 9)
    quats = np.zeros((len(mats), 4))
    for mat, quat in zip(mats, quats, strict=True):
        mujoco.mju_mat2Quat(quat, mat)
    quats *= np.where(quats[:, :1] < 0, -1.0, 1.0)
    return quats.reshape(*np.shape(rot)[:-2], 4)


def relative_position(cam_pos: np.ndarray, tgt_pos: np.ndarray, tgt_quat: np.ndarray) -> np.ndarray:
    """Camera position in the target frame, (N, 3)."""
    rot = quat_to_mat(tgt_quat)
    delta = np.asarray(cam_pos, float) - np.asarray(tgt_pos, float)
    return np.einsum("nji,nj->ni", rot, delta)


def camera_target_distance(cam_pos: np.ndarray, tgt_pos: np.ndarray) -> np.ndarray:
    """Distance from the camera optical centre to the target reference point."""
    return np.linalg.norm(np.asarray(cam_pos, float) - np.asarray(tgt_pos, float), axis=-1)


def target_azimuth_deg(
    cam_pos: np.ndarray, tgt_pos: np.ndarray, tgt_quat: np.ndarray
) -> np.ndarray:
    """Azimuth of the camera about the target's vertical axis, in (-180, 180]."""
    rel = relative_position(cam_pos, tgt_pos, tgt_quat)
    az = np.degrees(np.arctan2(rel[:, 1], rel[:, 0]))
    return np.where(az <= -180.0, az + 360.0, az)


def survey_axis_position(
    cam_pos: np.ndarray, tgt_pos: np.ndarray, tgt_quat: np.ndarray, axis_target_frame
) -> np.ndarray:
    """Target-relative camera position projected on the commanded survey axis.

    `axis_target_frame` is the commanded transect direction in the target frame
    (it is normalised here). Returns NaN when no axis is given.
    """
    n = len(np.atleast_2d(cam_pos))
    if axis_target_frame is None:
        return np.full(n, np.nan)
    axis = np.asarray(axis_target_frame, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return relative_position(cam_pos, tgt_pos, tgt_quat) @ axis
