"""The ``ThreePlanes::Robot`` object: the nominal robot bound to the CAD model's geometry.

A Robot links, for each of the six links, the features of the CAD model
that define it (any imported STEP assembly will do; the features are
picked, not named):

- the platform joint centre and the carriage joint centre at home: a
  vertex, a spherical face (its centre), a circular edge (its centre), a
  datum point, or a local coordinate system (its origin);
- the track: a linear edge (its ends bound the stroke), a cylindrical face
  (its axis; its two ends bound the stroke), or a datum line (direction
  only: two picked limits give the stroke); two picked limits (points of
  the kinds above, projected on the track) may bound the stroke of any
  track;
- the link length: the distance of the two centres at home, a value (bind
  it with an expression to a spreadsheet alias, a sketch's dimension or a
  Draft dimension: ``Sheet.l1``), or a link solid or line (its length
  between its planar end faces).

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
:data:`LENGTH_SOURCES`), ``Link{i}Length``, ``Link{i}LengthObject``.
Robot-wide: ``Planes``, ``OnTrackTolerance``, ``ClosureTolerance``;
outputs ``NominalJson``, ``Problems``, ``Condition``.
"""

import json
from dataclasses import dataclass, field

import numpy as np
import Part

import FreeCAD
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import cad_nominal, geometry
from ThreePlanesWorkbench.document.conversions import matrix_from_placement
from ThreePlanesWorkbench.document.objects import _add, _Proxy
from ThreePlanesWorkbench.document.summaries import parameter_lines
from ThreePlanesWorkbench.engine.robot.params import LINKS, RobotParameters
from ThreePlanesWorkbench.engine.robot.robot_definition import (CLOSURE_TOLERANCE_MM,
                                                                ON_TRACK_TOLERANCE_MM,
                                                                LinkGeometry, LinkProblem,
                                                                RobotDefinition, define_robot)

ROBOT_TYPE = "ThreePlanes::Robot"
#: Where a link's length comes from (``Link{i}LengthFrom``), the default first.
LENGTH_SOURCES = ("Distance at home", "Value", "Link solid or line")
#: The features a joint centre, a track and a length may be, in words (messages, panel).
POINT_KINDS = "a vertex, a spherical face, a circular edge, a datum point or a coordinate system"
TRACK_KINDS = "a linear edge, a cylindrical face or a datum line"


def link_property(i, role):
    """Name of link ``i``'s (1..6) property ``role`` (``"Platform"``, ``"Track"``...)."""
    return f"Link{i}{role}"


@dataclass
class LinkPicks:
    """The features that define one link: ``(object, "Element")`` pairs (``""`` for the
    whole object), as the Robot's properties hold them and the panel collects them."""

    platform: tuple = None
    carriage: tuple = None
    track: tuple = None
    limits: list = field(default_factory=list)
    reversed: bool = False
    length_from: str = LENGTH_SOURCES[0]
    length: float = 0.0
    length_expression: str = ""  # binds the length (e.g. "Sheet.l1"): an edited sheet follows
    length_object: object = None


# -- reading features in the document frame {d} ---------------------------------------------
def _where(obj, sub):
    """``"Ball3.Face1"``: the element and the object that owns it (not the path to it)."""
    if sub and "." in sub:
        try:
            obj, sub = geometry.resolve_element(obj, sub)
        except InputError:
            pass
    return f"{obj.Label}.{sub}" if sub else obj.Label


def element_shape(obj, sub):
    """The shape of ``obj``'s element ``sub`` (``"Face3"``, ``"Part.Body.Face3"``, ``""`` for
    the whole object), placed in the document's global frame {d}: through every container
    above ``obj`` (App::Part, Body, the link groups of a STEP import) and along the path."""
    top, path = geometry.document_path(obj)
    try:
        shape = Part.getShape(top, path + sub, needSubElement=True)
    except Exception:  # FreeCAD raises assorted errors for bad paths
        shape = None
    if shape is None or shape.isNull():
        raise InputError(f"{_where(obj, sub)} has no shape", element=_where(obj, sub))
    return shape


def _is_coordinate_system(obj):
    return "CoordinateSystem" in obj.TypeId or obj.isDerivedFrom("App::Placement")


def _xyz(v):
    return np.array([v.x, v.y, v.z], dtype=float)


def point_of(obj, sub=""):
    """``(point (3,), kind)``: the joint centre a feature stands for, in {d} (mm)."""
    owner, element = geometry.resolve_element(obj, sub) if sub else (obj, "")
    where = _where(obj, sub)
    if not element and _is_coordinate_system(owner):
        return _xyz(owner.getGlobalPlacement().Base), "coordinate system"
    shape = element_shape(obj, sub)
    if isinstance(shape, Part.Vertex):
        return _xyz(shape.Point), "vertex"
    if isinstance(shape, Part.Face):
        if isinstance(shape.Surface, Part.Sphere):
            return _xyz(shape.Surface.Center), "spherical face"
        raise InputError(f"{where} is a {type(shape.Surface).__name__.lower()} face, not a "
                         f"sphere; a joint centre is {POINT_KINDS}", element=where)
    if isinstance(shape, Part.Edge):
        if isinstance(shape.Curve, Part.Circle):
            return _xyz(shape.Curve.Center), "circular edge"
        raise InputError(f"{where} is a {type(shape.Curve).__name__.lower()} edge, not a "
                         f"circle; a joint centre is {POINT_KINDS}", element=where)
    # A whole object: a datum point, or a solid that is one sphere (a ball clicked in the tree).
    if len(shape.Vertexes) == 1 and not shape.Edges:
        return _xyz(shape.Vertexes[0].Point), "datum point"
    spheres = [f for f in shape.Faces if isinstance(f.Surface, Part.Sphere)]
    if len(shape.Faces) == 1 and spheres:
        return _xyz(spheres[0].Surface.Center), "sphere"
    raise InputError(f"{where} is not a point; a joint centre is {POINT_KINDS}", element=where)


