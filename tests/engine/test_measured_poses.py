"""The measured poses of a campaign (usecases/measured_poses.py): relative to home, in the
CMM frame, with their uncertainties, and a campaign without home refused."""
import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import Diagnostics, ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import write_motors
from ThreePlanesWorkbench.usecases.measured_poses import measured_poses


@pytest.fixture(scope="module")
def campaign():
    twin = make_twin(seed=6, noise_um=0.5)
    h = twin.calibration_motors(4)
    return twin, h, twin.measure(h)


def test_the_poses_are_those_the_twin_truly_reached(campaign):
    twin, h, measured = campaign
    poses, vectors, u = measured_poses(measured, diagnostics=Diagnostics())
    assert poses == [0, 1, 2, 3, 4] and u is None
    np.testing.assert_allclose(vectors[0], 0.0, atol=1e-12)  # home is bTp = I
    # bTp of the truth, from the twin's own kinematics: within the CMM noise (0.5 um)
    true = np.array([twin.true_pose(row) for row in h])
    np.testing.assert_allclose(vectors[:, :3], matrix_to_pose(true)[:, :3], atol=5e-3)


def test_uncertainties_come_for_each_pose_and_home_can_come_from_the_motors(campaign, tmp_path):
    twin, h, measured = campaign
    poses, absolute, u = measured_poses(measured, absolute=True, uncertainty=True,
                                        sigma=0.0005, diagnostics=Diagnostics())
    assert u.shape == (5, 6) and np.all(np.isfinite(u)) and np.all(u[1:] > 0)
    assert np.linalg.norm(absolute[0, :3]) > 100  # mTp: the platform on the CMM's table
    # Pose 0 left out: pose 1 measured at zero displacements is home by the motors file.
    no_home = Measurements()
    for plane in measured.planes:
        if plane.pose != 0:
            no_home.add(plane)
    with pytest.raises(InputError, match="no home measurement: pose 0 is missing "
                                         r"\(give --motors"):
        measured_poses(no_home, diagnostics=Diagnostics())
    zero = h.copy()
    zero[1] = 0.0
    motors = str(tmp_path / "motors.csv")
    write_motors(motors, np.arange(len(h)), zero)
    poses, vectors, _ = measured_poses(no_home, motors, diagnostics=Diagnostics())
    assert poses == [1, 2, 3, 4]
    np.testing.assert_allclose(vectors[0], 0.0, atol=1e-12)


def test_unknown_noise_is_a_warning_when_no_collector_is_given():
    # Planes of exactly 3 points leave no residual to pool the probe noise from; with no
    # sigma and no collector the warning must still reach the caller (as a Python warning).
    twin = make_twin(seed=6, noise_um=0.5, points_per_plane=3)
    measured = twin.measure(twin.calibration_motors(2))
    with pytest.warns(ThreePlanesWarning, match="the probe noise is unknown"):
        poses, _, u = measured_poses(measured, uncertainty=True)
    assert poses == [0, 1, 2] and u.shape == (3, 6) and not np.any(np.isfinite(u[1:]))
