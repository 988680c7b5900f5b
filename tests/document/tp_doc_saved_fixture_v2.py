"""A document saved by today's version opens with every kind of object, proxy and value.

tests/document/data/threeplanes_v2.FCStd was written by
scripts/make_document_fixture.py in FreeCAD's GUI after the package moved into its
core and usecases layers: Planes, a Robot (drawn by its RobotViewProvider), a
Session of 9 poses and home, its seed-method Result with Tables I and II, and a
Verification of that Result (3 desired poses) with its Table II. Its companion
threeplanes_v2.json holds, per object, the proxy's module and class as saved and
the values saved; they must read back as saved and come out the same when the
document is recomputed. The older threeplanes_v1.FCStd (tp_doc_saved_fixture.py)
pins the module paths of before the moves; this one pins today's, the
VerificationProxy's among them.
"""
import json
import unittest

import numpy as np

from ThreePlanesWorkbench.document.kinds import children, kind_of
from ThreePlanesWorkbench.document.summaries import (outlier_lines, parameter_lines,
                                                     statistics_lines)
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from tp_savedfixtures import SavedFixtureCase, as_floats

KINDS = ["ThreePlanes::Measurement", "ThreePlanes::Planes", "ThreePlanes::Result",
         "ThreePlanes::Robot", "ThreePlanes::Session", "ThreePlanes::Verification"]
MEASURED_POSES = 10  # 9 and home
VERIFIED_POSES = [1, 2, 3]


class TestSavedFixtureOfToday(SavedFixtureCase):
    fixture = "threeplanes_v2"

    def test_every_kind_is_there_with_the_proxy_the_file_names(self):
        self.assertEqual(sorted({entry["kind"] for entry in self.saved.values()}), KINDS)
        for name, entry in self.saved.items():
            obj = self.doc.getObject(name)
            with self.subTest(object=name):
                self.assertIsNotNone(obj)
                self.assertEqual(kind_of(obj), entry["kind"])
                proxy = type(obj.Proxy)
                self.assertEqual([proxy.__module__, proxy.__name__], entry["proxy"])
        self.assertEqual(self.saved["Verification"]["proxy"],
                         ["ThreePlanesWorkbench.document.objects", "VerificationProxy"])
        self.assertEqual(self.saved["Robot001"]["view_provider"],
                         ["ThreePlanesWorkbench.gui.view_providers", "RobotViewProvider"])
        planes = self.doc.getObject("Planes")
        session = self.doc.getObject("Session")
        self.assertEqual(session.Planes, planes)
        self.assertEqual(len(children(session, "ThreePlanes::Measurement")), MEASURED_POSES)
        robot = self.doc.getObject("Robot001")  # "Robot" is the model's App::Part
        self.assertEqual(robot.Planes, planes)
        self.assertEqual(RobotParameters.from_dict(json.loads(robot.NominalJson)).to_vector()
                         .shape, (60,))
        result = self.doc.getObject("Result")
        self.assertEqual(result.TableI.TypeId, "Spreadsheet::Sheet")
        self.assertEqual(result.TableII.TypeId, "Spreadsheet::Sheet")
        verification = self.doc.getObject("Verification")
        self.assertEqual(verification.Result, result)
        self.assertIn(verification, session.Group)
        self.assertEqual(verification.TableII.TypeId, "Spreadsheet::Sheet")
        self.assertIn(verification.TableII, verification.Group)
        self.assertNotEqual(verification.TableII, result.TableII)

    def test_values_read_back_as_saved(self):
        for name in self.saved:
            self.assert_values(name, "read")

    def test_recompute_leaves_nothing_invalid_and_gives_the_saved_values(self):
        for obj in self.doc.Objects:
            obj.touch()
        self.doc.recompute()
        for obj in self.doc.Objects:
            self.assertNotIn("Invalid", obj.State, obj.Name)
        for name in self.saved:
            self.assert_values(name, "recomputed")

    def test_result_summaries_read_as_saved_and_say_what_its_stores_hold(self):
        result = self.doc.getObject("Result")
        saved = self.saved["Result"]["values"]
        for store, summary, lines in (("ParametersJson", "IdentifiedParameters", parameter_lines),
                                      ("StatisticsJson", "Residuals", statistics_lines),
                                      ("OutliersJson", "LeftOutPoints", outlier_lines)):
            with self.subTest(summary=summary):
                self.assertEqual(list(getattr(result, summary)), saved[summary])
                self.assertEqual(list(getattr(result, summary)), lines(getattr(result, store)))
        self.assertIn(f"poses fitted: {MEASURED_POSES} (1 at home)", result.Residuals)
        self.assertEqual(len(result.IdentifiedParameters), 6)  # one line per link
        self.assertEqual(list(result.PosesUsed), list(range(MEASURED_POSES)))

    def test_verification_reads_as_saved_and_its_rms_are_its_errors(self):
        verification = self.doc.getObject("Verification")
        saved = self.saved["Verification"]["values"]
        self.assertEqual(verification.Label, "Verification of Result")
        self.assertEqual(verification.DesiredPoses, "desired.csv")
        self.assertEqual(list(verification.BeforePoints), ["run-nominal/points.csv"])
        self.assertEqual(list(verification.AfterPoints), ["run-result/points.csv"])
        self.assertEqual(list(verification.Poses), VERIFIED_POSES)
        np.testing.assert_allclose(verification.RmsBefore, as_floats(saved["RmsBefore"]),
                                   rtol=1e-12)
        np.testing.assert_allclose(verification.RmsAfter, as_floats(saved["RmsAfter"]),
                                   rtol=1e-12)
        # Its RMS rows are the RMS over the poses of the per-pose errors it keeps.
        errors = json.loads(verification.ErrorsJson)
        self.assertEqual(errors["pose_numbers"], VERIFIED_POSES)
        self.assertEqual(errors["columns"], ["x", "y", "z", "phi", "theta", "psi"])
        for run, rms in (("before", verification.RmsBefore), ("after", verification.RmsAfter)):
            per_pose = np.array(errors[run])
            self.assertEqual(per_pose.shape, (len(VERIFIED_POSES), 6))
            np.testing.assert_allclose(np.sqrt(np.mean(per_pose ** 2, axis=0)), rms,
                                       rtol=1e-9)
        # Driven with the Result, the twin comes nearer the desired poses in every variable.
        self.assertTrue(all(a < b for a, b in zip(verification.RmsAfter,
                                                  verification.RmsBefore)))


if __name__ == "__main__":
    unittest.main()
