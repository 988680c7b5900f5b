"""The ThreePlanes::Robot object on real geometry: primitives, a STEP round trip, CAD edits,
sessions that follow the Robot, saving and reopening, the naming convention."""
import json
import os
import subprocess
import tempfile
import unittest

import FreeCAD
import Import
import numpy as np

import ThreePlanesWorkbench
from ThreePlanesWorkbench.document import (cad_nominal, calibrate_session, kinds,
                                           make_measurements, make_robot, make_session,
                                           robot_features)
from ThreePlanesWorkbench.document.conversions import vector
from ThreePlanesWorkbench.document.robot_object import robot_nominal
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.core.errors import InputError
from tp_docfixtures import new_document, placement_matrix, robot_with_planes, snapshot
from tp_robotfixtures import EXACT_MM, STEP_MM, ball_picks, build_primitive_robot, \
    cylinder_face, dTp, planes_on


def assert_robot(test, read, params, tolerance):
    np.testing.assert_allclose(read.P, params.P, atol=tolerance)
    np.testing.assert_allclose(read.B, params.B, atol=tolerance)
    np.testing.assert_allclose(read.u, params.u, atol=tolerance / 100.0)
    np.testing.assert_allclose(read.l, params.l, atol=tolerance)
    np.testing.assert_allclose(read.stroke, params.stroke, atol=tolerance)


def step_round_trip(test, doc, objects, name):
    """Export the robot assembly to STEP and import it into a new document (as a vendor's
    file arrives): ``(new document, {label: object})``."""
    folder = tempfile.mkdtemp(prefix="tp-robot-step-")
    path = os.path.join(folder, "robot.step")
    Import.export([objects["Robot"]], path)
    test.assertGreater(os.path.getsize(path), 1000)
    # freecadcmd 0.20's STEP importer crashes when it builds App::Link groups (a GUI
    # default); plain parts are what a multi-part vendor file gives anyway.
    params = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Import")
    before = params.GetBool("UseLinkGroup", True)
    params.SetBool("UseLinkGroup", False)
    try:
        imported = new_document(test, name)
        Import.insert(path, imported.Name)
    finally:
        params.SetBool("UseLinkGroup", before)
    imported.recompute()
    return imported, {o.Label: o for o in imported.Objects}


