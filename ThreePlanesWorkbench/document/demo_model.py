"""The embedded default CAD model: the robot, drawn at home, with its end-effector's three planes.

:func:`build_robot` draws a six-track robot from its parameters in the naming
convention of :mod:`ThreePlanesWorkbench.document.cad_nominal`, so that the
parameters read back from the drawing are the ones it was drawn from:

- ``Robot`` (App::Part, placed at dTb: where the base frame is in the document)
  - ``Platform`` (App::Part, at the platform frame = the base frame at home)
    - ``EndEffector``: the platform disc with a measuring corner machined on
      it: three planes alpha (z = 0, outward +z), beta (contains the x axis)
      and gamma (through the origin), not perpendicular to each other, the
      faces of a convex corner at the platform frame's origin;
    - ``P1`` .. ``P6``: datum points (Part::Vertex) of the platform joints, on
      pins standing on the disc;
  - ``Base`` (App::Part): ``BasePlate``, tracks ``T1`` .. ``T6`` (Part::Line over
    the stroke), carriages ``Carriage1`` .. ``6``, carriage joints ``B1`` .. ``B6``;
  - ``Links``: cylinders ``L1`` .. ``L6`` of length l_i from B_i toward P_i.

The planes' design is the digital twin's (``engine.simulate.twin``: beta tilted
``BETA_TILT_DEG`` from the xz plane, gamma's normal ``GAMMA_NORMAL``), so the
probe points the twin simulates lie on these faces.
"""

import numpy as np
import Part

import FreeCAD
from ThreePlanesWorkbench.document.changes import transaction
from ThreePlanesWorkbench.document.conversions import placement_from_matrix, vector
from ThreePlanesWorkbench.engine.simulate import plane_corner as twin_design
from ThreePlanesWorkbench.core.errors import InputError

#: The platform disc: radius and z range in {p} (mm); joint pins rise from its top.
DISC_RADIUS = 70.0
DISC_Z = (-34.0, -24.0)
PIN_RADIUS = 3.0
#: The measuring corner block on the disc: x and y range in {p} (mm), down to the disc.
CORNER_XY = (-45.0, 12.0)
#: Sizes of the other parts (mm).
LINK_RADIUS = 2.5
CARRIAGE_SIZE = (14.0, 14.0, 18.0)
BASE_PLATE_THICKNESS = 10.0
#: Faces matched to the design planes within this (mm, and unitless for normals).
MATCH_TOLERANCE = 1e-7


def design_normals():
    """Outward unit normals of alpha, beta, gamma in {p} (the twin's design)."""
    gamma = np.asarray(twin_design.GAMMA_NORMAL, dtype=float)
    return np.array([[0.0, 0.0, 1.0], twin_design.beta_normal(np.radians(
        twin_design.BETA_TILT_DEG)), gamma / np.linalg.norm(gamma)])


def _half_space(normal, size=1000.0):
    """A box standing for the half-space n . x <= 0 near the origin."""
    box = Part.makeBox(size, size, size, FreeCAD.Vector(-size / 2, -size / 2, -size))
    rotation = FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), vector(normal))
    box.Placement = FreeCAD.Placement(FreeCAD.Vector(0, 0, 0), rotation)
    return box


def end_effector_shape(P, normals=None):
    """The end-effector solid in {p}: disc, joint pins under ``P`` (6, 3), measuring corner."""
    normals = design_normals() if normals is None else np.asarray(normals, dtype=float)
    lo, hi = CORNER_XY
    depth = -DISC_Z[1]
    corner = Part.makeBox(hi - lo, hi - lo, depth + 1.0, FreeCAD.Vector(lo, lo, -depth))
    for n in normals:
        corner = corner.common(_half_space(n))
    disc = Part.makeCylinder(DISC_RADIUS, DISC_Z[1] - DISC_Z[0],
                             FreeCAD.Vector(0, 0, DISC_Z[0]))
    pins = [Part.makeCylinder(PIN_RADIUS, p[2] - DISC_Z[1], FreeCAD.Vector(p[0], p[1], DISC_Z[1]))
            for p in P if p[2] > DISC_Z[1]]
    solid = disc.fuse([corner] + pins).removeSplitter()
    if len(solid.Solids) != 1:
        raise RuntimeError(f"the end-effector came out as {len(solid.Solids)} solids")
    return solid.Solids[0]


