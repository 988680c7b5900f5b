"""Nominal parameters from the CAD model: the naming convention, frames and round trips."""
import json
import unittest
import warnings

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import cad_nominal, make_session, session_contents
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from tp_docfixtures import new_document, robot_with_planes, snapshot

# Coordinates go through one placement product and its inverse in double precision
# (|x| ~ 600 mm): a few 1e-13 mm; OCC's face centres of mass (the link lengths) are
# integrals, exact here to ~1e-12 mm. 1e-9 mm is far below any machining tolerance.
TOLERANCE_MM = 1e-9


class TestNominalFromCad(unittest.TestCase):
    def _assert_same(self, read, params):
        np.testing.assert_allclose(read.P, params.P, atol=TOLERANCE_MM)
        np.testing.assert_allclose(read.B, params.B, atol=TOLERANCE_MM)
        np.testing.assert_allclose(read.u, params.u, atol=1e-12)
        np.testing.assert_allclose(read.l, params.l, atol=TOLERANCE_MM)
        np.testing.assert_allclose(read.stroke, params.stroke, atol=TOLERANCE_MM)

    def test_default_robot_round_trips_anywhere_in_the_document(self):
        doc = new_document(self, "CadDefault")
        dTb = pose_to_matrix([412.0, -230.5, 77.0, 141.0, -0.4, 0.3])
        built, planes = robot_with_planes(doc, default_nominal(), dTb=dTb)
        read = cad_nominal.read_nominal_from_cad(planes, container=built["robot"])
        self._assert_same(read, default_nominal())
        # The SPEC's JSON of the model reads back as the same robot.
        again = RobotParameters.from_dict(json.loads(read.to_json()))
        self._assert_same(again, default_nominal())

    def test_twin_truth_with_tilted_tracks_round_trips(self):
        twin = make_twin(seed=11)
        self.assertGreater(np.max(np.abs(twin.truth.u[:, :2])), 1e-3)  # tracks not vertical
        doc = new_document(self, "CadTruth")
        built, planes = robot_with_planes(doc, twin.truth, dTb=twin.mTb)
        read = cad_nominal.read_nominal_from_cad(planes)  # whole document searched
        self._assert_same(read, twin.truth)

    def test_coordinate_system_and_spreadsheet_stand_in(self):
        import PartDesign  # (registers the LCS type in the console)
        doc = new_document(self, "CadLcs")
        params = default_nominal()
        built, planes = robot_with_planes(doc, params, dTb=np.eye(4))
        platform = built["platform"]
        p1 = doc.getObjectsByLabel("P1")[0]
        doc.removeObject(p1.Name)
        body = doc.addObject("PartDesign::Body", "Body")
        platform.addObject(body)
        lcs = body.newObject("PartDesign::CoordinateSystem", "JointFrame")
        lcs.Label = "P1"
        lcs.Placement = FreeCAD.Placement(FreeCAD.Vector(*params.P[0]),
                                          FreeCAD.Rotation(10, 20, 30))
        sheet = doc.addObject("Spreadsheet::Sheet", "Dimensions")
        sheet.set("A1", "95.0005")
        sheet.setAlias("A1", "l3")
        built["robot"].addObject(sheet)
        doc.recompute()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            read = cad_nominal.read_nominal_from_cad(planes, container=built["robot"])
        np.testing.assert_allclose(read.P, params.P, atol=TOLERANCE_MM)
        self.assertEqual(read.l[2], 95.0005)
        np.testing.assert_allclose(np.delete(read.l, 2), np.delete(params.l, 2),
                                   atol=TOLERANCE_MM)
        # 0.5 um longer than the drawn link: home closes to -0.5 um, under the 1 um warning.
        self.assertFalse([w for w in caught if issubclass(w.category, ThreePlanesWarning)])
        sheet.set("A1", "95.01")
        doc.recompute()
        with self.assertWarns(ThreePlanesWarning):
            self.assertEqual(cad_nominal.read_nominal_from_cad(planes).l[2], 95.01)

    def test_links_drawn_as_a_bar_or_a_line(self):
        params = default_nominal()
        doc = new_document(self, "CadLinks")
        built, planes = robot_with_planes(doc, params, dTb=pose_to_matrix([5, 6, 7, 8, 9, 10]))
        links = doc.getObject("Links")
        axis = params.P[1] - params.B[1]
        axis /= np.linalg.norm(axis)
        doc.removeObject(doc.getObjectsByLabel("L2")[0].Name)
        bar = doc.addObject("Part::Box", "Bar")
        bar.Length, bar.Width, bar.Height = 4.0, 6.0, 95.0
        rotation = FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), FreeCAD.Vector(*axis))
        bar.Placement = FreeCAD.Placement(FreeCAD.Vector(*params.B[1]), rotation).multiply(
            FreeCAD.Placement(FreeCAD.Vector(-2.0, -3.0, 0.0), FreeCAD.Rotation()))
        bar.Label = "L2"
        links.addObject(bar)
        doc.removeObject(doc.getObjectsByLabel("L5")[0].Name)
        line = doc.addObject("Part::Line", "Rod")
        (line.X1, line.Y1, line.Z1), (line.X2, line.Y2, line.Z2) = params.B[4], params.P[4]
        line.Label = "L5"
        links.addObject(line)
        doc.recompute()
        read = cad_nominal.read_nominal_from_cad(planes, container=built["robot"])
        np.testing.assert_allclose(read.l, params.l, atol=TOLERANCE_MM)
        bar.Placement = FreeCAD.Placement(FreeCAD.Vector(*params.B[1]), FreeCAD.Rotation())
        doc.recompute()  # the bar now stands vertical, across the line between its joints
        with self.assertRaises(InputError) as ctx:
            cad_nominal.read_nominal_from_cad(planes, container=built["robot"])
        self.assertIn("L2: a solid link needs two planar end faces", str(ctx.exception))

    def test_session_takes_its_nominal_from_the_model_in_one_step(self):
        doc = new_document(self, "CadSession")
        built, planes = robot_with_planes(doc, default_nominal())
        session = make_session.make_session(doc, make_twin(seed=1).truth, planes=planes,
                                            nominal_source="elsewhere")
        make_session.nominal_from_cad(session, built["robot"])
        self.assertEqual(doc.UndoNames[0], "Set the nominal parameters")
        self.assertEqual(session.NominalSource, "CAD model: Robot")
        self._assert_same(session_contents.session_nominal(session), default_nominal())

    def test_missing_and_misplaced_objects_are_named(self):
        doc = new_document(self, "CadBad")
        built, planes = robot_with_planes(doc, default_nominal())
        doc.removeObject(doc.getObjectsByLabel("T4")[0].Name)
        doc.removeObject(doc.getObjectsByLabel("L6")[0].Name)
        with self.assertRaises(InputError) as ctx:
            cad_nominal.read_nominal_from_cad(planes)
        self.assertIn("lacks T4", str(ctx.exception))

        doc2 = new_document(self, "CadOffTrack")
        built, planes = robot_with_planes(doc2, default_nominal(), dTb=np.eye(4))
        b2 = doc2.getObjectsByLabel("B2")[0]
        b2.X = b2.X.Value + 0.5  # tracks are vertical: 0.5 mm sideways
        doc2.recompute()
        session = make_session.make_session(doc2, default_nominal(), planes=planes)
        before = (snapshot(doc2), session.NominalJson, doc2.UndoCount)
        with self.assertRaises(InputError) as ctx:
            make_session.nominal_from_cad(session)
        self.assertIn("B2 is 0.5 mm off its track T2", str(ctx.exception))
        self.assertEqual((snapshot(doc2), session.NominalJson, doc2.UndoCount), before)

        doc2.removeObject(doc2.getObjectsByLabel("L6")[0].Name)
        b2.X = b2.X.Value - 0.5
        doc2.recompute()
        with self.assertRaises(InputError) as ctx:
            cad_nominal.read_nominal_from_cad(planes)
        self.assertIn("no length for link 6", str(ctx.exception))


if __name__ == "__main__":
    unittest.main()
