"""Pose errors predicted from a parameter covariance (engine/robot/error_propagation.py): the
pose sensitivity against the twin's independent solver, the propagation against Monte Carlo."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot import error_propagation, kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin_kinematics import solve_pose


# -- prediction ---------------------------------------------------------------------------


def test_pose_sensitivity_matches_the_twins_independent_solver():
    # Finite differences of the twin's own pose solver (scipy least_squares, not
    # kinematics.py) at fixed h; central differences with a 1e-4 step and a solver that
    # closes the links to 1e-10 mm are good to ~1e-5 relative.
    robot = default_nominal()
    pose = np.array([3.0, -2.0, 4.0, 2.0, -1.5, 3.0])
    T = pose_to_matrix(pose)
    h = kinematics.inverse_kinematics(robot, T)
    G = error_propagation.pose_sensitivity(robot, T, h)
    v = robot.to_vector()
    step = 1e-4
    for j in (0, 4, 7, 9, 23, 38, 59):   # P, B, u and l of several links
        pair = []
        for sign in (1, -1):
            w = v.copy()
            w[j] += sign * step
            pair.append(solve_pose(RobotParameters.from_vector(w), h, T0=T))
        Tp, Tm = pair
        dt = (Tp[:3, 3] - Tm[:3, 3]) / (2 * step)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * step) @ T[:3, :3].T
        dw = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        np.testing.assert_allclose(G[:, j], np.r_[dt, dw], atol=2e-5 * np.abs(G).max())


def test_predicted_pose_error_is_the_propagated_covariance():
    rng = np.random.default_rng(1)
    G = rng.normal(size=(50, 6, 4))
    L = rng.normal(size=(4, 4))
    C = L @ L.T
    pred = error_propagation.predicted_pose_error(C, G)
    # Monte Carlo of the same linear map: errors G p with p ~ N(0, C).
    p = rng.multivariate_normal(np.zeros(4), C, size=4000)
    e = np.einsum("jan,sn->sja", G, p)
    mc = np.sqrt(np.mean(e ** 2, axis=(0, 1)))
    np.testing.assert_allclose(pred.per_axis, mc, rtol=0.06)  # 4000*50 samples: ~2% noise
    assert pred.position_rms_mm == pytest.approx(np.sqrt(np.mean(pred.per_axis[:3] ** 2)))


def test_pseudo_inverse_leaves_out_gauge_directions():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(30, 5))
    A[:, 4] = A[:, 0] + 2 * A[:, 1]          # column 4 duplicates a combination: rank 4
    A[:, 2] *= 1000.0                        # badly scaled but determined
    C, rank = error_propagation.pseudo_inverse_covariance(A.T @ A)
    assert rank == 4
    # On the determined columns alone the covariance is the plain inverse.
    # Parameters 2 and 3 are estimable (the null vector (1, 2, 0, 0, -1) has no part in
    # them): any generalised inverse gives them the covariance of the problem without
    # the duplicate column.
    B = A[:, :4]
    np.testing.assert_allclose(C[np.ix_([2, 3], [2, 3])], np.linalg.inv(B.T @ B)[2:, 2:],
                               rtol=1e-6)
