"""Make-functions of the ``ThreePlanes::Session`` object: a calibration session made, its
settings checked, its nominal parameters set (from a file's, the CAD model's or a Robot's);
one transaction each (:mod:`.changes`).

Typical use (``freecadcmd``)::

    from ThreePlanesWorkbench.document import make_session
    session = make_session.make_session(doc, nominal, planes=planes,
                                        nominal_source="nominal.json")
"""

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.document.cad_nominal import read_nominal_from_cad
from ThreePlanesWorkbench.document.changes import new_object, recompute_checked, transaction
from ThreePlanesWorkbench.document.kinds import require_kind
from ThreePlanesWorkbench.document.objects import METHODS, PlanesProxy, SessionProxy
from ThreePlanesWorkbench.document.robot_object import robot_nominal
from ThreePlanesWorkbench.document.session_contents import session_nominal


def make_session(doc, nominal, planes=None, nominal_source="", plane_map="", probe_radius=0.0,
                 compensated=True, method="full", label="Session", robot=None):
    """A calibration session holding the nominal parameters and the measurement settings.

    ``nominal`` is a :class:`~ThreePlanesWorkbench.engine.robot.params.RobotParameters`
    (validated here), or None with
    ``robot``, a ``ThreePlanes::Robot`` whose current nominal the session
    takes and records (``Robot``, ``NominalSource`` "Robot: <label>"; each
    calibration takes the Robot's nominal again, see
    :func:`nominal_from_robot`); ``planes`` the Planes object, if any
    (default: the Robot's); ``plane_map`` the CMM labels of the planes
    (``alpha=LABEL,beta=LABEL,gamma=LABEL``).
    """
    _check_settings(plane_map, probe_radius, method)
    if robot is not None:
        if nominal is not None:
            raise InputError("give the nominal or the Robot it comes from, not both")
        nominal = robot_nominal(robot)
        nominal_source = nominal_source or robot_source(robot)
        planes = robot.Planes if planes is None else planes
    if planes is not None:
        require_kind(planes, PlanesProxy.Type)
    nominal_json = nominal.validate(nominal_source or None).to_json()
    with transaction(doc, "New calibration session"):
        obj = new_object(doc, "App::DocumentObjectGroupPython", SessionProxy, "Session", label)
        obj.Planes = planes
        obj.Robot = robot
        obj.NominalJson = nominal_json
        obj.NominalSource = nominal_source
        obj.PlaneMap = plane_map
        obj.ProbeRadius = float(probe_radius)
        obj.Compensated = bool(compensated)
        obj.Method = method
        recompute_checked(doc, [obj])
    return obj


def _check_settings(plane_map, probe_radius, method):
    parse_plane_map(plane_map)
    if not (np.isfinite(probe_radius) and probe_radius >= 0):
        raise InputError(f"probe radius {probe_radius!r} mm must be a finite number >= 0")
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} (use {' or '.join(METHODS)})")


def set_nominal(session, nominal, source=""):
    """Replace the session's nominal parameters (validated; one transaction)."""
    require_kind(session, SessionProxy.Type)
    text = nominal.validate(source or None).to_json()
    with transaction(session.Document, "Set the nominal parameters"):
        session.NominalJson = text
        session.NominalSource = source
    return session


def nominal_from_cad(session, container=None):
    """Set the session's nominal parameters from the robot drawn in the document.

    Uses the session's Planes object for the base frame and the naming
    convention of :mod:`ThreePlanesWorkbench.document.cad_nominal`; one
    transaction. Returns the parameters.
    """
    require_kind(session, SessionProxy.Type)
    if session.Planes is None:
        raise InputError(f"{session.Label} has no Planes object to place the base frame",
                         element=session.Label)
    params = read_nominal_from_cad(session.Planes, container)
    where = container.Label if container is not None else session.Document.Name
    set_nominal(session, params, f"CAD model: {where}")
    return params


def robot_source(robot):
    """A Session's ``NominalSource`` for a nominal taken from ``robot``."""
    return f"Robot: {robot.Label}"


def nominal_from_robot(session):
    """Take the session's Robot's current nominal (the CAD model may have changed since).

    A session without a Robot keeps its nominal. When the Robot's nominal
    differs from the session's, the session's is replaced (one transaction;
    ``NominalSource`` says so). Returns the session's nominal
    :class:`~ThreePlanesWorkbench.engine.robot.params.RobotParameters`; raises
    :class:`InputError` when the Robot fails a check.
    """
    require_kind(session, SessionProxy.Type)
    robot = getattr(session, "Robot", None)
    if robot is None:
        return session_nominal(session)
    params = robot_nominal(robot)
    if params.to_json() != session.NominalJson:
        set_nominal(session, params, robot_source(robot))
    return session_nominal(session)