class TestRobotOnPrimitives(unittest.TestCase):
    def test_balls_and_rails_give_the_robot_they_were_drawn_from(self):
        doc = new_document(self, "RobotPrimitives")
        params = default_nominal()
        objects = build_primitive_robot(doc, params)
        planes = planes_on(doc, objects["EndEffector"])
        robot = make_robot.make_robot(doc, planes, ball_picks(objects))
        self.assertEqual(robot.Proxy.Type, "ThreePlanes::Robot")
        self.assertEqual(list(robot.Problems), [])
        assert_robot(self, robot_nominal(robot), params, EXACT_MM)
        self.assertAlmostEqual(robot.Condition, 1.5, delta=0.1)
        # NominalJson is the SPEC's parameters schema.
        data = json.loads(robot.NominalJson)
        self.assertEqual(data["schema"], "threeplanes/robot-parameters@1")
        self.assertEqual(len(data["links"]), 6)

    def test_a_moved_joint_moves_the_nominal_by_exactly_that_in_the_platform_frame(self):
        doc = new_document(self, "RobotEdit")
        params = default_nominal()
        objects = build_primitive_robot(doc, params)
        planes = planes_on(doc, objects["EndEffector"])
        robot = make_robot.make_robot(doc, planes, ball_picks(objects))
        before = robot_nominal(robot)
        step = np.array([0.6, -0.0, 0.8])  # 1 mm, in the Platform part's own frame = {p}
        ball = objects["PlatformBall3"]
        ball.Placement.Base = ball.Placement.Base + vector(step)
        # A carriage ball moved 1 mm along its rail (the robot's home moves with it).
        carriage = objects["CarriageBall5"]
        carriage.Placement.Base = carriage.Placement.Base + vector(params.u[4])
        doc.recompute()
        self.assertNotIn("Invalid", robot.State)
        after = robot_nominal(robot)
        np.testing.assert_allclose(after.P - before.P, [[0] * 3] * 2 + [step] + [[0] * 3] * 3,
                                   atol=EXACT_MM)
        np.testing.assert_allclose(after.B[4] - before.B[4], params.u[4], atol=EXACT_MM)
        np.testing.assert_allclose(after.stroke[4] - before.stroke[4], [-1.0, -1.0],
                                   atol=EXACT_MM)
        self.assertAlmostEqual(after.l[2], np.linalg.norm(after.P[2] - after.B[2]), delta=1e-12)
        # Moving the whole robot in the document changes nothing in {p}.
        objects["Robot"].Placement = FreeCAD.Placement(FreeCAD.Vector(-80, 55, 20),
                                                       FreeCAD.Rotation(30, 10, 5))
        doc.recompute()
        assert_robot(self, robot_nominal(robot), after, EXACT_MM)

    def test_every_kind_of_feature(self):
        """A vertex, a circular edge, a datum point, a coordinate system; a solid's linear
        edge, a datum line with two end stops as limits: the robot they stand for."""
        import PartDesign  # (registers the datum types in the console)
        doc = new_document(self, "RobotKinds")
        params = default_nominal()
        objects = build_primitive_robot(doc, params)
        platform, base = objects["Platform"], objects["Base"]
        picks = ball_picks(objects)
        along = [FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), vector(u)) for u in params.u]
        corner = doc.addObject("Part::Box", "Corner")  # a corner at P1
        corner.Placement.Base = vector(params.P[0])
        platform.addObject(corner)
        pin = doc.addObject("Part::Cylinder", "Pin")   # its base circle centred on B2
        pin.Radius, pin.Height = 2.0, 5.0
        pin.Placement.Base = vector(params.B[1])
        base.addObject(pin)
        body = doc.addObject("PartDesign::Body", "PlatformBody")
        platform.addObject(body)
        point = body.newObject("PartDesign::Point", "JointPoint")
        point.Placement.Base = vector(params.P[2])
        base_body = doc.addObject("PartDesign::Body", "BaseBody")
        base.addObject(base_body)
        frame = base_body.newObject("PartDesign::CoordinateSystem", "JointFrame")
        frame.Placement.Base = vector(params.B[3])
        lo, hi = params.stroke[4]
        bar = doc.addObject("Part::Box", "Bar")        # a square rail, an edge on track 5
        bar.Length = bar.Width = 3.0
        bar.Height = float(hi - lo)
        bar.Placement = FreeCAD.Placement(vector(params.B[4] + lo * params.u[4]), along[4])
        base.addObject(bar)
        line = base_body.newObject("PartDesign::Line", "Axis6")
        line.Placement = FreeCAD.Placement(vector(params.B[5]), along[5])
        side = np.cross(params.u[5], [1.0, 0.0, 0.0])
        stops = []
        for k, h in enumerate(params.stroke[5]):
            stop = doc.addObject("Part::Vertex", f"Stop{k}")
            stop.X, stop.Y, stop.Z = (float(v) for v in params.B[5] + h * params.u[5]
                                      + 3.0 * side / np.linalg.norm(side))
            base.addObject(stop)
            stops.append((stop, ""))
        doc.recompute()
        start = params.B[4] + lo * params.u[4]

        def on_track_5(v):
            off = np.array(tuple(v.Point)) - start
            return np.linalg.norm(off - (off @ params.u[4]) * params.u[4]) < 1e-9
        bar_edge = next(f"Edge{k + 1}" for k, e in enumerate(bar.Shape.Edges)
                        if all(on_track_5(v) for v in e.Vertexes))
        picks[0].platform = (corner, next(f"Vertex{k + 1}" for k, v in enumerate(
            corner.Shape.Vertexes) if (v.Point - corner.Placement.Base).Length < 1e-9))
        picks[1].carriage = (pin, next(f"Edge{k + 1}" for k, e in enumerate(pin.Shape.Edges)
                                       if hasattr(e.Curve, "Radius")
                                       and (e.Curve.Center - pin.Placement.Base).Length < 1e-9))
        picks[2].platform = (point, "")
        picks[3].carriage = (frame, "")
        picks[4].track = (bar, bar_edge)
        picks[5].track, picks[5].limits = (line, ""), stops
        robot = make_robot.make_robot(doc, planes_on(doc, objects["EndEffector"]), picks)
        assert_robot(self, robot_nominal(robot), params, EXACT_MM)
        # Without its limits a datum line has no stroke: the message says what to pick.
        picks[5].limits = []
        with self.assertRaises(InputError) as raised:
            make_robot.set_robot(robot, picks)
        self.assertIn("link 6: a datum line has no ends: pick two limits", str(raised.exception))

    def test_the_cli_reads_the_robots_nominal_json(self):
        """NominalJson is the SPEC's parameters file: the command line's ik takes it as it is."""
        doc = new_document(self, "RobotCli")
        objects = build_primitive_robot(doc, default_nominal())
        robot = make_robot.make_robot(doc, planes_on(doc, objects["EndEffector"]),
                                      ball_picks(objects))
        folder = tempfile.mkdtemp(prefix="tp-robot-cli-")
        params = os.path.join(folder, "nominal.json")
        with open(params, "w", encoding="utf-8") as f:
            f.write(robot.NominalJson)
        poses = os.path.join(folder, "poses.csv")
        with open(poses, "w", encoding="utf-8") as f:
            f.write("pose,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,1.5,-2,3,0.5,-0.3,1\n")
        run = subprocess.run(["/usr/bin/python3", "-m", "ThreePlanesWorkbench", "ik",
                              "--params", params, "--poses", poses, "--out", "-"],
                             cwd=ThreePlanesWorkbench.ROOT_DIR, capture_output=True, text=True,
                             timeout=120)
        self.assertEqual(run.returncode, 0, run.stderr)
        rows = [line.split(",") for line in run.stdout.strip().splitlines()]
        self.assertEqual(rows[0], ["pose", "h1", "h2", "h3", "h4", "h5", "h6"])
        expected = inverse_kinematics(default_nominal(),
                                      pose_to_matrix(np.array([1.5, -2, 3, 0.5, -0.3, 1])))
        np.testing.assert_allclose([float(v) for v in rows[2][1:]], expected, atol=1e-9)
        np.testing.assert_allclose([float(v) for v in rows[1][1:]], 0.0, atol=1e-9)

    def test_wrong_kinds_and_failed_checks_are_refused_naming_the_link(self):
        doc = new_document(self, "RobotRefusals")
        objects = build_primitive_robot(doc, default_nominal())
        planes = planes_on(doc, objects["EndEffector"])
        before = snapshot(doc)
        picks = ball_picks(objects)
        picks[1].platform = (objects["Rail2"], "Face2")  # a planar cap, not a joint
        with self.assertRaises(InputError) as raised:
            make_robot.make_robot(doc, planes, picks)
        self.assertIn("link 2:", str(raised.exception))
        self.assertIn("plane face, not a sphere", str(raised.exception))
        self.assertEqual(snapshot(doc), before)  # nothing half-made
        picks = ball_picks(objects)
        picks[3].track = (objects["Rail2"], cylinder_face(objects["Rail2"]))  # another rail
        with self.assertRaises(InputError) as raised:
            make_robot.make_robot(doc, planes, picks)
        self.assertIn("link 4: the carriage joint is", str(raised.exception))
        self.assertEqual(snapshot(doc), before)
        picks = ball_picks(objects)
        picks[5] = picks[0]
        with self.assertRaises(InputError) as raised:
            make_robot.make_robot(doc, planes, picks)
        self.assertIn("link 6: is the same link as link 1", str(raised.exception))

    def test_a_failing_edit_empties_the_nominal_rather_than_keeping_a_stale_one(self):
        doc = new_document(self, "RobotStale")
        objects = build_primitive_robot(doc, default_nominal())
        planes = planes_on(doc, objects["EndEffector"])
        robot = make_robot.make_robot(doc, planes, ball_picks(objects))
        carriage = objects["CarriageBall2"]
        carriage.Placement.Base = carriage.Placement.Base + FreeCAD.Vector(0.5, 0, 0)
        doc.recompute()
        self.assertEqual(robot.NominalJson, "")
        self.assertTrue(any(p.startswith("link 2: the carriage joint is 0.5 mm off")
                            for p in robot.Problems), robot.Problems)
        with self.assertRaises(InputError) as raised:
            robot_nominal(robot)
        self.assertIn("link 2", str(raised.exception))


