"""The Planes object: faces of a solid -> outward normals and the nominal platform frame."""
import unittest

import FreeCAD
import numpy as np
import Part

from ThreePlanesWorkbench.document import make_planes
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.core.errors import InputError
from tp_docfixtures import new_document, placement_matrix, robot_with_planes, snapshot


def _box(doc, base=(5.0, 6.0, 7.0), size=(10.0, 20.0, 30.0)):
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = size
    box.Placement.Base = FreeCAD.Vector(*base)
    doc.recompute()
    return box


class TestPlanesFrame(unittest.TestCase):
    def test_box_corner_gives_the_closed_form_frame(self):
        # Part::Box faces: Face1 x=0 (-x), Face3 y=0 (-y), Face6 z=H (+z). alpha = top,
        # beta = front, gamma = left: Z = +z, X = n_beta x n_alpha = (-y) x z = -x,
        # Y = Z x X = -y, origin at the corner (0, 0, H) of the box.
        doc = new_document(self, "PlanesBox")
        box = _box(doc)
        planes = make_planes.make_planes(doc, (box, "Face6"), (box, "Face3"), (box, "Face1"))
        T = placement_matrix(planes.NominalFrame)
        expected = np.array([[-1, 0, 0, 5], [0, -1, 0, 6], [0, 0, 1, 37], [0, 0, 0, 1.0]])
        np.testing.assert_allclose(T, expected, atol=1e-12)
        for prop, n in (("AlphaNormal", (0, 0, 1)), ("BetaNormal", (0, -1, 0)),
                        ("GammaNormal", (-1, 0, 0))):
            np.testing.assert_allclose(tuple(getattr(planes, prop)), n, atol=1e-15)
        self.assertAlmostEqual(planes.AngleAlphaBeta.Value, 90.0, places=10)
        self.assertAlmostEqual(planes.OutOfPlane.Value, 90.0, places=10)
        self.assertAlmostEqual(planes.Condition, 1.0, places=12)
        self.assertEqual(planes.Proxy.Type, "ThreePlanes::Planes")

    def test_default_end_effector_defines_the_base_frame_where_the_robot_stands(self):
        # The design puts alpha at z = 0, beta through the x axis and gamma through the
        # origin of the platform, so the frame of the faces is the robot's placement.
        doc = new_document(self, "PlanesDefault")
        dTb = pose_to_matrix([120.0, -40.0, 15.0, 30.0, 2.0, -1.0])
        built, planes = robot_with_planes(doc, dTb=dTb)
        np.testing.assert_allclose(placement_matrix(planes.NominalFrame), dTb, atol=1e-9)
        # beta is tilted 15 deg from the xz plane: 75 deg from alpha; none perpendicular.
        self.assertAlmostEqual(planes.AngleAlphaBeta.Value, 75.0, places=9)
        for angle in (planes.AngleAlphaGamma, planes.AngleBetaGamma):
            self.assertLess(angle.Value, 89.0)
        # Outward: a step along each normal leaves the solid, a step against it enters.
        solid = built["end_effector"].Shape.copy()
        solid.Placement = built["end_effector"].getGlobalPlacement()
        for name in ("Alpha", "Beta", "Gamma"):
            p, n = getattr(planes, f"{name}Point"), getattr(planes, f"{name}Normal")
            self.assertFalse(solid.isInside(p + n * 0.01, 0.0, True))
            self.assertTrue(solid.isInside(p - n * 0.01, 0.0, True))

    def test_faces_given_by_a_path_from_the_assembly(self):
        # The GUI's selection names a face from the top object: "Platform.EndEffector.Face8".
        doc = new_document(self, "PlanesPath")
        dTb = pose_to_matrix([50.0, 60.0, -70.0, -20.0, 1.0, 3.0])
        built, planes = robot_with_planes(doc, dTb=dTb)
        robot, faces = built["robot"], built["faces"]
        by_path = make_planes.make_planes(
            doc, *[(robot, f"Platform.EndEffector.{faces[n]}")
                   for n in ("alpha", "beta", "gamma")], label="ByPath")
        np.testing.assert_allclose(placement_matrix(by_path.NominalFrame), dTb, atol=1e-9)
        self.assertIn(robot, by_path.Containers)

    def test_frame_follows_the_model_on_recompute(self):
        doc = new_document(self, "PlanesMove")
        built, planes = robot_with_planes(doc, dTb=np.eye(4))
        moved = pose_to_matrix([10.0, 20.0, 30.0, 5.0, -3.0, 2.0])
        built["robot"].Placement = FreeCAD.Placement(FreeCAD.Matrix(*moved.ravel()))
        doc.recompute()
        np.testing.assert_allclose(placement_matrix(planes.NominalFrame), moved, atol=1e-9)
        # Moving the end-effector inside the robot moves the frame too.
        step = pose_to_matrix([0.0, 0.0, 5.0, 90.0, 0.0, 0.0])
        built["end_effector"].Placement = FreeCAD.Placement(FreeCAD.Matrix(*step.ravel()))
        doc.recompute()
        np.testing.assert_allclose(placement_matrix(planes.NominalFrame), moved @ step,
                                   atol=1e-9)

    def test_undo_removes_the_planes(self):
        doc = new_document(self, "PlanesUndo")
        box = _box(doc)
        before = snapshot(doc)
        make_planes.make_planes(doc, (box, "Face6"), (box, "Face3"), (box, "Face1"))
        self.assertEqual(doc.UndoNames[0], "Pick the three planes")
        doc.undo()
        self.assertEqual(snapshot(doc), before)


