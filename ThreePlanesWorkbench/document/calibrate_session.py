"""A Session calibrated: the computation from what it holds, then its Result.

Typical use (``freecadcmd``)::

    from ThreePlanesWorkbench.document import calibrate_session, make_measurements
    make_measurements.import_files(session, "points.csv", "motors.csv")
    result = calibrate_session.calibrate_session(session)   # Result with Table I and II
"""

from ThreePlanesWorkbench.document.calibration_sessions import calibration_inputs
from ThreePlanesWorkbench.document.make_result import make_result
from ThreePlanesWorkbench.usecases.measured_calibration import calibrate_measured


def calibrate_session(session, method=None, progress=None, pose_errors=None, label="Result",
                      diagnostics=None, model="geometric", screw_pitch_mm=None, gravity=None):
    """Calibrate from the session's measurements and add the Result (one transaction).

    The session's inputs are :func:`.calibration_inputs`' (a session made from a
    Robot first takes the Robot's current nominal; InputError when it holds no
    measurements). The computation (``usecases.measured_calibration``) runs first,
    outside any transaction; only the Result is written. ``pose_errors`` as for
    :func:`make_result` (default: the calibration poses' fit residuals).
    The calibration's diagnostics are kept in the Result (``Warnings``) and also
    given to ``diagnostics`` (None: issued as warnings). ``model``, ``screw_pitch_mm``
    (mm) and ``gravity`` ((3,) in {b}) as for
    ``engine.calibrate.model_calibration.calibrate_model``: the drive and compliance
    terms go into the Result's ParametersJson.
    """
    nominal, measurements, motors = calibration_inputs(session)
    outcome = calibrate_measured(nominal, measurements, motors, method=method or session.Method,
                                 progress=progress, diagnostics=diagnostics, model=model,
                                 screw_pitch_mm=screw_pitch_mm, gravity=gravity)
    return make_result(session, outcome["result"], nominal,
                       pose_errors=outcome["errors"] if pose_errors is None else pose_errors,
                       label=label, warnings=outcome["warnings"])
