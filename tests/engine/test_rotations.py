"""RPY convention of SPEC.md section 1 against hand-built elementary rotations."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure import rotations


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@pytest.mark.parametrize("angles", [(10, 20, 30), (-170, 89.9, 45), (0, -90, 0), (120, -45, -160)])
def test_matrix_is_rz_ry_rx(angles):
    phi, theta, psi = np.radians(angles)
    expected = rz(phi) @ ry(theta) @ rx(psi)
    np.testing.assert_allclose(rotations.rpy_to_matrix(angles), expected, atol=1e-15)


def test_round_trip_vectorised_and_near_gimbal_lock():
    rng = np.random.default_rng(1)
    angles = np.column_stack([rng.uniform(-179, 179, 500), rng.uniform(-89.999, 89.999, 500),
                              rng.uniform(-179, 179, 500)])
    back = rotations.matrix_to_rpy(rotations.rpy_to_matrix(angles))
    np.testing.assert_allclose(back, angles, atol=1e-6)


def test_gimbal_lock_reproduces_the_matrix():
    R = rotations.rpy_to_matrix([30, 90, 10])
    np.testing.assert_allclose(rotations.rpy_to_matrix(rotations.matrix_to_rpy(R)), R, atol=1e-12)


def test_transform_inverse_and_pose_round_trip():
    pose = np.array([[1.0, -2.0, 3.0, 5.0, -6.0, 7.0], [0.5, 0, 0, 0, 0, 90]])
    T = rotations.pose_to_matrix(pose)
    np.testing.assert_allclose(T @ rotations.invert_transform(T), np.broadcast_to(np.eye(4), T.shape),
                               atol=1e-14)
    np.testing.assert_allclose(rotations.matrix_to_pose(T), pose, atol=1e-12)
