"""Verification (paper IV.B): pose errors in um / arc-minutes and their statistics."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import forward_kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.verify import verification as ver
from tests.engine.test_kinematics import random_poses, skewed_robot


def test_pose_errors_units_and_wrapping():
    desired = np.array([[1.0, 2.0, 3.0, 179.99, 10.0, -20.0]])
    reached = np.array([[1.001, 1.9995, 3.0, -179.99, 10.5, -20.0]])
    err = ver.pose_errors(desired, reached)
    # 1 um, -0.5 um, 0; phi crosses +-180 by 0.02 deg = 1.2', theta 0.5 deg = 30'.
    assert np.allclose(err, [[1.0, -0.5, 0.0, 1.2, 30.0, 0.0]], atol=1e-6)
    # Transforms give the same as vectors.
    assert np.allclose(ver.pose_errors(pose_to_matrix(desired), pose_to_matrix(reached)), err,
                       atol=1e-6)


def test_error_statistics_against_hand_values():
    errors = np.zeros((4, 6))
    errors[:, 0] = [1.0, -1.0, 3.0, -3.0]
    errors[:, 4] = [2.0, 2.0, 2.0, 2.0]
    s = ver.error_statistics(errors)
    assert s["count"] == 4
    assert s["rms"][0] == pytest.approx(np.sqrt(5.0))
    assert s["max"][0] == 3.0
    assert s["three_sigma"][0] == pytest.approx(3 * np.sqrt(20.0 / 3.0))
    assert s["rms"][4] == 2.0 and s["three_sigma"][4] == 0.0 and s["mean"][4] == 2.0
    assert np.all(np.isnan(ver.error_statistics(errors[:1])["three_sigma"]))


def test_verify_before_and_after_on_a_known_robot():
    truth = skewed_robot()
    nominal = default_nominal()

    def measure(h):  # the true robot reaches FK_truth(h)
        return forward_kinematics(truth, h)

    desired = random_poses(30, seed=21)
    before = ver.verify(nominal, desired, measure)
    after = ver.verify(truth, desired, measure)
    assert before.h.shape == (30, 6) and before.errors.shape == (30, 6)
    # The skewed robot differs by ~1.5 mm on joints: hundreds of um before.
    assert np.all(before.statistics["rms"][:3] > 100.0)
    # With the true parameters only the FK tolerance (1e-9 mm) remains.
    assert np.all(after.statistics["max"] < 1e-4)
    table = ver.comparison_table(before, after)
    assert "pre-calibration" in table and table.count("\n") == 8
    summary = ver.summary_dict(before.statistics)
    assert summary["rms"]["x"] == pytest.approx(before.statistics["rms"][0])
    assert summary["units"]["phi"] == "'"


def test_verify_measured_with_the_twins_cmm():
    """Poses measured by the three-planes method agree with the twin's truth to CMM noise."""
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    from ThreePlanesWorkbench.core.errors import InputError
    twin = make_twin(seed=3, points_per_plane=12)
    desired = twin.random_poses(10, rng=np.random.default_rng(1))
    h = ver.displacements_for(twin.nominal, desired)
    measurements = twin.measure(np.vstack([np.zeros(6), h]))  # pose 0 home, then 1..10
    targets = {k + 1: row for k, row in enumerate(desired)}
    measured = ver.verify_measured(twin.nominal, targets, measurements)
    truth = ver.verify(twin.nominal, desired, twin.true_pose)
    assert np.array_equal(measured.h, truth.h)
    # 12 points per plane at 1 um: each measured pose (and the home it is
    # relative to) is good to a few um / 0.5'; the nominal's errors are 40-120 um.
    gap = measured.errors - truth.errors
    assert np.all(np.abs(gap[:, :3]) < 15.0) and np.all(np.abs(gap[:, 3:]) < 1.5)
    assert np.all(truth.statistics["rms"][:3] > 30.0)
    with pytest.raises(InputError, match="desired pose 11 has no probe points"):
        ver.verify_measured(twin.nominal, {**targets, 11: desired[0]}, measurements)
    with pytest.raises(InputError, match="needs a home measurement"):
        ver.verify_measured(twin.nominal, targets, measurements, home_poses=(99,))
