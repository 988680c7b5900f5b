"""The CAD features that define a robot, read in the document frame {d}, and the nominal
they make.

For each of the six links (a :class:`LinkPicks`; any imported STEP assembly will
do: the features are picked, not named):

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

:func:`read_robot` reads them (mm, in {d}) and
:func:`engine.robot.robot_definition.define_robot` turns them into the nominal
parameters in the platform frame of a Planes object, with the checks (B on its
track, |P - B| = l at home, links distinct, conditioning at home). The
``ThreePlanes::Robot`` object (:mod:`.robot_object`) keeps the picks and the result.
A model drawn by the naming convention of :mod:`.cad_nominal` gives its picks at once
(:func:`picks_from_naming_convention`).
"""

from dataclasses import dataclass, field

import numpy as np
import Part

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.document import cad_nominal, geometry
from ThreePlanesWorkbench.document.conversions import matrix_from_placement
from ThreePlanesWorkbench.engine.robot.robot_definition import (CLOSURE_TOLERANCE_MM,
                                                                ON_TRACK_TOLERANCE_MM,
                                                                LinkGeometry, LinkProblem,
                                                                RobotDefinition, define_robot)

#: Where a link's length comes from (``Link{i}LengthFrom``), the default first.
LENGTH_SOURCES = ("Distance at home", "Value", "Link solid or line")
#: The features a joint centre, a track and a length may be, in words (messages, panel).
POINT_KINDS = "a vertex, a spherical face, a circular edge, a datum point or a coordinate system"
TRACK_KINDS = "a linear edge, a cylindrical face or a datum line"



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


# -- the picks of a model drawn by the naming convention -----------------------------
def picks_from_naming_convention(doc, container=None):
    """The six LinkPicks of a model that follows the naming convention of :mod:`.cad_nominal`.

    P1..P6, B1..B6 (points or coordinate systems), T1..T6 (track lines,
    from the lowest to the highest carriage position), lengths from
    spreadsheet aliases l1..l6 (bound by an expression, so an edited sheet
    follows) or the links L1..L6. Raises :class:`InputError` listing what is
    missing.
    """
    objects = cad_nominal.convention_objects(doc, container)
    sheet_values = cad_nominal.sheet_lengths(objects)  # refuses an alias given twice, differing
    aliases = _sheet_aliases(objects)
    picks = []
    for i in range(1, LINKS + 1):
        pick = LinkPicks(platform=(objects[f"P{i}"], ""), carriage=(objects[f"B{i}"], ""),
                         track=(objects[f"T{i}"], ""))
        # The convention's u runs from the track line's start to its end; the Robot's
        # default points toward the platform joint: reversed where the two differ.
        P, B = point_of(*pick.platform)[0], point_of(*pick.carriage)[0]
        ends = track_of(*pick.track)[0]
        pick.reversed = bool((ends[1] - ends[0]) @ (P - B) < 0)
        if i in aliases:
            pick.length_from = "Value"
            pick.length_expression = aliases[i]
            pick.length = sheet_values[i]  # what the expression gives now (the panel shows it)
        elif f"L{i}" in objects:
            pick.length_from = "Link solid or line"
            pick.length_object = objects[f"L{i}"]
        else:
            raise InputError(f"no length for link {i}: draw L{i} or give a spreadsheet cell "
                             f"the alias l{i}", element=doc.Name)
        picks.append(pick)
    return picks


def _sheet_aliases(objects):
    """``{link: "Sheet.l3"}``: the expressions of spreadsheet cells aliased l1..l6."""
    found = {}
    for i, obj in cad_nominal.length_cells(objects):
        found.setdefault(i, f"{obj.Name}.l{i}")
    return found
