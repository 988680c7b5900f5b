"""A Session calibrated: the computation from what it holds, then its Result.

Typical use (``freecadcmd``)::

    from ThreePlanesWorkbench.document import calibrate_session, make_measurements
    make_measurements.import_files(session, "points.csv", "motors.csv")
    result = calibrate_session.calibrate_session(session)   # Result with Table I and II
"""

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document.make_result import make_result
from ThreePlanesWorkbench.document.make_session import nominal_from_robot
from ThreePlanesWorkbench.document.session_contents import session_measurements, session_motors
from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model


def calibrate_session(session, method=None, progress=None, pose_errors=None, label="Result",
                      diagnostics=None, model="geometric", screw_pitch_mm=None, gravity=None):
    """Calibrate from the session's measurements and add the Result (one transaction).

    A session made from a Robot first takes the Robot's current nominal
    (:func:`nominal_from_robot`). The computation runs first, outside any
    transaction; only the Result is written. ``pose_errors`` as for :func:`make_result`.
    The calibration's diagnostics are kept in the Result (``Warnings``) and also
    given to ``diagnostics`` (None: issued as warnings). ``model``, ``screw_pitch_mm``
    (mm) and ``gravity`` ((3,) in {b}) as for
    ``engine.calibrate.model_calibration.calibrate_model``: the drive and compliance
    terms go into the Result's ParametersJson.
    """
    nominal = nominal_from_robot(session)
    measurements = session_measurements(session)
    if not measurements.planes:
        raise InputError(f"{session.Label} has no measurements", element=session.Label)
    # The chosen model, checked against the CMM's noise (engine/identify/adequacy.py).
    calibration = calibrate_model(nominal, measurements, session_motors(session),
                                  method=method or session.Method, progress=progress,
                                  diagnostics=diagnostics, model=model,
                                  screw_pitch_mm=screw_pitch_mm, gravity=gravity)
    return make_result(session, calibration, nominal, pose_errors=pose_errors, label=label,
                       warnings=[str(d) for d in calibration.diagnostics])
