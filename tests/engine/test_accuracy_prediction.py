"""The error a calibration predicts at new poses (engine/calibrate/accuracy_prediction.py):
the full method's against the twin's truth; the extended model's keeps the geometric
prediction's poses (reachable, within the strokes)."""
import copy
import warnings

import numpy as np

from ThreePlanesWorkbench.engine.calibrate.accuracy_prediction import (predicted_accuracy_model,
                                                                       prediction_poses)
from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.engine.simulate.twin_effects import make_effects_twin, random_drives
from ThreePlanesWorkbench.core.diagnostics import Diagnostics, ThreePlanesWarning


def calibrated(seed, poses, nominal=None):
    twin = make_twin(seed=seed)
    h = twin.calibration_motors(poses)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = calibrate(twin.nominal if nominal is None else nominal(twin),
                           twin.measure(h), (np.arange(len(h)), h))
    messages = [str(w.message) for w in caught if issubclass(w.category, ThreePlanesWarning)]
    return twin, result, messages


def test_prediction_matches_the_true_error_at_new_poses_in_the_calibrated_range():
    # Independent of the prediction: new poses in the same box, commanded with the
    # identified model, reached by the twin's own solver. Over 10 twins x 50 poses the
    # RMS has a sampling spread of ~10 % (the twins' parameter errors dominate), so
    # 25 % (a prediction "near the statistical limit") catches a wrong
    # covariance scale (SSR against SSR/2: 41 %) or a wrong propagation.
    actual, predicted = [], []
    for seed in range(10):
        twin, result, _ = calibrated(seed, 20)
        prediction = result.statistics["predicted_pose_error"]
        assert prediction["poses"] > 150   # most of the box is reachable
        vectors = matrix_to_pose(result.details.poses)
        low, high = vectors.min(axis=0), vectors.max(axis=0)
        desired = pose_to_matrix(low + (high - low) *
                                 np.random.default_rng(100 + seed).uniform(size=(50, 6)))
        reached = twin.true_pose(inverse_kinematics(result.params, desired))
        actual.append(np.mean(((reached[:, :3, 3] - desired[:, :3, 3]) * 1e3) ** 2))
        predicted.append(prediction["position_um"] ** 2)
    ratio = np.sqrt(np.mean(actual) / np.mean(predicted))
    assert 0.75 < ratio < 1.25, ratio


def test_under_determined_poses_are_not_predicted():
    _, result, messages = calibrated(1, 5)
    prediction = result.statistics["predicted_pose_error"]
    assert prediction["position_um"] is None and prediction["angle_arcmin"] is None
    assert "not predictable" in prediction["note"] and "of 57 combinations" in prediction["note"]
    assert any("combinations of the unknowns are determined" in m for m in messages)


def test_a_calibration_predicted_worse_than_the_nominal_is_warned():
    # A robot already as built (nominal = truth): its error at the calibration poses is
    # the measurement noise of the poses (a few um); 8 poses identify it to ~20 um.
    _, result, messages = calibrated(1, 8, nominal=lambda twin: twin.truth)
    assert result.statistics["predicted_pose_error"]["position_um"] > 5.0
    assert any("predicted to miss new poses" in m and "measure more poses" in m
               for m in messages)
    # ... and 20 poses of the same robot are not.
    _, result, messages = calibrated(1, 20, nominal=lambda twin: twin.truth)
    assert not any("predicted to miss new poses" in m for m in messages)


def test_the_prediction_is_in_the_result_json():
    _, result, _ = calibrated(2, 20)
    stats = result.to_dict()["statistics"]["predicted_pose_error"]
    assert 0.3 < stats["position_um"] < 3.0 and len(stats["per_axis"]) == 6
    assert "new poses" in stats["note"]


# -- the extended model's prediction -------------------------------------------------------


def drive_result():
    rng = np.random.default_rng(101)
    twin = make_effects_twin(1, drives=random_drives(rng))
    h = twin.calibration_motors(30)
    return calibrate_model(twin.nominal, twin.measure(h), (np.arange(len(h)), h),
                           model="drive", screw_pitch_mm=5.0, diagnostics=Diagnostics())


def test_prediction_keeps_the_reachable_poses_within_the_strokes():
    result = drive_result()
    whole = predicted_accuracy_model(result)
    assert whole["poses"] == 200 and whole["position_um"] > 0
    # A calibration pose far out: the box of the calibrated range leaves the workspace.
    far = copy.copy(result)
    far.details = copy.copy(result.details)
    far.params = copy.deepcopy(result.params)
    far.params.stroke = None                         # the workspace alone limits
    out = np.eye(4)
    out[0, 3] = 100.0                               # mm along x: beyond the links
    far.details.poses = np.concatenate([result.details.poses, out[None]])
    desired, _, why = prediction_poses(far.params, far.details.poses)
    assert why is None and 0 < len(desired) < 200
    reachable = predicted_accuracy_model(far)
    assert reachable["poses"] == len(desired) and reachable["position_um"] > 0, reachable
    # Strokes that cut the range: only the poses within them count.
    narrow = copy.copy(result)
    narrow.params = copy.deepcopy(result.params)
    h = np.abs(result.details.poses[:, 2, 3]).max()
    narrow.params.stroke = np.tile([-h / 4, h / 4], (6, 1))
    desired, _, why = prediction_poses(narrow.params, narrow.details.poses)
    inside = predicted_accuracy_model(narrow)
    if why is None:
        assert inside["poses"] == len(desired) < 200
    else:
        assert inside["position_um"] is None and why in inside["note"]
