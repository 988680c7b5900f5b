"""Relative poses (eqn 6) against known motions; which poses are home; the mean home frame."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure import poses
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
from ThreePlanesWorkbench.core.errors import InputError


def test_relative_poses_are_eqn6():
    rng = np.random.default_rng(12)
    mTb = pose_to_matrix([100, 200, -50, 30, 10, -70])
    bTp = pose_to_matrix(np.column_stack([rng.uniform(-5, 5, (6, 3)), rng.uniform(-8, 8, (6, 3))]))
    bTp[0] = np.eye(4)
    mTp = mTb @ bTp
    out = poses.relative_poses(mTp, np.arange(6) == 0)
    np.testing.assert_allclose(out, bTp, atol=1e-12)


def test_several_home_measurements_are_averaged_as_rotations():
    # Two home frames rotated +-40 deg about z from the true home. Their
    # element-wise mean is no rotation (its columns shrink by cos 40 deg); the
    # rotation mean is exactly the middle.
    mTb = pose_to_matrix([10, 20, 30, 0, 0, 0])
    turn = np.stack([pose_to_matrix([1, 0, 0, 40, 0, 0]), pose_to_matrix([-1, 0, 0, -40, 0, 0])])
    homes = mTb @ turn
    move = mTb @ pose_to_matrix([3, 2, 1, 5, 6, 7])
    out = poses.relative_poses(np.concatenate([homes, move[None]]), [True, True, False])
    np.testing.assert_allclose(out[2], pose_to_matrix([3, 2, 1, 5, 6, 7]), atol=1e-12)
    np.testing.assert_allclose(out[0], turn[0], atol=1e-12)
    naive = homes[:, :3, :3].mean(axis=0)
    assert abs(np.linalg.det(naive) - 1) > 0.3          # why element-wise is wrong
    with pytest.raises(InputError, match="no home measurement"):
        poses.relative_poses(homes, [False, False])


def test_single_home_is_exactly_the_identity():
    T = pose_to_matrix(np.array([[10, 20, 30, 40, 50, 60], [1, 2, 3, 4, 5, 6.0]]))
    out = poses.relative_poses(T, [True, False])
    assert np.array_equal(out[0], np.eye(4))


def test_home_poses_are_pose_zero_and_zero_displacements():
    motors = {0: np.zeros(6), 1: np.ones(6), 2: np.zeros(6)}
    assert poses.home_poses([0, 1, 2, 3]).tolist() == [True, False, False, False]
    assert poses.home_poses([0, 1, 2, 3], motors).tolist() == [True, False, True, False]


def test_mean_transform_is_invariant_and_orthonormal():
    rng = np.random.default_rng(17)
    R = Rotation.from_rotvec(rng.normal(0, 0.01, (5, 3))).as_matrix()
    T = np.zeros((5, 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R, rng.normal(size=(5, 3)), 1
    M = poses.mean_transform(T)
    np.testing.assert_allclose(M[:3, :3] @ M[:3, :3].T, np.eye(3), atol=1e-14)
    G = pose_to_matrix([0, 0, 0, 30, 20, 10])
    MG = poses.mean_transform(G @ T)                  # a common motion moves the mean with it
    np.testing.assert_allclose(MG, G @ M, atol=1e-12)
    np.testing.assert_allclose(invert_transform(M) @ M, np.eye(4), atol=1e-14)
