"""What a ``ThreePlanes::Session`` holds, read as the engine's types: its nominal
parameters, its probe points and its motor displacements (mm), for a calibration; and
the parameters a ``ThreePlanes::Result`` of it stores (identified and nominal).
"""

import json

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements
from ThreePlanesWorkbench.document.kinds import children, require_kind
from ThreePlanesWorkbench.document.measurement_points import measurement_points
from ThreePlanesWorkbench.document.objects import MeasurementProxy, ResultProxy, SessionProxy
from ThreePlanesWorkbench.engine.robot.params import RobotParameters


def session_nominal(session):
    """The session's nominal parameters as :class:`RobotParameters`."""
    require_kind(session, SessionProxy.Type)
    if not session.NominalJson:
        raise InputError(f"{session.Label} has no nominal parameters", element=session.Label)
    return RobotParameters.from_dict(json.loads(session.NominalJson),
                                     source=f"{session.Label}.NominalJson")


def result_parameters(result):
    """The parameters calibrated in a Result, as :class:`RobotParameters`: not validated,
    since the paper's method's need not close at home."""
    return _result_json_parameters(result, "ParametersJson")


def result_nominal(result):
    """The nominal parameters a Result was calibrated from, as :class:`RobotParameters`."""
    return _result_json_parameters(result, "NominalJson")


def _result_json_parameters(result, prop):
    require_kind(result, ResultProxy.Type)
    return RobotParameters.from_dict(json.loads(getattr(result, prop)), validate=False,
                                     source=f"{result.Label}.{prop}")


def session_measurements(session):
    """The session's probe points as engine :class:`Measurements` (all poses)."""
    out = Measurements()
    for obj in children(session, MeasurementProxy.Type):
        out.planes += measurement_points(obj).planes
    return out


def session_motors(session):
    """``{pose: h (6,)}`` of the session's measurements."""
    return {o.Pose: np.array(o.MotorDisplacements, dtype=float)
            for o in children(session, MeasurementProxy.Type)}
