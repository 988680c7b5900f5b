"""A calibration's fit residuals at its own poses: measured bTp against the pose each model
(nominal, identified) predicts from the motor displacements, in um and arc-minutes.

What a Result keeps and the Calibrate panel shows when no verification was measured
(``document.make_result``, ``gui.panel_calibrate``): an in-sample fit, not a verification.
"""

import numpy as np

from ThreePlanesWorkbench.engine.robot.kinematics import forward_kinematics
from ThreePlanesWorkbench.engine.verify.verification import pose_errors


def calibration_pose_errors(nominal, calibration):
    """Errors on the calibration poses: measured bTp against each model's prediction.

    For every calibration pose the model predicts the pose from the motor
    displacements (forward kinematics); the error is measured - predicted, in
    um and arc-minutes (``engine.verify.verification.pose_errors``), before (nominal)
    and after (identified). The measured poses are those in the base frame the
    calibration estimated when it did (the full method: free of the home
    measurement's own noise, which eqn 6 adds to every pose), else eqn 6's.
    These are fit residuals, not an independent verification; poses where
    either prediction does not converge are left out.
    """
    h = np.asarray(calibration.h, dtype=float)
    before, info_b = forward_kinematics(nominal, h, full_output=True)
    after, info_a = forward_kinematics(calibration.params, h, full_output=True)
    ok = info_b["converged"] & info_a["converged"]
    measured = (calibration.measured_poses if calibration.measured_in_base is None
                else calibration.measured_in_base)[ok]
    return {"kind": "calibration poses",
            "pose_numbers": [int(p) for p, good in zip(calibration.poses, ok) if good],
            "before": pose_errors(before[ok], measured),
            "after": pose_errors(after[ok], measured)}
