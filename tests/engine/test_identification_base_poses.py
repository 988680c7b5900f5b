"""The full method's measured poses in its own base frame do not carry the home's noise.

Eqn 6 puts the home measurement's error into every bTp(k); the full method
estimates the CMM-to-base transform from all poses, so inverse(mTb) . mTp(k)
is free of it. Checked against the twin's true poses (a truth the estimator
never sees).
"""
import numpy as np

from ThreePlanesWorkbench.engine.calibrate import calibration
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform
from ThreePlanesWorkbench.engine.simulate import twin as twin_module
from ThreePlanesWorkbench.engine.verify import verification


def campaign(seed):
    # The random probe layout: its unlucky draws (nearly collinear points) give the
    # large home error these tests need to see; with a spread CMM program's pattern
    # twin 4's eqn-6 bias is only ~9 um, too close to the poses' own noise for them.
    twin = twin_module.make_twin(seed=seed, noise_um=2.0, layout="random")
    h = twin.calibration_motors(20)
    measurements = twin.measure(h)
    result = calibration.calibrate(twin.nominal, measurements, (np.arange(len(h)), h))
    return twin, h, measurements, result


def test_base_poses_are_the_frames_in_the_estimated_base_frame():
    twin, h, measurements, result = campaign(4)
    frames = measured_frames(measurements)
    mTp = np.array([frames[p] for p in result.poses])
    np.testing.assert_allclose(result.measured_in_base,
                               invert_transform(result.details.mTb) @ mTp, atol=1e-12)
    # Eqn 6 makes the home pose exactly I; in the estimated base frame it keeps the
    # home measurement's own error (here about 90 um, see below).
    home = result.poses.index(0)
    np.testing.assert_array_equal(result.measured_poses[home], np.eye(4))
    assert not np.allclose(result.measured_in_base[home], np.eye(4), atol=1e-3)


def test_home_noise_bias_is_removed():
    # Twin 4's home measurement is off by about 90 um in x (an unlucky draw of 4 random
    # points per plane at 2 um); every eqn-6 pose carries that bias, the base-frame poses not.
    twin, h, _, result = campaign(4)
    true = twin.true_pose(h)
    bias_eqn6 = verification.pose_errors(true, result.measured_poses).mean(axis=0)
    bias_base = verification.pose_errors(true, result.measured_in_base).mean(axis=0)
    assert np.linalg.norm(bias_eqn6[:3]) > 50.0
    assert np.linalg.norm(bias_base[:3]) < np.linalg.norm(bias_eqn6[:3]) / 5


def test_seed_method_has_no_base_poses_of_its_own():
    twin = twin_module.make_twin(seed=1)
    h = twin.calibration_motors(20)
    result = calibration.calibrate(twin.nominal, twin.measure(h), (np.arange(len(h)), h),
                                   method="seed")
    assert result.measured_in_base is None
