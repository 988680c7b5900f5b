"""Property-based kinematics checks (hypothesis): random robots near the default, random poses."""
import numpy as np
from hypothesis import given, settings, strategies as st

from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics as kin
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.simulate.twin import perturbed_truth

poses = st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6).map(
    lambda v: np.array(v) * [8.0, 8.0, 8.0, 4.0, 4.0, 4.0])
seeds = st.integers(0, 2 ** 31)


def robot(seed):
    # The twin's perturbation: ~1 mm joints, ~3 mrad tracks, ~0.5 mm lengths, closing at home.
    return perturbed_truth(default_nominal(), np.random.default_rng(seed))


@settings(max_examples=60, deadline=None)
@given(seeds, poses)
def test_ik_then_fk_is_the_identity(seed, pose):
    params = robot(seed)
    T = pose_to_matrix(pose)
    h = kin.inverse_kinematics(params, T)
    assert np.max(np.abs(kin.link_residuals(params, T, h))) < 1e-10
    assert kin.on_home_branch(params, T, h)
    T_back, info = kin.forward_kinematics(params, h, full_output=True)
    assert info["converged"] and info["iterations"] <= 5
    assert np.allclose(matrix_to_pose(T_back), pose, atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(seeds, poses)
def test_jacobians_are_inverse_and_well_conditioned(seed, pose):
    params = robot(seed)
    T = pose_to_matrix(pose)
    J = kin.kinematic_jacobian(params, T)
    Jinv = kin.inverse_jacobian(params, T)
    assert np.allclose(J @ Jinv, np.eye(6), atol=1e-10)
    # The default design's scaled condition is 1.57 at home and <= 2.1 in this
    # workspace (benchmark); mm-sized perturbations cannot make it singular.
    assert kin.jacobian_condition(params, T) < 3.0


@settings(max_examples=40, deadline=None)
@given(seeds, poses, poses)
def test_a_rigid_motion_of_the_base_moves_the_solution_with_it(seed, pose, motion):
    """Moving base joints and tracks by a rigid motion M and the pose by M leaves h unchanged."""
    params = robot(seed)
    M = pose_to_matrix(motion)
    moved = params.copy()
    moved.B = params.B @ M[:3, :3].T + M[:3, 3]
    moved.u = params.u @ M[:3, :3].T
    T = pose_to_matrix(pose)
    h = kin.inverse_kinematics(params, T)
    assert np.allclose(kin.inverse_kinematics(moved, M @ T), h, atol=1e-10)
