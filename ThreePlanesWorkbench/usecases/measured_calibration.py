"""Calibrating measured poses, the one way the Calibrate panel, a document's session and the
demo do it: the identified robot, its fit residuals at its own poses and its diagnostics.
"""

from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
from ThreePlanesWorkbench.usecases.calibration_pose_errors import calibration_pose_errors


def calibrate_measured(nominal, measurements, motors, method="full", progress=None,
                       diagnostics=None, **model_options):
    """Calibrate from measured poses; ``{"result", "errors", "warnings"}``.

    ``result`` is ``engine.calibrate.model_calibration.calibrate_model``'s
    CalibrationResult (``model_options``: its ``model``, ``screw_pitch_mm`` in mm,
    ``gravity`` (3,) in {b}; default the geometric model), ``errors`` the
    calibration poses' fit residuals in um and arc-minutes
    (:func:`~.calibration_pose_errors.calibration_pose_errors`: in-sample, not a
    verification) and ``warnings`` the texts of the calibration's own diagnostics,
    which are also given to ``diagnostics`` (None: issued as warnings).
    ``motors`` is ``(pose_numbers, h)``; ``progress(fraction, message)`` is told
    as the fit runs and may raise to stop it.
    """
    # The chosen model, checked against the CMM's noise (engine/identify/adequacy.py).
    result = calibrate_model(nominal, measurements, motors, method=method, progress=progress,
                             diagnostics=diagnostics, **model_options)
    return {"result": result, "errors": calibration_pose_errors(nominal, result),
            "warnings": result.diagnostics.messages()}
