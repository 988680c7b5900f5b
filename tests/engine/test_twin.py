"""The digital twin: a truth that closes at home, its own pose solver, SPEC-conform planes."""
import os

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.params import RobotParameters
from ThreePlanesWorkbench.engine.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.twin import make_twin, solve_pose
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors, read_poses


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=7)


def _link_gaps(params, T, h):
    """|bTp P_i - h_i u_i - B_i| - l_i written out directly (independent check)."""
    joints = T[:3, :3] @ params.P.T + T[:3, 3:4]
    return np.linalg.norm(joints.T - h[:, None] * params.u - params.B, axis=1) - params.l


def test_truth_differs_by_the_papers_magnitudes_and_closes_at_home(twin):
    d = twin.truth.to_vector().reshape(6, 10) - twin.nominal.to_vector().reshape(6, 10)
    joint = np.linalg.norm(d[:, 0:6].reshape(12, 3), axis=1)
    assert 0.3 < np.median(joint) < 4.0            # mm: ~1 mm sigma per coordinate
    tilt = np.linalg.norm(d[:, 6:9], axis=1)
    assert 5e-4 < np.median(tilt) < 2e-2           # rad: a few mrad
    assert np.all(np.abs(d[:, 9]) < 3.0) and np.any(np.abs(d[:, 9]) > 0.05)
    np.testing.assert_allclose(np.linalg.norm(twin.truth.u, axis=1), 1.0, atol=1e-12)
    # SPEC: base frame = platform frame at home, so the truth closes with bTp = I.
    np.testing.assert_allclose(twin.truth.home_closure(), 0.0, atol=1e-12)
    np.testing.assert_allclose(twin.true_pose(np.zeros(6)), np.eye(4), atol=1e-12)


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


def test_noise_free_points_lie_on_the_true_planes_and_define_the_spec_frame():
    twin = make_twin(seed=3, noise_um=0.0, points_per_plane=5)
    h = twin.calibration_motors(3)
    m = twin.measure(h)
    assert sorted(m.by_pose()) == [0, 1, 2, 3]
    poses = twin.true_pose(h)
    n = twin.plane_normals
    for plane in m.planes:
        mTp = twin.mTb @ poses[plane.pose]
        local = (plane.xyz - mTp[:3, 3]) @ mTp[:3, :3]         # {p}
        k = ("alpha", "beta", "gamma").index(plane.label)
        np.testing.assert_allclose(local @ n[k], 0.0, atol=1e-9)
        # Convex corner: the touched face is on the material side of the other two.
        others = [j for j in range(3) if j != k]
        assert np.all(local @ n[others].T < -1.0)
        np.testing.assert_allclose(plane.ijk, np.tile(mTp[:3, :3] @ n[k], (5, 1)), atol=1e-12)
    # The frame of SPEC section 1 built from the planes' normals is {p} itself:
    # X = n_beta x n_alpha along +x, alpha is z = 0, all three through the origin.
    x = np.cross(n[1], n[0])
    np.testing.assert_allclose(x / np.linalg.norm(x), [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(n[0], [0.0, 0.0, 1.0])
    assert abs(n[0] @ n[1]) > 0.1 and abs(n[0] @ n[2]) > 0.1   # not perpendicular


def test_noise_has_the_requested_size_and_outliers_are_mis_touches():
    twin = make_twin(seed=4, noise_um=2.0, points_per_plane=6)
    h = np.zeros((20, 6))
    clean = make_twin(seed=4, noise_um=0.0, points_per_plane=6)
    a = twin.measure(h, rng=np.random.default_rng(9))
    b = clean.measure(h, rng=np.random.default_rng(9))
    noise = np.concatenate([p.xyz - q.xyz for p, q in zip(a.planes, b.planes)])
    # 360 points x 3 coordinates: the sample std is within ~5% of 2 um.
    assert abs(noise.std() * 1000 - 2.0) < 0.2
    c = clean.measure(h, outliers=3, outlier_um=30.0, rng=np.random.default_rng(9))
    assert len(clean.injected_outliers) == 3
    for plane, other in zip(c.planes, b.planes):
        moved = np.linalg.norm(plane.xyz - other.xyz, axis=1)
        expected = [i for (pose, label, i) in clean.injected_outliers
                    if pose == plane.pose and label == plane.label]
        np.testing.assert_allclose(moved[expected], 0.030, atol=1e-12)
        assert np.all(np.delete(moved, expected) == 0.0)


def test_own_solver_does_not_depend_on_engine_kinematics():
    import ThreePlanesWorkbench.engine.twin as twin_module
    source = open(twin_module.__file__).read()
    assert "engine.kinematics" not in source and "import kinematics" not in source
    twin = make_twin(seed=2)
    T = solve_pose(twin.truth, np.array([3.0, -2.0, 1.0, 4.0, -1.0, 0.5]))
    assert np.max(np.abs(_link_gaps(twin.truth, T, np.array([3.0, -2, 1, 4, -1, 0.5])))) < 1e-9


def test_write_produces_the_spec_files(tmp_path):
    twin = make_twin(seed=5)
    h = twin.calibration_motors(4)
    written = twin.write(str(tmp_path), h)
    names = sorted(os.listdir(tmp_path))
    assert names == ["motors.csv", "nominal.json", "points.csv", "true_poses.csv", "truth.json"]
    m = read_points([str(tmp_path / "points.csv")]).mapped().require_planes()
    assert len(m.planes) == len(written.planes) == 15
    poses, h_read = read_motors(str(tmp_path / "motors.csv"))
    np.testing.assert_array_equal(poses, np.arange(5))
    np.testing.assert_allclose(h_read, h, rtol=0, atol=1e-12)
    truth = RobotParameters.read(str(tmp_path / "truth.json"))
    np.testing.assert_allclose(truth.to_vector(), twin.truth.to_vector(), atol=1e-12)
    np.testing.assert_allclose(np.array(truth.extra["mTb"]), twin.mTb, atol=1e-12)
    _, true_poses = read_poses(str(tmp_path / "true_poses.csv"))
    np.testing.assert_allclose(pose_to_matrix(true_poses), twin.true_pose(h), atol=1e-9)
