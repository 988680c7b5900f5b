"""A document's calibration sessions and what each holds: measurements, results, calibration inputs.

The proxies (``document/objects.py``) own the objects and their properties; this
module only finds them and hands their content to the engine in the engine's
types, for the panels and commands that ask.
"""

from ThreePlanesWorkbench.document import make_session, session_contents
from ThreePlanesWorkbench.document.kinds import kind_of
from ThreePlanesWorkbench.core.errors import InputError

MEASUREMENT = "ThreePlanes::Measurement"
RESULT = "ThreePlanes::Result"


def threeplanes_objects(doc, kind=None):
    """Objects of ``doc`` whose proxy ``Type`` is ``ThreePlanes::<kind>`` (any kind if None)."""
    if doc is None:
        return []
    return [o for o in doc.Objects if kind_of(o) is not None
            and (kind is None or kind_of(o) == f"ThreePlanes::{kind}")]


def sessions(doc):
    """The calibration sessions of ``doc``."""
    return threeplanes_objects(doc, "Session")


def measurements_of(session):
    """The session's Measurement objects, sorted by pose number."""
    found = [o for o in session.Group
             if getattr(getattr(o, "Proxy", None), "Type", None) == MEASUREMENT]
    return sorted(found, key=lambda m: m.Pose)


def can_calibrate(doc):
    """Some session holds measured poses, one of them home, and its nominal parameters."""
    for session in sessions(doc):
        measured = measurements_of(session)
        if session.NominalJson and len(measured) >= 2 and any(m.IsHome for m in measured):
            return True
    return False


def calibration_inputs(session):
    """``(nominal RobotParameters, Measurements, {pose: h (6,)})`` of a session.

    A session made from a Robot takes the Robot's current nominal first (the CAD
    model may have changed since), so that the calibration starts from it. Raises
    :class:`InputError` when the session lacks what a calibration needs.
    """
    nominal = make_session.nominal_from_robot(session)
    measurements = session_contents.session_measurements(session)
    if not measurements.planes:
        raise InputError(f"{session.Label} holds no measurements", element=session.Label)
    return nominal, measurements, session_contents.session_motors(session)


def results_of(session):
    """The session's calibration Result objects, in group order."""
    return [o for o in session.Group
            if getattr(getattr(o, "Proxy", None), "Type", None) == RESULT]
