"""Make-functions of the ``ThreePlanes::Robot`` object (one transaction each, :mod:`.changes`).

Typical use (``freecadcmd``), with the robot's features picked from an
imported STEP assembly or filled from the naming convention::

    from ThreePlanesWorkbench.document import make_robot, make_session, robot_features
    picks = robot_features.picks_from_naming_convention(doc, container=robot_part)
    robot = make_robot.make_robot(doc, planes, picks)       # NominalJson, Problems
    session = make_session.make_session(doc, None, planes=planes, robot=robot)

A link's features are given as :class:`~.robot_features.LinkPicks`: ``(object,
"Element")`` pairs, ``""`` for a whole object (a datum point, a sphere, a
track line).
"""

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.document.changes import new_object, transaction
from ThreePlanesWorkbench.document.kinds import require_kind
from ThreePlanesWorkbench.document.objects import PlanesProxy
from ThreePlanesWorkbench.document.robot_features import LENGTH_SOURCES
from ThreePlanesWorkbench.document.robot_object import ROBOT_TYPE, RobotProxy, link_property


def _link_value(pick):
    if not pick:
        return None
    obj, sub = pick
    return (obj, [sub] if sub else [])


def _write_picks(robot, picks):
    picks = list(picks)
    if len(picks) != LINKS:
        raise InputError(f"a robot has {LINKS} links, {len(picks)} given")
    for i, pick in enumerate(picks, start=1):
        if pick.length_from not in LENGTH_SOURCES:
            raise InputError(f"link {i}: unknown length source {pick.length_from!r} (use "
                             f"{', '.join(LENGTH_SOURCES)})")
        setattr(robot, link_property(i, "Platform"), _link_value(pick.platform))
        setattr(robot, link_property(i, "Carriage"), _link_value(pick.carriage))
        setattr(robot, link_property(i, "Track"), _link_value(pick.track))
        # [sub] even for a whole object: an empty list drops the entry from the property.
        setattr(robot, link_property(i, "Limits"), [(obj, [sub]) for obj, sub in pick.limits])
        setattr(robot, link_property(i, "Reversed"), bool(pick.reversed))
        setattr(robot, link_property(i, "LengthFrom"), pick.length_from)
        robot.setExpression(link_property(i, "Length"), pick.length_expression or None)
        if not pick.length_expression:
            setattr(robot, link_property(i, "Length"), float(pick.length))
        setattr(robot, link_property(i, "LengthObject"), pick.length_object)


def make_robot(doc, planes, picks, label="Robot definition"):
    """A ``ThreePlanes::Robot`` bound to the features ``picks`` (six LinkPicks).

    The nominal is in ``planes``' platform frame. Refuses (InputError naming
    the link, document unchanged) features of the wrong kind and failed
    checks. Returns the Robot, whose ``NominalJson`` holds the nominal.
    """
    require_kind(planes, PlanesProxy.Type)
    with transaction(doc, "Define the robot"):
        robot = new_object(doc, "App::FeaturePython", RobotProxy, "Robot", label)
        robot.Planes = planes
        _write_picks(robot, picks)
        _recompute_robot(robot)
    return robot


def _recompute_robot(robot):
    """Recompute; raise an InputError naming the Robot and its first failed check."""
    robot.Document.recompute()
    if "Invalid" in robot.State or "Error" in robot.State:
        problems = [p for p in robot.Problems if not p.startswith("warning:")]
        raise InputError(f"{robot.Label}: {problems[0] if problems else 'recompute failed'}"
                         + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""),
                         element=robot.Label)


def set_robot(robot, picks=None, planes=None, on_track_tolerance=None, closure_tolerance=None):
    """Change a Robot's features, Planes or tolerances (one transaction, checked as make_robot)."""
    require_kind(robot, ROBOT_TYPE)
    with transaction(robot.Document, "Change the robot"):
        if planes is not None:
            robot.Planes = require_kind(planes, PlanesProxy.Type)
        if picks is not None:
            _write_picks(robot, picks)
        if on_track_tolerance is not None:
            robot.OnTrackTolerance = float(on_track_tolerance)
        if closure_tolerance is not None:
            robot.ClosureTolerance = float(closure_tolerance)
        robot.touch()
        _recompute_robot(robot)
    return robot


__all__ = ["make_robot", "set_robot"]
