"""examples/headless_calibration.py run by freecadcmd on files, as the README shows."""
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import FreeCAD
import numpy as np

import ThreePlanesWorkbench
from ThreePlanesWorkbench.document import kinds, make_robot, session_contents
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
from tp_docfixtures import robot_with_planes
from tp_robotfixtures import ball_picks, build_primitive_robot, planes_on

SCRIPT = os.path.join(ThreePlanesWorkbench.ROOT_DIR, "examples", "headless_calibration.py")


class TestHeadlessExample(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.mkdtemp(prefix="tp-headless-")
        cls.twin = make_twin(seed=9)
        cls.data = os.path.join(cls.folder, "campaign")
        write_simulated_campaign(cls.twin, cls.data, cls.twin.calibration_motors(12))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder)

    def _run(self, out, **variables):
        env = dict(os.environ, TP_POINTS=os.path.join(self.data, "points.csv"),
                   TP_MOTORS=os.path.join(self.data, "motors.csv"), TP_OUT=out,
                   TP_METHOD="seed")
        env.update(variables)
        return subprocess.run(["freecadcmd", SCRIPT], cwd=self.folder, env=env,
                              capture_output=True, text=True, timeout=300)

    def test_json_nominal(self):
        out = os.path.join(self.folder, "out-json")
        run = self._run(out, TP_NOMINAL=os.path.join(self.data, "nominal.json"))
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        # The errors of the calibration poses are in-sample, and say so.
        self.assertIn("Table II. RMS of the pose errors at the calibration poses", run.stdout)
        self.assertIn("not a verification", run.stdout)
        for name in ("calibration.FCStd", "report.html", "calibrated.json",
                     "fig04_position_before.png"):
            self.assertTrue(os.path.isfile(os.path.join(out, name)), name)
        doc = FreeCAD.openDocument(os.path.join(out, "calibration.FCStd"))
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        result, = kinds.find(doc, "ThreePlanes::Result")
        self.assertEqual(result.PoseErrorsKind, "calibration poses")
        with open(os.path.join(out, "calibrated.json")) as f:
            self.assertEqual(json.loads(result.ParametersJson)["links"], json.load(f)["links"])
        self.assertTrue(np.all(np.array(result.RmsAfter) < np.array(result.RmsBefore)))

    def test_full_method_predicts_the_error_at_new_poses(self):
        out = os.path.join(self.folder, "out-full")
        run = self._run(out, TP_NOMINAL=os.path.join(self.data, "nominal.json"),
                        TP_METHOD="full")
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        line, = [t for t in run.stdout.splitlines() if t.startswith("at new poses")]
        with open(os.path.join(out, "calibrated.json")) as f:
            predicted = json.load(f)["statistics"]["predicted_pose_error"]
        self.assertIn(f"{predicted['position_um']:.3g} um", line)

    def test_nominal_from_a_cad_document(self):
        doc = FreeCAD.newDocument("HeadlessRobot")
        robot_with_planes(doc, self.twin.nominal, dTb=self.twin.mTb)
        cad = os.path.join(self.folder, "robot.FCStd")
        doc.saveAs(cad)
        FreeCAD.closeDocument(doc.Name)
        out = os.path.join(self.folder, "out-cad")
        run = self._run(out, TP_CAD=cad)
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        doc = FreeCAD.openDocument(os.path.join(out, "calibration.FCStd"))
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        session, = kinds.find(doc, "ThreePlanes::Session")
        # A model drawn by the naming convention gets a Robot bound to it.
        robot, = kinds.find(doc, "ThreePlanes::Robot")
        self.assertIs(session.Robot, robot)
        self.assertEqual(robot.Link3Carriage[0].Label, "B3")
        self.assertEqual(session.NominalSource, f"Robot: {robot.Label} in robot.FCStd")
        self.assertIs(session.Planes, kinds.find(doc, "ThreePlanes::Planes")[0])
        np.testing.assert_allclose(session_contents.session_nominal(session).to_vector(),
                                   self.twin.nominal.to_vector(), atol=1e-9)
        self.assertTrue(doc.getObjectsByLabel("EndEffector"))

    def test_nominal_from_the_robot_object_of_a_cad_document(self):
        """Balls and rails without names: the Robot object the user defined is the nominal."""
        doc = FreeCAD.newDocument("HeadlessBalls")
        objects = build_primitive_robot(doc, self.twin.nominal, dTp=self.twin.mTb)
        planes = planes_on(doc, objects["EndEffector"], dTp=self.twin.mTb)
        for label in ("Balls", "Balls again"):
            make_robot.make_robot(doc, planes, ball_picks(objects), label=label)
        cad = os.path.join(self.folder, "balls.FCStd")
        doc.saveAs(cad)
        FreeCAD.closeDocument(doc.Name)
        out = os.path.join(self.folder, "out-balls")
        run = self._run(out, TP_CAD=cad)
        self.assertEqual(run.returncode, 2, run.stdout + run.stderr)
        self.assertIn("holds 2 Robot objects (Balls, Balls again): set TP_ROBOT", run.stderr)
        run = self._run(out, TP_CAD=cad, TP_ROBOT="Balls again")
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        doc = FreeCAD.openDocument(os.path.join(out, "calibration.FCStd"))
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        session, = kinds.find(doc, "ThreePlanes::Session")
        self.assertEqual(session.Robot.Label, "Balls again")
        self.assertEqual(session.NominalSource, "Robot: Balls again in balls.FCStd")
        np.testing.assert_allclose(session_contents.session_nominal(session).to_vector(),
                                   self.twin.nominal.to_vector(), atol=1e-9)
        result, = kinds.find(doc, "ThreePlanes::Result")
        self.assertEqual(result.NominalJson, session.NominalJson)

    def test_bad_input_exits_2_and_writes_nothing(self):
        out = os.path.join(self.folder, "out-bad")
        run = self._run(out, TP_NOMINAL=os.path.join(self.data, "nominal.json"),
                        TP_MOTORS=os.path.join(self.data, "missing.csv"))
        self.assertEqual(run.returncode, 2, run.stdout + run.stderr)
        errors = [ln for ln in run.stderr.splitlines() if ln.startswith("error:")]
        self.assertEqual(len(errors), 1, run.stderr)
        self.assertIn("missing.csv: cannot read", errors[0])
        self.assertFalse(os.path.exists(out))
        run = self._run(out)
        self.assertEqual(run.returncode, 2)
        self.assertIn("TP_NOMINAL", run.stderr)


if __name__ == "__main__":
    unittest.main()
