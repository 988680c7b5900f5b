"""The session overlay's frames (usecases/overlay_frames.py): the deviation exaggerated,
the predictions of the forward kinematics, and the poses shown."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.usecases.overlay_frames import (exaggerated, pose_filter,
                                                          predicted_and_drawn)


def frame(translation, rotvec):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = translation
    return T


NOMINAL = frame([3.0, -2.0, 1.0], [0.1, 0.2, -0.3])
#: a deviation of a few micrometres and arc seconds, as measured frames have
DEVIATION = frame([0.002, -0.001, 0.003], [1e-5, -2e-5, 3e-5])


@pytest.mark.parametrize("factor", [0.0, 1.0, 1000.0])
def test_the_deviation_is_scaled_in_the_nominal_frame(factor):
    drawn = exaggerated(NOMINAL, NOMINAL @ DEVIATION, factor)
    # The deviation's translation and rotation vector, each times the factor, built
    # independently of the function's own arithmetic.
    expected = NOMINAL @ frame(factor * DEVIATION[:3, 3],
                               factor * Rotation.from_matrix(DEVIATION[:3, :3]).as_rotvec())
    np.testing.assert_allclose(drawn, expected, atol=1e-12)


def test_factor_one_draws_the_measured_frame_and_zero_the_nominal():
    measured = NOMINAL @ DEVIATION
    np.testing.assert_allclose(exaggerated(NOMINAL, measured, 1.0), measured, atol=1e-12)
    np.testing.assert_allclose(exaggerated(NOMINAL, measured, 0.0), NOMINAL, atol=1e-12)


def test_predictions_are_the_poses_driven_and_a_diverging_one_is_left_out():
    params = default_nominal()
    poses = np.array([[0, 0, 0, 0, 0, 0], [5.0, -3.0, 2.0, 1.0, -2.0, 3.0],
                      [-4.0, 6.0, -1.0, -3.0, 2.0, 1.0]])
    bTp = pose_to_matrix(poses)
    h = inverse_kinematics(params, bTp)
    # one motor 300 mm out, the others at home: beyond the 95 mm links, no pose reaches it
    h = np.vstack([h[:2], [300.0, 0, 0, 0, 0, 0], h[2:]])
    measured = np.array([bTp[0], bTp[1] @ DEVIATION, np.eye(4), bTp[2] @ DEVIATION])
    out = predicted_and_drawn(params, h, measured, 10.0)
    assert [k for k, _, _ in out] == [0, 1, 3]
    for (k, predicted, drawn), true in zip(out, bTp):
        np.testing.assert_allclose(predicted, true, atol=1e-8)  # FK of IK: the pose (mm)
        np.testing.assert_allclose(drawn, exaggerated(predicted, measured[k], 10.0),
                                   atol=1e-12)
    np.testing.assert_allclose(out[0][2], bTp[0], atol=1e-8)  # no deviation: none drawn


def test_the_poses_shown_are_a_range_every_nth_of_it_and_the_selected():
    poses = [0, 1, 2, 3, 5, 8, 13]
    assert pose_filter(poses).tolist() == [True] * 7
    assert np.flatnonzero(pose_filter(poses, first=2, last=8)).tolist() == [2, 3, 4, 5]
    # every 2nd pose of the range, counted from its first (pose 2), not from pose 0
    assert np.array(poses)[pose_filter(poses, first=2, every=2)].tolist() == [2, 5, 13]
    assert np.array(poses)[pose_filter(poses, last=3, every=0)].tolist() == [0, 1, 2, 3]
    assert np.array(poses)[pose_filter(poses, selected={1, 8, 99})].tolist() == [1, 8]
    assert not pose_filter(poses, selected=set()).any()
    assert np.array(poses)[pose_filter(poses, first=1, every=3, selected={1, 5})].tolist() \
        == [1, 5]
