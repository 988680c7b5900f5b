"""Kinematics: closed-form IK, Newton FK, Jacobians, against closed forms and finite differences."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics as kin
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.params import RobotParameters

SPAN = np.array([8.0, 8.0, 8.0, 4.0, 4.0, 4.0])  # mm, deg: the calibration workspace


def random_poses(n, seed=0, span=SPAN):
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 6)) * span


def skewed_robot(seed=3):
    """The default robot with tilted tracks and mm-sized offsets, re-closed at home.

    B_i is moved along the (tilted) track so that home closes exactly, which
    keeps bTp(home) = I a valid pose as the SPEC's base frame requires.
    """
    nominal = default_nominal()
    rng = np.random.default_rng(seed)
    P = nominal.P + rng.normal(0, 1.5, (6, 3))
    u = nominal.u + rng.normal(0, 0.02, (6, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    l = nominal.l + rng.normal(0, 0.5, 6)
    B = nominal.B + rng.normal(0, 1.5, (6, 3))
    d = P - B
    ud = np.einsum("ij,ij->i", u, d)
    s = ud - np.sqrt(ud ** 2 - (np.einsum("ij,ij->i", d, d) - l ** 2))
    B = B + s[:, None] * u
    return RobotParameters(P, B, u, l, stroke=nominal.stroke)


def twist_transform(T, twist):
    """The SPEC-documented perturbation: [exp([w]x) R, t + dt] (independent of kinematics.py)."""
    from scipy.spatial.transform import Rotation
    out = T.copy()
    out[:3, 3] += twist[:3]
    out[:3, :3] = Rotation.from_rotvec(twist[3:]).as_matrix() @ T[:3, :3]
    return out


def test_home_needs_no_displacement():
    for params in (default_nominal(), skewed_robot()):
        # Home closes to rounding error, so the roots at home are 0 to ~1e-13 mm.
        assert np.allclose(kin.inverse_kinematics(params, np.eye(4)), 0.0, atol=1e-10)


def test_ik_matches_vertical_track_closed_form():
    """With vertical tracks the carriage sits sqrt(l^2 - horizontal^2) below the joint."""
    params = default_nominal()
    poses = random_poses(50, seed=1)
    T = pose_to_matrix(poses)
    joints = np.einsum("njk,ik->nij", T[:, :3, :3], params.P) + T[:, None, :3, 3]
    horizontal = np.linalg.norm(joints[..., :2] - params.B[:, :2], axis=-1)
    expected = joints[..., 2] - np.sqrt(params.l ** 2 - horizontal ** 2) - params.B[:, 2]
    # Both are a handful of float operations on numbers ~100 mm: 1e-11 mm is rounding.
    assert np.allclose(kin.inverse_kinematics(params, T), expected, atol=1e-11, rtol=0)
    # A pure vertical lift of the platform moves every carriage by the same amount.
    lift = pose_to_matrix([0, 0, 5.0, 0, 0, 0])
    assert np.allclose(kin.inverse_kinematics(params, lift), 5.0, atol=1e-11)


def test_ik_closes_every_link_and_keeps_the_home_branch():
    params = skewed_robot()
    T = pose_to_matrix(random_poses(200, seed=2))
    h = kin.inverse_kinematics(params, T)
    assert np.max(np.abs(kin.link_residuals(params, T, h))) < 1e-10
    v = kin.link_vectors(params, T, h)
    side = np.sign(np.einsum("nij,ij->ni", v, params.u))
    assert np.all(side == kin.home_branch(params))


def test_reversed_track_direction_gives_the_same_carriage():
    """Flipping u_i is the same physical track: the branch rule must give h_i -> -h_i."""
    params = skewed_robot()
    flipped = params.copy()
    flipped.u[[1, 4]] *= -1.0
    T = pose_to_matrix(random_poses(30, seed=4))
    h = kin.inverse_kinematics(params, T)
    hf = kin.inverse_kinematics(flipped, T)
    expected = h.copy()
    expected[:, [1, 4]] *= -1.0
    assert np.allclose(hf, expected, atol=1e-10)


def test_ik_is_vectorised_over_leading_axes():
    params = default_nominal()
    poses = random_poses(24, seed=5).reshape(2, 3, 4, 6)
    h = kin.inverse_kinematics(params, pose_to_matrix(poses))
    assert h.shape == (2, 3, 4, 6)
    one = kin.inverse_kinematics(params, pose_to_matrix(poses[1, 2, 3]))
    assert np.array_equal(h[1, 2, 3], one)


def test_unreachable_pose_names_pose_and_link():
    params = default_nominal()
    poses = random_poses(5, seed=6)
    # 80 mm sideways along +x: links on the -x side cannot stretch that far.
    poses[3] = [80.0, 0, 0, 0, 0, 0]
    with pytest.raises(kin.UnreachablePoseError) as caught:
        kin.inverse_kinematics(params, pose_to_matrix(poses))
    err = caught.value
    assert err.pose_index == 3
    assert 1 <= err.link <= 6 and err.unreachable[3, err.link - 1]
    assert not np.any(err.unreachable[[0, 1, 2, 4]])
    assert err.shortfall > 0
    assert f"link {err.link}" in str(err) and "pose 3" in str(err)
    # The named link is one that really cannot close: its joint is beyond l from the track.
    joints = kin.platform_joints(params, pose_to_matrix(poses[3]))
    off_axis = np.linalg.norm(joints[:, :2] - params.B[:, :2], axis=1)
    assert off_axis[err.link - 1] > params.l[err.link - 1]
    assert isinstance(err, ValueError)


@pytest.mark.parametrize("make_params", [default_nominal, skewed_robot])
def test_fk_inverts_ik_within_tolerance_in_few_iterations(make_params):
    params = make_params()
    poses = random_poses(300, seed=7)
    h = kin.inverse_kinematics(params, pose_to_matrix(poses))
    T, info = kin.forward_kinematics(params, h, full_output=True)
    assert np.all(info["converged"])
    assert np.max(info["residual"]) < 1e-9
    # Newton converges quadratically: from home, +-8 mm / +-4 deg takes at most 5 steps.
    assert np.max(info["iterations"]) <= 5
    # 1e-9 mm residuals through a Jacobian of condition ~1.6 give ~1e-9 mm / 1e-10 rad.
    error = matrix_to_pose(T) - poses
    assert np.max(np.abs(error[:, :3])) < 1e-8
    assert np.max(np.abs(error[:, 3:])) < 1e-8


def test_fk_warm_start_saves_iterations():
    params = default_nominal()
    poses = random_poses(50, seed=8)
    T_true = pose_to_matrix(poses)
    h = kin.inverse_kinematics(params, T_true)
    _, cold = kin.forward_kinematics(params, h, full_output=True)
    near = pose_to_matrix(poses + 1e-3)
    T, warm = kin.forward_kinematics(params, h, T0=near, full_output=True)
    assert np.all(warm["converged"])
    assert warm["iterations"].sum() < cold["iterations"].sum()
    assert np.allclose(T, T_true, atol=1e-8)
    # Already converged at the start: zero iterations, the start is returned.
    T_same, same = kin.forward_kinematics(params, h, T0=T_true, tol=1e-6, full_output=True)
    assert np.all(same["iterations"] == 0)


def test_fk_reports_displacements_out_of_reach():
    params = default_nominal()
    h = np.zeros((3, 6))
    # Carriages 1 and 2 400 mm apart, but joints P1, P2 are 92 mm apart on
    # links of 95 mm: no pose closes both links.
    h[1] = [200.0, -200.0, 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(kin.ForwardKinematicsError) as caught:
        kin.forward_kinematics(params, h, max_iter=20)
    assert caught.value.pose_indices == [1]
    _, info = kin.forward_kinematics(params, h, max_iter=20, full_output=True)
    assert list(info["converged"]) == [True, False, True]


def test_inverse_jacobian_matches_finite_differences_of_ik():
    params = skewed_robot()
    T = pose_to_matrix([3.0, -2.0, 4.0, 2.0, -1.0, 3.0])
    J = kin.inverse_jacobian(params, T)
    eps = 1e-6
    numeric = np.empty((6, 6))
    for k in range(6):
        step = np.zeros(6)
        step[k] = eps
        numeric[:, k] = (kin.inverse_kinematics(params, twist_transform(T, step))
                         - kin.inverse_kinematics(params, twist_transform(T, -step))) / (2 * eps)
    # Central differences: truncation ~eps^2 * h''' and rounding ~1e-14/eps = 1e-8.
    assert np.allclose(J, numeric, atol=1e-6, rtol=1e-6)


def test_kinematic_jacobian_matches_finite_differences_of_fk():
    from scipy.spatial.transform import Rotation
    params = skewed_robot()
    T = pose_to_matrix([-4.0, 5.0, 2.0, -3.0, 2.0, 1.0])
    h = kin.inverse_kinematics(params, T)
    J = kin.kinematic_jacobian(params, T, h)
    eps = 1e-5
    numeric = np.empty((6, 6))
    for k in range(6):
        dh = np.zeros(6)
        dh[k] = eps
        Tp = kin.forward_kinematics(params, h + dh, T0=T, tol=1e-12)
        Tm = kin.forward_kinematics(params, h - dh, T0=T, tol=1e-12)
        dt = Tp[:3, 3] - Tm[:3, 3]
        w = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec()
        numeric[:, k] = np.concatenate([dt, w]) / (2 * eps)
    # FK solved to 1e-12 mm: the differences carry ~1e-12/1e-5 = 1e-7 of noise.
    assert np.allclose(J, numeric, atol=1e-6, rtol=1e-5)


def test_condition_number_is_that_of_the_scaled_jacobian():
    params = default_nominal()
    T = pose_to_matrix(random_poses(4, seed=9))
    L = kin.characteristic_length(params)
    assert L == pytest.approx(np.sqrt(60.0 ** 2 + 20.0 ** 2))  # joints at r=60, z=-20
    cond = kin.jacobian_condition(params, T)
    J = kin.inverse_jacobian(params, T)
    s = np.linalg.svd(J * np.array([1, 1, 1, 1 / L, 1 / L, 1 / L]), compute_uv=False)
    assert np.allclose(cond, s[:, 0] / s[:, -1])
    # The nominal module documents a condition of about 1.5 at home.
    assert 1.0 < kin.jacobian_condition(params) < 2.0


def test_link_parameter_derivatives_match_finite_differences():
    params = skewed_robot()
    T = pose_to_matrix(random_poses(3, seed=10))
    h = kin.inverse_kinematics(params, T) + 0.3  # off the solution: r != 0
    D = kin.link_parameter_derivatives(params, T, h)
    assert D.shape == (3, 6, 10)
    base = params.to_vector()
    eps = 1e-6
    for j in range(60):
        link, k = divmod(j, 10)
        plus, minus = base.copy(), base.copy()
        plus[j] += eps
        minus[j] -= eps
        rp = kin.link_residuals(RobotParameters.from_vector(plus), T, h)
        rm = kin.link_residuals(RobotParameters.from_vector(minus), T, h)
        numeric = (rp - rm) / (2 * eps)
        assert np.allclose(numeric[:, link], D[:, link, k], atol=1e-7)
        others = np.delete(numeric, link, axis=1)
        assert np.all(others == 0.0)


def test_within_stroke():
    params = default_nominal()
    h = np.array([[0, 39.9, -40, 40, 0, 0], [0, 0, 0, 0, 40.1, -41]], dtype=float)
    assert within_stroke_rows(params, h) == [True, False]
    params.stroke = None
    assert within_stroke_rows(params, h) == [True, True]


def within_stroke_rows(params, h):
    return [bool(x) for x in np.all(kin.within_stroke(params, h), axis=-1)]


def test_fk_far_from_home_stays_on_the_robots_branch():
    """A pose far out (40 mm up, ~20 deg tilts): plain Newton from home lands on
    another branch with the same displacements; FK must return the robot's own pose."""
    params = default_nominal()
    pose = np.array([17.37927514, -1.23882935, 39.96010818, 16.56189915, 19.83788648,
                     -14.42706563])
    h = kin.inverse_kinematics(params, pose_to_matrix(pose))
    T_plain = np.eye(4)[None].copy()
    kin._newton(params, h[None], T_plain, 1e-9, 30)
    assert not kin.on_home_branch(params, T_plain, h[None])[0]
    T, info = kin.forward_kinematics(params, h, full_output=True)
    assert info["converged"] and kin.on_home_branch(params, T, h)
    assert np.allclose(matrix_to_pose(T), pose, atol=1e-8)
