"""``python3 -m ThreePlanesWorkbench demo``: the main job end to end, in a subprocess."""
import json
import os
import re
import shutil
import subprocess
import tempfile
import unittest

import FreeCAD
import numpy as np

import ThreePlanesWorkbench
from ThreePlanesWorkbench.document import kinds, session_contents
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.report.plots import FIGURES


class TestDemo(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.mkdtemp(prefix="tp-demo-")
        cls.out = os.path.join(cls.folder, "demo-output")
        cls.demo = subprocess.run(
            ["/usr/bin/python3", "-m", "ThreePlanesWorkbench", "demo", "--out", cls.out,
             "--poses", "12", "--verify", "8"],
            cwd=ThreePlanesWorkbench.ROOT_DIR, capture_output=True, text=True, timeout=300)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder)

    def test_runs_and_writes_the_document_and_the_report(self):
        self.assertEqual(self.demo.returncode, 0, self.demo.stdout + self.demo.stderr)
        self.assertNotIn("Traceback", self.demo.stderr)
        names = set(os.listdir(self.out))
        expected = {"calibration.FCStd", "report.html", "points.csv", "motors.csv",
                    "nominal.json", "calibrated.json", "truth.json"}
        self.assertLessEqual(expected | {f[0] for f in FIGURES}, names)
        self.assertIn("Table I.", self.demo.stdout)
        self.assertIn("Table II.", self.demo.stdout)

    def test_document_holds_the_calibration_the_terminal_and_report_show(self):
        doc = FreeCAD.openDocument(os.path.join(self.out, "calibration.FCStd"))
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        session, = kinds.find(doc, "ThreePlanes::Session")
        result, = kinds.find(doc, "ThreePlanes::Result")
        # The nominal came from a Robot bound to the demo's CAD model, saved with its links.
        robot, = kinds.find(doc, "ThreePlanes::Robot")
        self.assertIs(session.Robot, robot)
        self.assertEqual(session.NominalSource, f"Robot: {robot.Label}")
        self.assertEqual(session.NominalJson, robot.NominalJson)
        self.assertEqual([robot.getPropertyByName(f"Link{i}Platform")[0].Label
                          for i in range(1, 7)], [f"P{i}" for i in range(1, 7)])
        self.assertEqual(robot.Link6Track[0].Label, "T6")
        np.testing.assert_allclose(session_contents.session_nominal(session).to_vector(),
                                   default_nominal().to_vector(), atol=1e-9)
        self.assertEqual(len(kinds.children(session, "ThreePlanes::Measurement")), 13)
        self.assertEqual(result.PoseErrorsKind, "verification")
        self.assertEqual(result.Method, "full")
        ident = json.loads(result.IdentifiabilityJson)
        self.assertEqual((result.Rank, result.Unknowns), (ident["rank"], ident["unknowns"]))
        self.assertAlmostEqual(result.Condition, ident["condition"], places=9)
        self.assertGreater(result.Rank, 0)
        before, after = np.array(result.RmsBefore), np.array(result.RmsAfter)
        # With 12 poses the identified model still cuts every RMS error at least threefold
        # (the paper's Table II: 4-19 times); a calibration that did nothing would not.
        self.assertTrue(np.all(after < before / 3), (before, after))
        # Table II on the terminal and in the report: the Result's numbers.
        page = open(os.path.join(self.out, "report.html"), encoding="utf-8").read()
        for name, b, a in zip(("x", "y", "z", "phi", "theta", "psi"), before, after):
            row = re.search(rf"^{name}\s+\S+\s+(\S+)\s+(\S+)$", self.demo.stdout, re.M)
            self.assertEqual((row.group(1), row.group(2)), (f"{b:.4f}", f"{a:.4f}"))
            self.assertIn(f"<td>{b:.4f}</td><td>{a:.4f}</td>", page)
        self.assertEqual(len(kinds.find(doc, "ThreePlanes::Planes")), 1)
        self.assertTrue(doc.getObjectsByLabel("EndEffector"))

    def test_terminal_shows_the_true_error_the_cmm_cannot_see(self):
        rows = {}
        for name in ("before", "after"):
            m = re.search(rf"^  {name}\s+x (\S+), y (\S+), z (\S+) um; "
                          rf"phi (\S+), theta (\S+), psi (\S+) '$", self.demo.stdout, re.M)
            self.assertIsNotNone(m, self.demo.stdout)
            rows[name] = np.array([float(v) for v in m.groups()])
        # The twin's truth after a full calibration with 1 um noise on only 12 poses (this
        # test's campaign): a few um and under an arc-minute (with 20 poses,
        # benchmarks/bench_calibration.py measures about 1.1 um, 0.13'); before it the
        # nominal misses by tens to hundreds of um and several arc-minutes.
        self.assertTrue(np.all(rows["after"][:3] < 6.0), rows)
        self.assertTrue(np.all(rows["after"][3:] < 0.6), rows)
        self.assertTrue(np.all(rows["after"] < rows["before"] / 5), rows)


if __name__ == "__main__":
    unittest.main()
