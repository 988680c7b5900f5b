"""Nominal robot parameters read from a CAD assembly in the document.

Naming convention (object ``Label``s, searched in a container such as the
robot's ``App::Part``, or in the whole document):

- ``P1`` .. ``P6``: the platform joint centres; ``B1`` .. ``B6``: the carriage
  joint centres with every motor at home (h = 0). Each is a datum point (an
  object whose shape is a single vertex, e.g. ``Part::Vertex`` or
  ``PartDesign::Point``) or a local coordinate system / placement object
  (its origin is the joint centre).
- ``T1`` .. ``T6``: the tracks, each a straight line (one linear edge, e.g.
  ``Part::Line``) running from the carriage's lowest to its highest position:
  its direction from start to end is the direction of positive motor
  displacement u_i; its ends give the stroke ``[h_min, h_max]`` (measured from
  B_i along u_i). B_i must lie on its track.
- link lengths: a spreadsheet cell with the alias ``l1`` .. ``l6`` (a drawn
  dimension, which wins), else the link ``L1`` .. ``L6``: a line (its
  length) or a solid with two planar end faces square to the line from B_i
  to P_i (a cylinder's caps, a bar's ends: their distance along that line).

The CAD model is drawn at home. The base frame is the platform frame at home
(SPEC.md section 1), so both P_i and B_i, u_i are expressed in the platform
frame {p} that the three planes (a ``ThreePlanes::Planes`` object) define in
the document: ``x_b = inverse(dTp) . x_d``.
"""

import numpy as np
import Part

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.document import geometry
from ThreePlanesWorkbench.document.conversions import matrix_from_placement
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.core.errors import InputError

#: B_i farther than this (mm) from the line of its track is refused.
CAD_ON_TRACK_TOLERANCE_MM = 1e-6
#: End faces of a solid link: normal along the joint-to-joint line within this angle (rad).
END_FACE_ANGLE_TOLERANCE = 1e-6


def _descendants(container):
    """Objects inside ``container`` (App::Part, groups), recursively."""
    found, stack = [], list(getattr(container, "Group", []))
    while stack:
        obj = stack.pop(0)
        found.append(obj)
        stack.extend(getattr(obj, "Group", []) or [])
    return found


def labelled_objects(doc, container=None):
    """``{label: object}`` of the objects searched (the container's, or the document's)."""
    objects = _descendants(container) if container is not None else doc.Objects
    table = {}
    for obj in objects:
        table.setdefault(obj.Label, obj)
    return table


def convention_objects(doc, container=None):
    """``{label: object}`` of the objects searched, once P1..P6, B1..B6 and T1..T6 are all
    there; else an :class:`InputError` listing the labels missing."""
    objects = labelled_objects(doc, container)
    wanted = [f"{k}{i}" for k in ("P", "B", "T") for i in range(1, LINKS + 1)]
    missing = [name for name in wanted if name not in objects]
    if missing:
        where = container.Label if container is not None else doc.Name
        raise InputError(f"the robot model lacks {', '.join(missing)} (see the naming "
                         f"convention: P1..P6, B1..B6 points, T1..T6 track lines, L1..L6 "
                         f"links or spreadsheet aliases l1..l6)", element=where)
    return objects


def joint_centre(obj):
    """The point a datum point / LCS object stands for, in {d} (mm)."""
    if "CoordinateSystem" in obj.TypeId or obj.isDerivedFrom("App::Placement"):
        # A local coordinate system or placement object: its origin.
        p = obj.getGlobalPlacement().Base
        return np.array([p.x, p.y, p.z])
    shape = getattr(obj, "Shape", None)
    if shape is not None and not shape.isNull() and shape.Vertexes and not shape.Edges:
        if len(shape.Vertexes) != 1:
            raise InputError(f"{obj.Label} has {len(shape.Vertexes)} vertices; a joint centre "
                             f"is one point", element=obj.Label)
        p = geometry.global_shape(obj).Vertexes[0].Point
        return np.array([p.x, p.y, p.z])
    raise InputError(f"{obj.Label} is neither a datum point nor a coordinate system",
                     element=obj.Label)


def track_line(obj):
    """``(start, end)`` (3,) of a track's straight edge, in {d} (mm)."""
    shape = geometry.global_shape(obj)
    if len(shape.Edges) != 1 or not isinstance(shape.Edges[0].Curve, Part.Line):
        raise InputError(f"{obj.Label} is not one straight line (it has {len(shape.Edges)} "
                         f"edges)", element=obj.Label)
    edge = shape.Edges[0]
    a, b = edge.valueAt(edge.FirstParameter), edge.valueAt(edge.LastParameter)
    start, end = np.array([a.x, a.y, a.z]), np.array([b.x, b.y, b.z])
    if np.linalg.norm(end - start) <= 0:
        raise InputError(f"{obj.Label} has zero length", element=obj.Label)
    return start, end