class TestRobotThroughStep(unittest.TestCase):
    """The links survive what a vendor's file looks like: a STEP assembly of plain solids."""

    def test_step_import_edit_session_save_and_reopen(self):
        params = default_nominal()
        original = new_document(self, "RobotStepSource")
        source = build_primitive_robot(original, params)
        doc, objects = step_round_trip(self, original, source, "RobotStep")
        for label in ("EndEffector", "PlatformBall1", "CarriageBall6", "Rail4"):
            self.assertEqual(objects[label].TypeId, "Part::Feature")  # no parametric objects
        planes = planes_on(doc, objects["EndEffector"])
        # Lengths of links 1 and 2 from a spreadsheet (l1 exact, l2 0.5 um short).
        sheet = doc.addObject("Spreadsheet::Sheet", "Lengths")
        sheet.set("A1", repr(float(params.l[0])))
        sheet.setAlias("A1", "l1")
        sheet.set("A2", repr(float(params.l[1]) - 0.0005))
        sheet.setAlias("A2", "l2")
        doc.recompute()
        robot = make_robot.make_robot(doc, planes, ball_picks(
            objects, lengths={1: "Lengths.l1", 2: "Lengths.l2"}))
        read = robot_nominal(robot)
        expected = params.copy()
        expected.l[1] -= 0.0005
        assert_robot(self, read, expected, STEP_MM)
        print(f"\nSTEP round trip: largest deviation from the drawn robot "
              f"{np.max(np.abs(read.to_vector() - expected.to_vector())):.3g} (mm / unitless)")

        session = make_session.make_session(doc, None, robot=robot)
        self.assertIs(session.Robot, robot)
        self.assertEqual(robot.Label, "Robot definition")  # the assembly is "Robot"
        self.assertEqual(session.NominalSource, "Robot: Robot definition")
        self.assertEqual(session.NominalJson, robot.NominalJson)

        # The CAD changes: platform ball 4 moves 1 mm; the spreadsheet's l1 is edited.
        step = np.array([0.0, 0.28, -0.96])
        ball = objects["PlatformBall4"]
        ball.Placement.Base = ball.Placement.Base + vector(step)
        sheet.set("A1", repr(float(params.l[0]) + 0.0002))
        doc.recompute()
        nominal = make_session.nominal_from_robot(session)  # what the next calibration starts from
        moved = nominal.P - read.P
        np.testing.assert_allclose(moved[3], step, atol=STEP_MM)
        np.testing.assert_allclose(np.delete(moved, 3, axis=0), 0.0, atol=EXACT_MM)
        self.assertAlmostEqual(nominal.l[0], params.l[0] + 0.0002, delta=EXACT_MM)
        self.assertEqual(session.NominalJson, robot.NominalJson)

        folder = tempfile.mkdtemp(prefix="tp-robot-save-")
        path = os.path.join(folder, "robot.FCStd")
        doc.saveAs(path)
        saved_json = robot.NominalJson
        FreeCAD.closeDocument(doc.Name)
        reopened = FreeCAD.openDocument(path)
        self.addCleanup(lambda: FreeCAD.closeDocument(reopened.Name))
        (robot,) = kinds.find(reopened, "ThreePlanes::Robot")
        self.assertEqual(robot.Proxy.Type, "ThreePlanes::Robot")
        self.assertEqual(robot.Link4Platform[0].Label, "PlatformBall4")
        self.assertEqual(robot.Link2Track[0].Label, "Rail2")
        self.assertEqual(robot.ExpressionEngine and dict(robot.ExpressionEngine)["Link2Length"],
                         "Lengths.l2")
        self.assertEqual(robot.NominalJson, saved_json)
        self.assertIs(reopened.getObject("Session").Robot, robot)
        # ... and the reopened links still follow the CAD.
        ball = reopened.getObjectsByLabel("PlatformBall4")[0]
        ball.Placement.Base = ball.Placement.Base - vector(step)
        reopened.recompute()
        np.testing.assert_allclose(robot_nominal(robot).P, read.P, atol=STEP_MM)