def track_of(obj, sub=""):
    """``(points (2, 3), has_ends, kind)``: two points of a track's line in {d} (mm), and
    whether they are the track's ends (a datum line has none)."""
    owner, element = geometry.resolve_element(obj, sub) if sub else (obj, "")
    where = _where(obj, sub)
    shape = element_shape(obj, sub)
    if not element and owner.isDerivedFrom("Part::Datum") and len(shape.Edges) == 1:
        line = shape.Edges[0].Curve
        if isinstance(line, (Part.Line, Part.LineSegment)):
            start = _xyz(line.Location)
            return np.array([start, start + _xyz(line.Direction)]), False, "datum line"
    if isinstance(shape, Part.Face) or (not element and len(
            [f for f in shape.Faces if isinstance(f.Surface, Part.Cylinder)]) == 1):
        face = shape if isinstance(shape, Part.Face) else next(
            f for f in shape.Faces if isinstance(f.Surface, Part.Cylinder))
        if not isinstance(face.Surface, Part.Cylinder):
            raise InputError(f"{where} is a {type(face.Surface).__name__.lower()} face, not a "
                             f"cylinder; a track is {TRACK_KINDS}", element=where)
        axis = face.Surface.Axis
        centre, direction = _xyz(face.Surface.Center), _xyz(axis) / axis.Length
        u0, _, v0, v1 = face.ParameterRange
        # The face's extent along its axis: its two boundary circles, projected on the axis.
        along = [(_xyz(face.valueAt(u0, v)) - centre) @ direction for v in (v0, v1)]
        return np.array([centre + a * direction for a in along]), True, "cylindrical face"
    edges = [shape] if isinstance(shape, Part.Edge) else (shape.Edges if not element else [])
    if len(edges) == 1 and isinstance(edges[0].Curve, (Part.Line, Part.LineSegment)):
        edge = edges[0]
        ends = np.array([_xyz(edge.valueAt(edge.FirstParameter)),
                         _xyz(edge.valueAt(edge.LastParameter))])
        return ends, True, "linear edge"
    raise InputError(f"{where} is not a straight track; a track is {TRACK_KINDS}",
                     element=where)


def picks_geometry(picks, i):
    """``(LinkGeometry, notes)`` of link ``i`` (1..6) from its :class:`LinkPicks`, or raise
    :class:`InputError` saying what is missing or of the wrong kind."""
    missing = [name for name, pick in (("platform joint", picks.platform),
                                       ("carriage joint", picks.carriage),
                                       ("track", picks.track)) if not pick]
    if missing:
        raise InputError(f"no {' and no '.join(missing)} picked")
    P, p_kind = point_of(*picks.platform)
    B, b_kind = point_of(*picks.carriage)
    track, has_ends, t_kind = track_of(*picks.track)
    limits = None
    if picks.limits:
        if len(picks.limits) != 2:
            raise InputError(f"{len(picks.limits)} track limit picked: pick two or none")
        limits = np.array([point_of(*pick)[0] for pick in picks.limits])
    elif not has_ends:
        raise InputError("a datum line has no ends: pick two limits of the carriage's travel")
    length = None
    if picks.length_from == "Value":
        length = float(picks.length)
    elif picks.length_from == "Link solid or line":
        if picks.length_object is None:
            raise InputError("no link solid or line picked for the length")
        axis = P - B
        length = cad_nominal.link_length(picks.length_object, axis / np.linalg.norm(axis))
    elif picks.length_from != LENGTH_SOURCES[0]:
        raise InputError(f"unknown length source {picks.length_from!r}")
    notes = {"platform": p_kind, "carriage": b_kind, "track": t_kind}
    return LinkGeometry(P, B, track, length=length, limits=limits,
                        reversed=bool(picks.reversed)), notes


@dataclass
class RobotReading:
    """What the picks make: the engine's :class:`RobotDefinition` (``definition.params`` is
    the nominal, None on any error) and per link (0-based) its geometry in {d} or None."""

    definition: RobotDefinition
    geometry: list

    @property
    def problems(self):
        return self.definition.problems


def read_robot(planes, picks, on_track_tolerance=ON_TRACK_TOLERANCE_MM,
               closure_tolerance=CLOSURE_TOLERANCE_MM):
    """The nominal and its checks from six :class:`LinkPicks` and a Planes object.

    Changes nothing in the document (the panel calls it as the user picks).
    A link whose features are missing or of the wrong kind gets a
    ``"geometry"`` problem; the engine checks the links read (those of the
    whole robot once all six are).
    """
    problems, links = [], []
    for i, pick in enumerate(picks, start=1):
        try:
            links.append(picks_geometry(pick, i)[0])
        except InputError as exc:
            problems.append(LinkProblem(i, "geometry", exc.message))
            links.append(None)
    if planes is None:
        problems.insert(0, LinkProblem(0, "geometry", "no Planes object: the platform frame "
                                                     "is unknown"))
    elif "Invalid" in planes.State:
        problems.insert(0, LinkProblem(0, "geometry", f"{planes.Label} is invalid: pick "
                                                     f"its faces again"))
    if any(p.link == 0 for p in problems):
        return RobotReading(RobotDefinition(problems=problems), links)
    dTp = matrix_from_placement(planes.NominalFrame)
    definition = define_robot(links, dTp, on_track_tolerance, closure_tolerance)
    definition.problems = problems + definition.problems  # the links read so far, checked
    return RobotReading(definition, links)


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
