"""A document saved by an earlier version opens with its objects, proxies and values.

tests/document/data/threeplanes_v1.FCStd was written by
scripts/make_document_fixture.py (FreeCAD's GUI, before the package moved into
its core and usecases layers): it names each proxy by the module and class it had
then. Its companion threeplanes_v1.json holds the values saved; they must read
back as saved and come out the same when the document is recomputed by today's code.
"""
import json
import unittest

import numpy as np

from ThreePlanesWorkbench.document import session_contents
from ThreePlanesWorkbench.document.kinds import children, kind_of
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from tp_savedfixtures import SavedFixtureCase


class TestSavedFixture(SavedFixtureCase):
    fixture = "threeplanes_v1"

    def test_every_kind_is_there_with_its_proxy(self):
        kinds = sorted({entry["kind"] for entry in self.saved.values()})
        self.assertEqual(kinds, ["ThreePlanes::Measurement", "ThreePlanes::Planes",
                                 "ThreePlanes::Result", "ThreePlanes::Robot",
                                 "ThreePlanes::Session"])
        for name, entry in self.saved.items():
            obj = self.doc.getObject(name)
            self.assertIsNotNone(obj, name)
            self.assertEqual(kind_of(obj), entry["kind"])
            # The proxy was restored from the class the file names.
            self.assertEqual(type(obj.Proxy).__name__, entry["proxy"][1])
        session = self.doc.getObject("Session")
        self.assertEqual(session.Planes, self.doc.getObject("Planes"))
        self.assertEqual(len(children(session, "ThreePlanes::Measurement")), 13)
        robot = self.doc.getObject("Robot001")  # "Robot" is the model's App::Part
        self.assertEqual(robot.Planes, self.doc.getObject("Planes"))
        self.assertEqual(RobotParameters.from_dict(json.loads(robot.NominalJson)).to_vector()
                         .shape, (60,))
        result = self.doc.getObject("Result")
        self.assertEqual(result.TableI.TypeId, "Spreadsheet::Sheet")
        self.assertEqual(result.TableII.TypeId, "Spreadsheet::Sheet")

    def test_values_read_back_as_saved(self):
        for name in self.saved:
            self.assert_values(name, "read")

    def test_recompute_gives_the_saved_values(self):
        for name in self.saved:
            self.doc.getObject(name).touch()
        self.doc.recompute()
        for name in self.saved:
            obj = self.doc.getObject(name)
            self.assertNotIn("Invalid", obj.State, name)
            self.assert_values(name, "recomputed")

    def test_result_reads_as_parameters_nearer_the_twin(self):
        twin = make_twin(seed=7)
        result = self.doc.getObject("Result")
        identified = RobotParameters.from_dict(json.loads(result.ParametersJson),
                                               validate=False)
        truth = twin.truth.to_vector()
        before = np.sqrt(np.mean((twin.nominal.to_vector() - truth) ** 2))
        after = np.sqrt(np.mean((identified.to_vector() - truth) ** 2))
        self.assertLess(after, before)
        self.assertEqual(list(result.PosesUsed), list(range(13)))

    def test_the_results_view_of_an_old_result_comes_from_the_file(self):
        # The results view's content, rebuilt from the saved Result and its session's
        # measurements alone (no calibration in memory): Table I against the saved
        # parameters, and the poses that would help from the saved motor displacements.
        from ThreePlanesWorkbench.document.results_view_data import (result_content,
                                                                     result_displacements)
        result = self.doc.getObject("Result")
        content = result_content(result)
        identified = RobotParameters.from_dict(json.loads(result.ParametersJson),
                                               validate=False).to_vector()
        nominal = RobotParameters.from_dict(json.loads(result.NominalJson),
                                            validate=False).to_vector()
        rows = content.table_one[1:]
        self.assertEqual(len(rows), 60)
        for k, row in enumerate(rows):
            fine = 1e-6 if row[2] == "1" else 1e-5
            self.assertAlmostEqual(float(row[5]), identified[k] - nominal[k], delta=0.6 * fine)
        h, why_not = result_displacements(result)
        self.assertIsNone(why_not)
        session = self.doc.getObject("Session")
        motors = session_contents.session_motors(session)
        np.testing.assert_array_equal(h, [motors[p] for p in result.PosesUsed])
        self.assertIsNotNone(content.advice)
        text = content.identifiability_text()
        self.assertIn(f"at each of these {len(result.PosesUsed)} poses", text)  # seed method
        self.assertIn("Worked out for the full method", text)
        self.assertIn("Poses that would help most", text)
        self.assertEqual(len(content.figures), 7 + bool(
            json.loads(result.StatisticsJson).get("adequacy", {}).get("pattern")))


if __name__ == "__main__":
    unittest.main()
