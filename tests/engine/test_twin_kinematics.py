"""The twin's own kinematics: poses where the true links close, the motors for a pose,
neither borrowed from the estimators' kinematics."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.simulate import twin as twin_module
from ThreePlanesWorkbench.engine.simulate import twin_kinematics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.engine.simulate.twin_kinematics import solve_pose


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=7)


def _link_gaps(params, T, h):
    """|bTp P_i - h_i u_i - B_i| - l_i written out directly (independent check)."""
    joints = T[:3, :3] @ params.P.T + T[:3, 3:4]
    return np.linalg.norm(joints.T - h[:, None] * params.u - params.B, axis=1) - params.l


def test_true_pose_closes_every_link_and_inverts_the_twins_ik(twin):
    desired = twin.random_poses(5, rng=np.random.default_rng(1))
    assert np.all(np.abs(desired[:, :3]) <= 8.0) and np.all(np.abs(desired[:, 3:]) <= 4.0)
    h_true = twin.motors_for(desired, twin.truth)
    T = twin.true_pose(h_true)
    for k in range(5):
        # 1e-9 mm: the solver's stated tolerance is 1e-10 mm, far below any CMM noise.
        assert np.max(np.abs(_link_gaps(twin.truth, T[k], h_true[k]))) < 1e-9
    np.testing.assert_allclose(T, pose_to_matrix(desired), atol=1e-9)
    # Driven with the nominal's displacements the true robot misses the pose by
    # the nominal's errors: tens to hundreds of micrometres.
    miss = twin.true_pose(twin.motors_for(desired))[:, :3, 3] - desired[:, :3]
    assert 0.01 < np.sqrt(np.mean(miss ** 2)) < 1.0


def test_own_solver_does_not_depend_on_engine_kinematics():
    for module in (twin_module, twin_kinematics):
        source = open(module.__file__).read()
        assert "engine.robot.kinematics" not in source and "import kinematics" not in source
    twin = make_twin(seed=2)
    T = solve_pose(twin.truth, np.array([3.0, -2.0, 1.0, 4.0, -1.0, 0.5]))
    assert np.max(np.abs(_link_gaps(twin.truth, T, np.array([3.0, -2, 1, 4, -1, 0.5])))) < 1e-9