class TestPlanesRefused(unittest.TestCase):
    """Bad faces raise InputError and leave the document as it was."""

    def _refused(self, doc, faces, words):
        before, undo = snapshot(doc), doc.UndoCount
        with self.assertRaises(InputError) as ctx:
            make_planes.make_planes(doc, *faces)
        self.assertIn(words, str(ctx.exception))
        self.assertEqual(snapshot(doc), before)
        self.assertEqual(doc.UndoCount, undo)
        self.assertFalse(doc.HasPendingTransaction)
        return ctx.exception

    def test_curved_face(self):
        doc = new_document(self, "PlanesCurved")
        cylinder = doc.addObject("Part::Cylinder", "Cylinder")
        box = _box(doc)
        doc.recompute()
        self._refused(doc, [(cylinder, "Face1"), (box, "Face3"), (box, "Face1")], "not planar")

    def test_same_face_twice(self):
        doc = new_document(self, "PlanesSame")
        box = _box(doc)
        self._refused(doc, [(box, "Face6"), (box, "Face6"), (box, "Face1")], "same face")

    def test_parallel_faces(self):
        doc = new_document(self, "PlanesParallel")
        box = _box(doc)
        self._refused(doc, [(box, "Face6"), (box, "Face5"), (box, "Face1")], "beta")

    def test_face_of_no_solid(self):
        doc = new_document(self, "PlanesNoSolid")
        box = _box(doc)
        sheet = doc.addObject("Part::Feature", "Sheet")
        sheet.Shape = Part.makePlane(10, 10)
        doc.recompute()
        self._refused(doc, [(box, "Face6"), (box, "Face3"), (sheet, "Face1")], "solid")

    def test_missing_face(self):
        doc = new_document(self, "PlanesMissing")
        box = _box(doc)
        error = self._refused(doc, [(box, "Face6"), (box, "Face3"), (box, "Face99")],
                              "no Face99")
        self.assertEqual(error.element, "Box.Face99")

    def test_bad_repick_keeps_the_previous_faces(self):
        doc = new_document(self, "PlanesRepick")
        box = _box(doc)
        planes = make_planes.make_planes(doc, (box, "Face6"), (box, "Face3"), (box, "Face1"))
        frame = placement_matrix(planes.NominalFrame)
        with self.assertRaises(InputError):
            make_planes.set_planes(planes, gamma=(box, "Face6"))
        self.assertEqual(list(planes.Gamma[1]), ["Face1"])
        np.testing.assert_array_equal(placement_matrix(planes.NominalFrame), frame)
        make_planes.set_planes(planes, gamma=(box, "Face2"))  # x = L, normal +x: X stays -x
        self.assertEqual(list(planes.Gamma[1]), ["Face2"])
        np.testing.assert_allclose(placement_matrix(planes.NominalFrame)[:3, 3], (15, 6, 37),
                                   atol=1e-12)


if __name__ == "__main__":
    unittest.main()
