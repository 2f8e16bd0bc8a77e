"""Quaternion <-> rotation-matrix conversions shared by the simulator and the hardware logs."""

import numpy as np
from scipy.spatial.transform import Rotation

from coralplan.scoring.geometry import mat_to_quat, quat_to_mat


def test_one_and_many_quaternions_give_the_same_rotations():
    quats = np.random.default_rng(0).normal(size=(50, 4))  # not normalised on purpose
    many = quat_to_mat(quats)
    one_by_one = np.stack([quat_to_mat(q) for q in quats])
    np.testing.assert_allclose(many, one_by_one, atol=1e-15)
    xyzw = np.concatenate([quats[:, 1:], quats[:, :1]], axis=1)
    np.testing.assert_allclose(many, Rotation.from_quat(xyzw).as_matrix(), atol=1e-12)
    assert quat_to_mat(quats.reshape(5, 10, 4)).shape == (5, 10, 3, 3)


def test_matrix_to_quaternion_round_trip_with_nonnegative_w():
    rot = Rotation.random(40, random_state=2).as_matrix()
    quats = mat_to_quat(rot)
    assert quats.shape == (40, 4) and np.all(quats[:, 0] >= 0)
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_to_mat(quats), rot, atol=1e-12)
    assert mat_to_quat(rot[0]).shape == (4,)
    # A half turn about z: w = 0 exactly; the sign convention keeps w >= 0.
    half_turn = np.diag([-1.0, -1.0, 1.0])
    np.testing.assert_allclose(np.abs(mat_to_quat(half_turn)), [0, 0, 0, 1], atol=1e-12)
