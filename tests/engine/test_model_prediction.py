"""The extended model's predicted accuracy at new poses: the geometric prediction's poses
(reachable, within the strokes) and its propagation (engine/calibrate/calibration.py)."""
import copy

import numpy as np

from ThreePlanesWorkbench.engine.calibrate.accuracy_prediction import prediction_poses
from ThreePlanesWorkbench.engine.calibrate.model_calibration import (calibrate_model,
                                                                     predicted_accuracy_model)
from ThreePlanesWorkbench.engine.simulate.twin_effects import make_effects_twin, random_drives
from ThreePlanesWorkbench.core.diagnostics import Diagnostics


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
