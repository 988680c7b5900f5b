"""A robot of Part primitives (balls at the joints, cylinders for the rails) for the Robot
object's tests (document and GUI); not a test module (its name is outside tp_doc_*)."""
import FreeCAD
import numpy as np
import Part

from ThreePlanesWorkbench.document import demo_model, make_planes
from ThreePlanesWorkbench.document.conversions import placement_from_matrix, vector
from ThreePlanesWorkbench.document.robot_features import LinkPicks, element_shape
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix

#: Where the robot stands in the document: {p} at home seen from {d}.
dTp = pose_to_matrix([312.0, -145.0, 460.0, 27.0, 1.5, -2.0])
#: Primitives' centres and axes are exact in OCC; placements compose in double precision
#: with |x| ~ 600 mm: a few 1e-13 mm. Cylinder lengths from a face's parameter range are
#: exact too. 1e-9 mm is far below any machining tolerance.
EXACT_MM = 1e-9
#: A STEP file writes coordinates with 13 significant digits (1e-13 relative, 1e-10 mm
#: at 600 mm) and its placements as axis placements re-normalised on reading: 1e-8 mm.
STEP_MM = 1e-8
BALL_RADIUS = 4.0
RAIL_RADIUS = 3.0


def build_primitive_robot(doc, params, dTp=dTp):
    """A robot of Part primitives, drawn at home: the end-effector solid with its three
    planes, a ball at each joint, a cylinder along each track over its stroke.

    ``Robot`` (App::Part) > ``Platform`` (App::Part at dTp: EndEffector, Ball P1..P6),
    ``Base`` (App::Part at dTp too, as a vendor's base assembly would be: Rail1..6,
    Ball B1..B6). Returns the objects by label.
    """
    robot = doc.addObject("App::Part", "Robot")
    platform = doc.addObject("App::Part", "Platform")
    base = doc.addObject("App::Part", "Base")
    robot.addObject(platform)
    robot.addObject(base)
    platform.Placement = placement_from_matrix(dTp)
    base.Placement = placement_from_matrix(dTp)
    ee = doc.addObject("Part::Feature", "EndEffector")
    ee.Shape = demo_model.end_effector_shape(params.P)
    platform.addObject(ee)
    for i in range(6):
        ball = doc.addObject("Part::Sphere", f"PlatformBall{i + 1}")
        ball.Radius = BALL_RADIUS
        ball.Placement.Base = vector(params.P[i])
        platform.addObject(ball)
        ball = doc.addObject("Part::Sphere", f"CarriageBall{i + 1}")
        ball.Radius = BALL_RADIUS
        ball.Placement.Base = vector(params.B[i])
        base.addObject(ball)
        lo, hi = params.stroke[i]
        rail = doc.addObject("Part::Cylinder", f"Rail{i + 1}")
        rail.Radius = RAIL_RADIUS
        rail.Height = float(hi - lo)
        rail.Placement = FreeCAD.Placement(vector(params.B[i] + lo * params.u[i]),
                                           FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1),
                                                            vector(params.u[i])))
        base.addObject(rail)
    doc.recompute()
    return {o.Label: o for o in doc.Objects}


def plane_face_names(ee, dTp=dTp):
    """``[alpha, beta, gamma]`` face names of the end-effector ``ee``, found by their outward
    normals in {d} (a STEP import renumbers faces and may bake placements in)."""
    normals = demo_model.design_normals() @ dTp[:3, :3].T
    names = []
    for n in normals:
        for k, face in enumerate(element_shape(ee, "").Faces):
            if face.findPlane(1e-7) is None:
                continue
            u0, u1, v0, v1 = face.ParameterRange
            fn = np.array(tuple(face.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))))
            offset = (np.array(tuple(face.Vertexes[0].Point)) - dTp[:3, 3]) @ n
            if np.linalg.norm(fn - n) < 1e-7 and abs(offset) < 1e-6:
                names.append(f"Face{k + 1}")
                break
    assert len(names) == 3, names
    return names


def planes_on(doc, ee, dTp=dTp):
    """The Planes object on the end-effector's alpha, beta, gamma faces."""
    return make_planes.make_planes(doc, *[(ee, name) for name in plane_face_names(ee, dTp)])


def assembly_path(obj, sub):
    """``(top-level object, "Part.Child.Obj.Face1")``: a click on ``obj``'s element in the 3D
    view, as FreeCAD reports it for an object inside App::Part containers."""
    names, top = [obj.Name], obj
    parent = obj.getParentGeoFeatureGroup()
    while parent is not None:
        top = parent
        names.insert(0, parent.Name)
        parent = parent.getParentGeoFeatureGroup()
    if top is obj:
        return obj, sub
    return top, ".".join(names[1:]) + "." + sub


def cylinder_face(obj):
    return next(f"Face{k + 1}" for k, f in enumerate(obj.Shape.Faces)
                if isinstance(f.Surface, Part.Cylinder))


def ball_picks(objects, lengths=None):
    """Six LinkPicks: the balls (whole objects) and the rails' cylindrical faces."""
    picks = []
    for i in range(1, 7):
        rail = objects[f"Rail{i}"]
        picks.append(LinkPicks(platform=(objects[f"PlatformBall{i}"], ""),
                               carriage=(objects[f"CarriageBall{i}"], "Face1"),
                               track=(rail, cylinder_face(rail))))
    for i, expression in (lengths or {}).items():
        picks[i - 1].length_from = "Value"
        picks[i - 1].length_expression = expression
    return picks