class TestRobotFromNamingConvention(unittest.TestCase):
    def test_the_demo_model_filled_by_the_convention_reads_as_cad_nominal_does(self):
        doc = new_document(self, "RobotConvention")
        built, planes = robot_with_planes(doc)
        picks = robot_features.picks_from_naming_convention(doc, container=built["robot"])
        robot = make_robot.make_robot(doc, planes, picks)
        by_convention = cad_nominal.read_nominal_from_cad(planes, container=built["robot"])
        assert_robot(self, robot_nominal(robot), by_convention, EXACT_MM)
        self.assertEqual(robot.Link1LengthFrom, "Link solid or line")

    def test_spreadsheet_aliases_become_expressions_that_follow_the_sheet(self):
        doc = new_document(self, "RobotConventionSheet")
        params = default_nominal()
        built, planes = robot_with_planes(doc, params, dTb=dTp)
        sheet = doc.addObject("Spreadsheet::Sheet", "Dimensions")
        for i in range(6):
            sheet.set(f"B{i + 1}", repr(float(params.l[i])))
            sheet.setAlias(f"B{i + 1}", f"l{i + 1}")
        doc.recompute()
        robot = make_robot.make_robot(
            doc, planes, robot_features.picks_from_naming_convention(doc))
        self.assertEqual(dict(robot.ExpressionEngine)["Link3Length"], "Dimensions.l3")
        sheet.set("B3", repr(float(params.l[2]) + 0.0004))
        doc.recompute()
        self.assertAlmostEqual(robot_nominal(robot).l[2], params.l[2] + 0.0004, delta=EXACT_MM)
        sheet.set("B3", repr(float(params.l[2]) + 0.5))  # no longer closes home
        doc.recompute()
        self.assertEqual(robot.NominalJson, "")
        self.assertTrue(any(p.startswith("link 3: |P - B| =") for p in robot.Problems))

    def test_a_model_missing_names_is_refused_listing_them(self):
        doc = new_document(self, "RobotConventionMissing")
        built, planes = robot_with_planes(doc)
        doc.removeObject(doc.getObjectsByLabel("T4")[0].Name)
        with self.assertRaises(InputError) as raised:
            robot_features.picks_from_naming_convention(doc, container=built["robot"])
        self.assertIn("lacks T4", str(raised.exception))


