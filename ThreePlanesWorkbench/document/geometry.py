"""Geometry read from FreeCAD shapes, handed to the engine as numpy arrays.

Shapes are taken in the document's global frame {d}: an object inside
``App::Part`` containers is placed by its global placement. Planes of the
CAD model are planar faces of a solid; their normals are the OUTWARD normals
of the solid (SPEC.md section 1), checked against the solid itself.
"""

import numpy as np
import Part

import FreeCAD
from ThreePlanesWorkbench.engine.measure import frames
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES

#: A face is planar when it deviates from a plane by less than this (mm).
PLANARITY_TOLERANCE_MM = 1e-6
#: Step (fraction of the solid's diagonal) off a face to test which side is material.
SIDE_TEST_FRACTION = 1e-4


def containers(obj):
    """The containers holding ``obj``, innermost first: App::Part, Body, groups, and the
    App::LinkGroup a STEP import through the GUI makes (``getGlobalPlacement`` and
    ``getParentGeoFeatureGroup`` pass over link groups)."""
    chain, current = [], obj
    while True:
        parent = next((p for p in current.InList
                       if current in (getattr(p, "Group", None) or [])
                       or current in (getattr(p, "ElementList", None) or [])), None)
        if parent is None or parent in chain:
            return chain
        chain.append(parent)
        current = parent


def document_path(obj):
    """``(top, "Parent.Child.")``: the top-level container of ``obj`` and the sub-object path
    from it to ``obj`` (``(obj, "")`` for a top-level object)."""
    chain = containers(obj)
    if not chain:
        return obj, ""
    names = [o.Name for o in reversed(chain[:-1])] + [obj.Name]
    return chain[-1], ".".join(names) + "."


def global_shape(obj):
    """A copy of ``obj.Shape`` placed in the document's global frame (through every
    container's placement, link groups included)."""
    shape = getattr(obj, "Shape", None)
    if shape is None or shape.isNull():
        raise InputError(f"{obj.Label} has no shape", element=obj.Label)
    top, path = document_path(obj)
    if not path:
        shape = shape.copy()
        shape.Placement = obj.getGlobalPlacement()
        return shape
    return Part.getShape(top, path, needSubElement=True)


def resolve_element(obj, sub):
    """``(owner, element)`` of a link target: ``sub`` is ``"Face3"`` or a path ``"A.B.Face3"``."""
    if "." not in sub:
        return obj, sub
    prefix, element = sub.rsplit(".", 1)
    owner = obj.getSubObject(prefix + ".", retType=1)
    if owner is None:
        raise InputError(f"{obj.Label}: no sub-object {prefix!r}", element=f"{obj.Label}.{sub}")
    return owner, element


def solid_face(obj, sub):
    """``(face, solid, where)``: the face ``sub`` of ``obj`` and the solid it bounds, in {d}.

    Raises :class:`InputError` when the element is not a face of a solid.
    """
    owner, element = resolve_element(obj, sub)
    where = f"{owner.Label}.{element}"
    if not element.startswith("Face"):
        raise InputError(f"{element} is not a face", element=where)
    shape = global_shape(owner)
    try:
        face = shape.getElement(element)
    except Exception:  # OCC raises assorted errors for a missing index
        raise InputError(f"{owner.Label} has no {element} (it has {len(shape.Faces)} faces)",
                         element=where) from None
    solid = next((s for s in shape.Solids if any(f.isSame(face) for f in s.Faces)), None)
    if solid is None:
        raise InputError("the face does not bound a solid, so its outward side is unknown",
                         element=where)
    return face, solid, where


def outward_plane(face, solid, where):
    """``(point, normal)`` of a planar face: a point inside the face and the outward unit normal.

    The normal is the face's oriented normal, confirmed by probing the solid
    just off the face on both sides (material behind, none in front).
    """
    if face.findPlane(PLANARITY_TOLERANCE_MM) is None:
        raise InputError(f"the face is not planar (a {type(face.Surface).__name__} surface)",
                         element=where)
    points, triangles = face.tessellate(0.1)
    corners = np.array([[p.x, p.y, p.z] for p in points])[np.array(triangles)]
    areas = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                    corners[:, 2] - corners[:, 0]), axis=1)
    point = corners[np.argmax(areas)].mean(axis=0)  # inside the face, even a non-convex one
    u0, u1, v0, v1 = face.ParameterRange
    n = face.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))
    normal = np.array([n.x, n.y, n.z]) / n.Length
    step = SIDE_TEST_FRACTION * max(solid.BoundBox.DiagonalLength, 1.0)
    front = solid.isInside(FreeCAD.Vector(*(point + step * normal)), 0.0, True)
    back = solid.isInside(FreeCAD.Vector(*(point - step * normal)), 0.0, True)
    if back and not front:
        return point, normal
    if front and not back:
        return point, -normal
    raise InputError("cannot tell the material side of the face (a wall thinner than "
                     f"{step:.3g} mm, or a face inside the solid)", element=where)


def planes_of(planes_obj):
    """``[(point, normal)] * 3`` (alpha, beta, gamma) of a Planes object's faces, in {d}."""
    faces = []
    for name in PLANE_NAMES:
        link = getattr(planes_obj, name.capitalize())
        if not link or not link[1]:
            raise InputError(f"{planes_obj.Label}: the plane {name} is not picked (no face)",
                             element=planes_obj.Label)
        target, subs = link
        if len(subs) != 1:
            raise InputError(f"{planes_obj.Label}: the plane {name} must be exactly one face, "
                             f"not {len(subs)}", element=planes_obj.Label)
        faces.append((name,) + solid_face(target, subs[0]))
    for k in range(3):
        for j in range(k):
            if faces[k][3] == faces[j][3]:  # the same element of the same object
                raise InputError(f"{faces[j][0]} and {faces[k][0]} are the same face",
                                 element=faces[k][3])
    out = []
    for name, face, solid, where in faces:
        try:
            out.append(outward_plane(face, solid, where))
        except InputError as exc:
            raise InputError(f"plane {name}: {exc.message}", element=exc.element) from None
    return out


def nominal_frame(planes):
    """dTp (4, 4) and the geometry figures of ``[(point, normal)] * 3`` (engine.measure.frames)."""
    (p_a, n_a), (p_b, n_b), (p_g, n_g) = planes
    geo = frames.check_frame_geometry(n_a, n_b, n_g)
    return frames.platform_frame(p_a, n_a, p_b, n_b, p_g, n_g, check=False), geo
