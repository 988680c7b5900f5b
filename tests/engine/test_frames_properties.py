"""Property-based tests (hypothesis): random non-orthogonal planes and rigid motions."""
import warnings

import numpy as np
from hypothesis import assume, given, settings, strategies as st
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure import frames
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.poses import relative_poses
from ThreePlanesWorkbench.engine.measure.rotations import (invert_transform, matrix_to_pose,
                                                           pose_to_matrix)
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints

unit = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.2).map(lambda v: v / np.linalg.norm(v))
position = st.tuples(*[st.floats(-200, 200, allow_nan=False)] * 3).map(np.array)
seeds = st.integers(0, 2 ** 31)
motion = st.tuples(*[st.floats(-500, 500)] * 3, st.floats(-180, 180), st.floats(-89, 89),
                   st.floats(-180, 180)).map(lambda v: pose_to_matrix(np.array(v)))


def well_shaped(n_a, n_b, n_g):
    """At least 15 deg between any two planes and gamma 15 deg out of the alpha-beta normal plane."""
    geo = frames.frame_geometry(n_a, n_b, n_g)
    return min(geo["angle_ab"], geo["angle_ag"], geo["angle_bg"], geo["out_of_plane"]) > 15


def points_on(normal, anchor, rng, n):
    helper = np.eye(3)[np.argmin(np.abs(normal))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    ab = rng.uniform(-30, 30, (n, 2))
    return anchor + ab[:, :1] * u + ab[:, 1:] * v


def measurements_of(planes, pose=0):
    m = Measurements()
    for name, (xyz, normal) in planes.items():
        m.add(PlanePoints(pose, name, xyz, np.tile(normal, (len(xyz), 1))))
    return m


@settings(max_examples=40, deadline=None)
@given(unit, unit, unit, position, position, position, seeds)
def test_frame_axes_and_origin_satisfy_the_definition(n_a, n_b, n_g, p_a, p_b, p_g, seed):
    assume(well_shaped(n_a, n_b, n_g))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ThreePlanesWarning)
        T = frames.platform_frame(p_a, n_a, p_b, n_b, p_g, n_g)
    R, o = T[:3, :3], T[:3, 3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) > 0
    # The origin lies on all three planes (scale of the positions: 200 mm).
    for n, p in ((n_a, p_a), (n_b, p_b), (n_g, p_g)):
        assert abs(n @ (o - p)) < 1e-11 * max(1.0, np.abs(o).max())
    np.testing.assert_allclose(R[:, 2], n_a, atol=1e-15)               # Z = n_alpha
    assert abs(R[:, 0] @ n_b) < 1e-14                                 # X along alpha ^ beta
    assert R[:, 0] @ np.cross(n_b, n_a) > 0                           # X ~ n_beta x n_alpha


@settings(max_examples=40, deadline=None)
@given(unit, unit, unit, position, motion, seeds)
def test_rigid_motion_of_all_points_moves_the_frame_by_that_motion(n_a, n_b, n_g, corner, G,
                                                                   seed):
    assume(well_shaped(n_a, n_b, n_g))
    rng = np.random.default_rng(seed)
    planes = {name: (points_on(n, corner, rng, 5), n)
              for name, n in (("alpha", n_a), ("beta", n_b), ("gamma", n_g))}
    moved = {name: (xyz @ G[:3, :3].T + G[:3, 3], G[:3, :3] @ n)
             for name, (xyz, n) in planes.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ThreePlanesWarning)
        T = measured_frames(measurements_of(planes))[0]
        TG = measured_frames(measurements_of(moved))[0]
    # Tolerance: coordinates up to ~900 mm, double precision ~1e-16 relative, and
    # the condition of the geometry (<= ~10 here): 1e-11 mm and 1e-13 rad.
    np.testing.assert_allclose(TG[:3, 3], (G @ T)[:3, 3], atol=1e-10)
    np.testing.assert_allclose(TG[:3, :3], (G @ T)[:3, :3], atol=1e-13)


@settings(max_examples=40, deadline=None)
@given(motion, st.lists(motion, min_size=2, max_size=4), seeds)
def test_relative_poses_do_not_depend_on_where_the_robot_stands_in_the_cmm(mTb, moves, seed):
    rng = np.random.default_rng(seed)
    small = pose_to_matrix(np.column_stack([rng.uniform(-5, 5, (len(moves), 3)),
                                            rng.uniform(-10, 10, (len(moves), 3))]))
    small[0] = np.eye(4)
    mTp = mTb @ small
    np.testing.assert_allclose(relative_poses(mTp, np.arange(len(moves)) == 0), small,
                               atol=1e-11)
    other = moves[1] @ mTp                                # the robot elsewhere on the table
    np.testing.assert_allclose(relative_poses(other, np.arange(len(moves)) == 0), small,
                               atol=1e-10)


@settings(max_examples=60, deadline=None)
@given(motion)
def test_pose_vector_round_trip_near_and_away_from_theta_90(T):
    back = pose_to_matrix(matrix_to_pose(T))
    np.testing.assert_allclose(back, T, atol=1e-11)
    np.testing.assert_allclose(invert_transform(T) @ T, np.eye(4), atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.floats(-180, 180), st.floats(89.0, 90.0), st.floats(-180, 180), st.booleans())
def test_rotation_round_trip_up_to_gimbal_lock(phi, theta, psi, negative):
    theta = -theta if negative else theta
    R = Rotation.from_euler("ZYX", [phi, theta, psi], degrees=True).as_matrix()
    back = pose_to_matrix(np.concatenate([[0, 0, 0], matrix_to_pose(np.block(
        [[R, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]))[3:]]))[:3, :3]
    np.testing.assert_allclose(back, R, atol=1e-9)