class TestSessionFollowsItsRobot(unittest.TestCase):
    def test_each_calibration_starts_from_the_robots_current_nominal(self):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        twin = make_twin(seed=3)
        doc = new_document(self, "RobotCalibrate")
        built, planes = robot_with_planes(doc)
        picks = robot_features.picks_from_naming_convention(doc, built["robot"])
        for pick in picks:  # the drawn link cylinders would no longer join the moved joint
            pick.length_from = "Distance at home"
        robot = make_robot.make_robot(doc, planes, picks)
        session = make_session.make_session(doc, None, robot=robot)
        h = twin.calibration_motors(8)
        make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
        first = calibrate_session.calibrate_session(session)
        self.assertEqual(first.NominalJson, robot.NominalJson)
        p1 = doc.getObjectsByLabel("P1")[0]
        p1.X = p1.X.Value + 1.0   # the platform drawing changed: joint 1 is 1 mm further along x
        doc.recompute()
        second = calibrate_session.calibrate_session(session)
        moved = (json.loads(second.NominalJson)["links"][0]["P"][0]
                 - json.loads(first.NominalJson)["links"][0]["P"][0])
        # x of {d} is the Platform part's x (the robot part is placed at mTb): 1 mm in {p}
        # along the platform's x axis as seen from the document.
        along = invert_transform(placement_matrix(planes.NominalFrame))[:3, :3] @ \
            placement_matrix(built["platform"].getGlobalPlacement())[:3, 0]
        self.assertAlmostEqual(moved, along[0], delta=EXACT_MM)
        self.assertEqual(session.NominalJson, robot.NominalJson)


if __name__ == "__main__":
    unittest.main()