def plane_faces(shape, normals):
    """``{"alpha": "FaceN", ...}``: the faces of ``shape`` lying in the planes through the
    origin with the given outward normals (in the shape's own coordinates)."""
    names = {}
    for k, plane in enumerate(("alpha", "beta", "gamma")):
        n = np.asarray(normals[k], dtype=float)
        for j, face in enumerate(shape.Faces):
            if face.findPlane(1e-7) is None:
                continue
            u0, u1, v0, v1 = face.ParameterRange
            fn = face.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))
            p = face.Vertexes[0].Point
            if (np.linalg.norm(np.array(tuple(fn)) - n) < MATCH_TOLERANCE
                    and abs(n @ np.array(tuple(p))) < MATCH_TOLERANCE * 1e3):
                names[plane] = f"Face{j + 1}"
                break
        else:
            raise RuntimeError(f"the end-effector has no face in the plane {plane}")
    return names


def _vertex(doc, name, point):
    obj = doc.addObject("Part::Vertex", name)
    obj.X, obj.Y, obj.Z = (float(v) for v in point)
    return obj


def _line(doc, name, start, end):
    obj = doc.addObject("Part::Line", name)
    obj.X1, obj.Y1, obj.Z1 = (float(v) for v in start)
    obj.X2, obj.Y2, obj.Z2 = (float(v) for v in end)
    return obj


def _cylinder_along(doc, name, start, toward, length, radius):
    """A cylinder of ``length`` from ``start`` in the direction of ``toward``."""
    axis = np.asarray(toward, dtype=float) - np.asarray(start, dtype=float)
    obj = doc.addObject("Part::Cylinder", name)
    obj.Radius = radius
    obj.Height = float(length)
    obj.Placement = FreeCAD.Placement(vector(start), FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1),
                                                                      vector(axis)))
    return obj


def build_robot(doc, params, dTb=None, normals=None, label="Robot"):
    """Draw the robot ``params`` at home in ``doc`` (one transaction).

    ``dTb`` (4, 4) places the base frame in the document (default identity;
    e.g. the CMM's mTb so that CMM points fall on the model). The tracks span
    ``params.stroke`` (required). Returns ``{"robot", "platform",
    "end_effector", "faces"}`` where ``faces`` maps alpha/beta/gamma to the
    end-effector's face names.
    """
    if params.stroke is None:
        raise InputError("the robot's strokes are needed to draw its tracks")
    params = params.copy().validate()
    normals = design_normals() if normals is None else np.asarray(normals, dtype=float)
    shape = end_effector_shape(params.P, normals)
    faces = plane_faces(shape, normals)
    with transaction(doc, "Build the robot model"):
        robot = doc.addObject("App::Part", "Robot")
        robot.Label = label
        if dTb is not None:
            robot.Placement = placement_from_matrix(dTb)
        platform = doc.addObject("App::Part", "Platform")
        base = doc.addObject("App::Part", "Base")
        links = doc.addObject("App::Part", "Links")
        for part in (platform, base, links):
            robot.addObject(part)
        end_effector = doc.addObject("Part::Feature", "EndEffector")
        end_effector.Shape = shape
        platform.addObject(end_effector)
        for i in range(6):
            platform.addObject(_vertex(doc, f"P{i + 1}", params.P[i]))
        low = min(float(np.min(params.B[:, 2] + params.stroke[:, 0] * params.u[:, 2])),
                  float(np.min(params.B[:, 2])))
        radius = float(np.max(np.linalg.norm(params.B[:, :2], axis=1))) + 20.0
        plate = doc.addObject("Part::Cylinder", "BasePlate")
        plate.Radius = radius
        plate.Height = BASE_PLATE_THICKNESS
        plate.Placement.Base = FreeCAD.Vector(0, 0, low - 15.0 - BASE_PLATE_THICKNESS)
        base.addObject(plate)
        for i in range(6):
            b, u = params.B[i], params.u[i]
            base.addObject(_line(doc, f"T{i + 1}", b + params.stroke[i, 0] * u,
                                 b + params.stroke[i, 1] * u))
            sx, sy, sz = CARRIAGE_SIZE
            carriage = doc.addObject("Part::Box", f"Carriage{i + 1}")
            carriage.Length, carriage.Width, carriage.Height = sx, sy, sz
            rotation = FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), vector(u))
            carriage.Placement = FreeCAD.Placement(
                vector(b), rotation).multiply(FreeCAD.Placement(
                    FreeCAD.Vector(-sx / 2, -sy / 2, -sz / 2), FreeCAD.Rotation()))
            base.addObject(carriage)
            base.addObject(_vertex(doc, f"B{i + 1}", b))
            links.addObject(_cylinder_along(doc, f"L{i + 1}", b, params.P[i], params.l[i],
                                            LINK_RADIUS))
        doc.recompute()
    return {"robot": robot, "platform": platform, "end_effector": end_effector, "faces": faces}