def link_length(obj, axis):
    """Length (mm) of a link drawn as a line, or as a solid with two planar end faces.

    ``axis`` is the unit direction from the link's carriage joint to its
    platform joint in {d}; the end faces are the planar faces square to it
    (a cylinder's caps, a bar's ends) and the length is their distance along it.
    """
    shape = geometry.global_shape(obj)
    if not shape.Faces:
        if len(shape.Edges) == 1 and isinstance(shape.Edges[0].Curve, Part.Line):
            return float(shape.Edges[0].Length)
        raise InputError(f"{obj.Label}: a link is one straight line or a solid",
                         element=obj.Label)
    ends = []
    for face in shape.Faces:
        plane = face.findPlane(geometry.PLANARITY_TOLERANCE_MM)
        if plane is not None and np.linalg.norm(np.cross(tuple(plane.Axis), axis)) < \
                END_FACE_ANGLE_TOLERANCE:
            ends.append(np.array(tuple(face.CenterOfMass)))
    if len(ends) != 2:
        raise InputError(f"{obj.Label}: a solid link needs two planar end faces square to the "
                         f"line between its joints, it has {len(ends)}", element=obj.Label)
    return float(abs((ends[1] - ends[0]) @ axis))


def length_cells(objects):
    """``(link, sheet)`` for every spreadsheet among ``objects`` with a cell aliased
    ``l1`` .. ``l6``, in the objects' order."""
    for obj in objects.values():
        if obj.TypeId != "Spreadsheet::Sheet":
            continue
        for i in range(1, LINKS + 1):
            if obj.getCellFromAlias(f"l{i}"):
                yield i, obj


def sheet_lengths(objects):
    """``{link: length}`` from spreadsheet cells aliased ``l1`` .. ``l6``."""
    found = {}
    for i, obj in length_cells(objects):
        value = obj.get(f"l{i}")
        length = float(getattr(value, "Value", value))
        if i in found and found[i][0] != length:
            raise InputError(f"l{i} is given twice with different values "
                             f"({found[i][1]}: {found[i][0]}, {obj.Label}: {length})",
                             element=obj.Label)
        found[i] = (length, obj.Label)
    return {i: v[0] for i, v in found.items()}


def read_nominal_from_cad(planes, container=None, validate=True):
    """The nominal :class:`RobotParameters` of the robot drawn in ``planes``' document.

    ``planes`` is the ``ThreePlanes::Planes`` object on the end-effector (its
    ``NominalFrame`` is the base frame in the document); ``container``
    limits the search for the labels (e.g. the robot's ``App::Part``).
    Raises :class:`InputError` for missing or malformed objects; warns (via
    ``validate``) when home does not close exactly.
    """
    doc = planes.Document
    doc.recompute()
    if "Invalid" in planes.State:
        raise InputError(f"{planes.Label} is invalid: recompute it first", element=planes.Label)
    dTb = matrix_from_placement(planes.NominalFrame)
    bTd = invert_transform(dTb)
    objects = convention_objects(doc, container)
    lengths_from_sheet = sheet_lengths(objects)

    def to_base(points):
        return points @ bTd[:3, :3].T + bTd[:3, 3]

    P = to_base(np.array([joint_centre(objects[f"P{i}"]) for i in range(1, LINKS + 1)]))
    B = to_base(np.array([joint_centre(objects[f"B{i}"]) for i in range(1, LINKS + 1)]))
    u, stroke, l = np.zeros((LINKS, 3)), np.zeros((LINKS, 2)), np.zeros(LINKS)
    for i in range(LINKS):
        start, end = to_base(np.array(track_line(objects[f"T{i + 1}"])))
        u[i] = (end - start) / np.linalg.norm(end - start)
        off = B[i] - start
        distance = np.linalg.norm(off - (off @ u[i]) * u[i])
        if distance > CAD_ON_TRACK_TOLERANCE_MM:
            raise InputError(f"B{i + 1} is {distance:.6g} mm off its track T{i + 1}",
                             element=objects[f"B{i + 1}"].Label)
        stroke[i] = [(start - B[i]) @ u[i], (end - B[i]) @ u[i]]
        if i + 1 in lengths_from_sheet:
            l[i] = lengths_from_sheet[i + 1]
        elif f"L{i + 1}" in objects:
            axis = (P[i] - B[i]) @ bTd[:3, :3]  # joint-to-joint direction back in {d}
            l[i] = link_length(objects[f"L{i + 1}"], axis / np.linalg.norm(axis))
        else:
            raise InputError(f"no length for link {i + 1}: draw L{i + 1} or give a "
                             f"spreadsheet cell the alias l{i + 1}", element=doc.Name)
    params = RobotParameters(P, B, u, l, stroke=stroke)
    source = f"{doc.Name} (CAD)"
    return params.validate(source) if validate else params
