"""The ``ThreePlanes::Robot`` object: the nominal robot bound to the CAD model's geometry.

A Robot links, for each of the six links, the features of the CAD model
that define it (the kinds of feature each may be, and how they are read:
:mod:`.robot_features`; any imported STEP assembly will do: the features
are picked, not named).

On recompute the Robot reads the features in the document frame {d}, and
:func:`engine.robot.robot_definition.define_robot` turns them into the nominal
parameters in the platform frame of its Planes object, with the checks
(B on its track, |P - B| = l at home, links distinct, conditioning at
home). ``NominalJson`` then holds the nominal (the SPEC's parameters
schema), ``Problems`` the failed checks as ``"link i: ..."`` lines; an
error leaves ``NominalJson`` empty and the object invalid, so no stale
nominal is ever read. Editing the CAD recomputes the Robot: the nominal follows.

Properties (per link i = 1..6, group "Link i"): ``Link{i}Platform``,
``Link{i}Carriage``, ``Link{i}Track`` (links to a feature: an object and
one element, or the whole object), ``Link{i}Limits`` (none or two
points), ``Link{i}Reversed``, ``Link{i}LengthFrom`` (one of
:data:`.robot_features.LENGTH_SOURCES`), ``Link{i}Length``, ``Link{i}LengthObject``.
Robot-wide: ``Planes``, ``OnTrackTolerance``, ``ClosureTolerance``;
outputs ``NominalJson``, ``Problems``, ``Condition``.
"""

import json

import numpy as np

import FreeCAD
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.document import geometry
from ThreePlanesWorkbench.document.objects import _add, _Proxy
from ThreePlanesWorkbench.document.robot_features import (LENGTH_SOURCES, POINT_KINDS,
                                                          TRACK_KINDS, LinkPicks, read_robot)
from ThreePlanesWorkbench.document.summaries import parameter_lines
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.robot.robot_definition import (CLOSURE_TOLERANCE_MM,
                                                                ON_TRACK_TOLERANCE_MM)

ROBOT_TYPE = "ThreePlanes::Robot"


def link_property(i, role):
    """Name of link ``i``'s (1..6) property ``role`` (``"Platform"``, ``"Track"``...)."""
    return f"Link{i}{role}"


# -- the document object ---------------------------------------------------------------------
class RobotProxy(_Proxy):
    """The nominal robot bound to the CAD model (module docstring)."""

    Type = ROBOT_TYPE
    summaries = {"NominalJson": ("NominalParameters", parameter_lines)}

    def add_properties(self, obj):
        _add(obj, "App::PropertyLink", "Planes", "Robot",
             "The three planes (ThreePlanes::Planes): the platform frame the nominal is in")
        _add(obj, "App::PropertyLinkListGlobal", "Containers", "Robot",
             "Containers (App::Part) placing the linked features: moving them recomputes")
        obj.setEditorMode("Containers", 2)
        if "OnTrackTolerance" not in obj.PropertiesList:
            _add(obj, "App::PropertyLength", "OnTrackTolerance", "Checks",
                 "Largest distance of a carriage joint from its track's line")
            obj.OnTrackTolerance = ON_TRACK_TOLERANCE_MM
        if "ClosureTolerance" not in obj.PropertiesList:
            _add(obj, "App::PropertyLength", "ClosureTolerance", "Checks",
                 "Largest | |P - B| - l | at home for a length given as a value or a solid")
            obj.ClosureTolerance = CLOSURE_TOLERANCE_MM
        for i in range(1, LINKS + 1):
            group = f"Link {i}"
            _add(obj, "App::PropertyLinkSubGlobal", link_property(i, "Platform"), group,
                 f"Platform joint centre of link {i}: {POINT_KINDS}")
            _add(obj, "App::PropertyLinkSubGlobal", link_property(i, "Carriage"), group,
                 f"Carriage joint centre of link {i} with the motor at home: {POINT_KINDS}")
            _add(obj, "App::PropertyLinkSubGlobal", link_property(i, "Track"), group,
                 f"Track of link {i}: {TRACK_KINDS}")
            _add(obj, "App::PropertyLinkSubListGlobal", link_property(i, "Limits"), group,
                 f"Two points bounding link {i}'s stroke (projected on the track), or none: "
                 f"the track's ends")
            _add(obj, "App::PropertyBool", link_property(i, "Reversed"), group,
                 f"Positive motor {i} moves the carriage away from the platform joint's side")
            name = link_property(i, "LengthFrom")
            if name not in obj.PropertiesList:
                obj.addProperty("App::PropertyEnumeration", name, group,
                                f"Where link {i}'s length comes from")
                setattr(obj, name, list(LENGTH_SOURCES))
            _add(obj, "App::PropertyLength", link_property(i, "Length"), group,
                 f"Length of link {i} when LengthFrom is Value (bind it to a spreadsheet "
                 f"alias or a dimension with an expression)")
            _add(obj, "App::PropertyLinkGlobal", link_property(i, "LengthObject"), group,
                 f"Solid or line of link {i} when LengthFrom is 'Link solid or line'")
        _add(obj, "App::PropertyString", "NominalJson", "Nominal",
             "Nominal robot parameters in the platform frame, SPEC JSON "
             "(threeplanes/robot-parameters@1); empty while a check fails", hidden=True)
        _add(obj, "App::PropertyStringList", "NominalParameters", "Nominal",
             "The nominal parameters read from the model, per link: P, B (mm), u, l (mm); "
             "empty while a check fails", read_only=True)
        _add(obj, "App::PropertyStringList", "Problems", "Nominal",
             "Failed checks, 'link i: ...' (warnings start with 'warning:')", read_only=True)
        _add(obj, "App::PropertyFloat", "Condition", "Nominal",
             "Condition number of the scaled 6x6 inverse Jacobian at home (1 = isotropic)",
             read_only=True)

    def onChanged(self, obj, prop):  # FreeCAD's name
        super().onChanged(obj, prop)
        if prop.startswith("Link") and "Restore" not in obj.State and \
                "Containers" in obj.PropertiesList:
            containers = linked_containers(obj)
            if list(obj.Containers) != containers:
                obj.Containers = containers

    def execute(self, obj):
        reading = read_robot(obj.Planes, robot_picks(obj), float(obj.OnTrackTolerance.Value),
                             float(obj.ClosureTolerance.Value))
        definition = reading.definition
        obj.Problems = [str(p) if p.severity == "error" else f"warning: {p}"
                        for p in definition.problems]
        obj.Condition = float(definition.condition) if np.isfinite(definition.condition) \
            else -1.0
        params = definition.params
        obj.NominalJson = params.to_json() if params is not None else ""
        if params is None:
            first = definition.errors[0]
            more = len(definition.errors) - 1
            raise InputError(f"{first}" + (f" (and {more} more)" if more else ""))


def robot_picks(obj):
    """The six :class:`LinkPicks` a Robot object holds."""
    picks = []
    expressions = dict(obj.ExpressionEngine)
    for i in range(1, LINKS + 1):
        def link(role):
            value = getattr(obj, link_property(i, role))
            if not value or value[0] is None:
                return None
            target, subs = value
            subs = [s for s in (subs or []) if s]
            return (target, subs[0] if subs else "")
        limits = []
        for target, subs in getattr(obj, link_property(i, "Limits")):
            limits.extend((target, s) for s in (subs or [""]))
        picks.append(LinkPicks(
            platform=link("Platform"), carriage=link("Carriage"), track=link("Track"),
            limits=limits, reversed=bool(getattr(obj, link_property(i, "Reversed"))),
            length_from=getattr(obj, link_property(i, "LengthFrom")),
            length=float(getattr(obj, link_property(i, "Length")).Value),
            length_expression=expressions.get(link_property(i, "Length"), ""),
            length_object=getattr(obj, link_property(i, "LengthObject"))))
    return picks


def linked_containers(obj):
    """The containers (App::Part, Body...) placing the features a Robot links to."""
    found = []
    targets = []
    for name in obj.PropertiesList:
        if not name.startswith("Link"):
            continue
        value = getattr(obj, name)
        if isinstance(value, FreeCAD.DocumentObject):
            targets.append((value, ""))
        elif isinstance(value, tuple) and value and isinstance(value[0], FreeCAD.DocumentObject):
            targets.extend((value[0], s) for s in (value[1] or [""]))
        elif isinstance(value, list):
            for item in value:
                if isinstance(item, tuple) and item:
                    targets.extend((item[0], s) for s in (item[1] or [""]))
    for target, sub in targets:
        owner = geometry.resolve_element(target, sub)[0] if sub and "." in sub else target
        for container in geometry.containers(owner) + geometry.containers(target):
            if container not in found:
                found.append(container)
    return found


def robot_nominal(robot):
    """The Robot's current nominal :class:`RobotParameters` (recomputed first).

    Raises :class:`InputError` naming the link that fails a check.
    """
    if getattr(getattr(robot, "Proxy", None), "Type", None) != ROBOT_TYPE:
        raise InputError(f"{getattr(robot, 'Label', robot)} is not a {ROBOT_TYPE} object")
    robot.touch()
    robot.Document.recompute()
    if not robot.NominalJson:
        problems = [p for p in robot.Problems if not p.startswith("warning:")]
        raise InputError(f"{robot.Label} has no nominal: "
                         f"{'; '.join(problems) or 'it is not recomputed'}",
                         element=robot.Label)
    return RobotParameters.from_dict(json.loads(robot.NominalJson),
                                     source=f"{robot.Label}.NominalJson")
