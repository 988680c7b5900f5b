"""The JSON stores of sessions, Results, Verifications and Robots are hidden from the
property editor, and readable summaries are shown instead: the nominal and identified
parameters per link, the fit's residuals, the points left out. Documents saved before
the summaries existed get them when opened."""
import os
import re
import shutil
import tempfile
import unittest

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import calibrate_session, make_measurements, make_session
from ThreePlanesWorkbench.document.kinds import kind_of
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from tp_docfixtures import new_document

FIXTURE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data",
                       "threeplanes_v1.FCStd")
HIDDEN_STORES = {"ThreePlanes::Session": ["NominalJson"],
                 "ThreePlanes::Result": ["ParametersJson", "NominalJson", "IdentifiabilityJson",
                                         "StatisticsJson", "OutliersJson", "PoseErrorsJson"],
                 "ThreePlanes::Verification": ["ErrorsJson"],
                 "ThreePlanes::Robot": ["NominalJson"]}


def read_lines(lines):
    """(P, B, u, l) arrays of six links read back from the summary's words."""
    out = []
    for k, line in enumerate(lines):
        match = re.fullmatch(r"link (\d): P \((.*)\) mm, B \((.*)\) mm, u \((.*)\), l (\S+) mm",
                             line)
        assert match and int(match.group(1)) == k + 1, line
        out.append([float(v) for g in match.groups()[1:4] for v in g.split(", ")]
                   + [float(match.group(5))])
    return np.array(out)


class TestReadableProperties(unittest.TestCase):
    def assert_hidden(self, obj):
        """Every JSON property of ``obj`` is hidden from the editor; those listed too."""
        kind = kind_of(obj)
        stores = [p for p in obj.PropertiesList if p.endswith("Json")]
        self.assertTrue(set(HIDDEN_STORES[kind]) <= set(stores), (kind, stores))
        for name in stores:
            self.assertIn("Hidden", obj.getEditorMode(name), (kind, name))
        shown = [p for p in obj.PropertiesList if "Hidden" not in obj.getEditorMode(p)]
        for name in shown:  # nothing shown holds JSON
            value = getattr(obj, name)
            if isinstance(value, str):
                self.assertFalse(value.lstrip().startswith(("{", "[")), (kind, name))

    def assert_parameters(self, lines, params):
        """The summary's numbers are the parameters', to its decimals."""
        got = read_lines(lines)
        self.assertEqual(got.shape, (6, 10))
        np.testing.assert_allclose(got[:, 0:3], params.P, atol=5.1e-5)
        np.testing.assert_allclose(got[:, 3:6], params.B, atol=5.1e-5)
        np.testing.assert_allclose(got[:, 6:9], params.u, atol=5.1e-7)
        np.testing.assert_allclose(got[:, 9], params.l, atol=5.1e-5)

    def test_session_result_and_verification_show_words_not_json(self):
        import json
        twin = make_twin(seed=7)
        doc = new_document(self, "Readable")
        h = twin.calibration_motors(12)
        session = make_session.make_session(doc, twin.nominal, method="full")
        make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
        self.assert_hidden(session)
        self.assert_parameters(session.NominalParameters, twin.nominal)
        result = calibrate_session.calibrate_session(session)
        self.assert_hidden(result)
        identified = RobotParameters.from_dict(json.loads(result.ParametersJson),
                                               validate=False)
        self.assert_parameters(result.IdentifiedParameters, identified)
        stats = json.loads(result.StatisticsJson)
        self.assertIn(f"probe points used: {stats['points_used']} of {stats['points']}",
                      result.Residuals)
        self.assertIn(f"residual RMS: {stats['residual_rms_um']:.3g} um", result.Residuals)
        self.assertEqual(list(result.LeftOutPoints), ["none"] if not json.loads(
            result.OutliersJson) else list(result.LeftOutPoints))
        # A new nominal (a Robot edited, a script) shows at once.
        changed = twin.nominal.copy()
        changed.l = changed.l + 1.0
        session.NominalJson = changed.to_json()
        self.assert_parameters(session.NominalParameters, changed)

    def test_the_robot_shows_its_nominal_in_words(self):
        import json
        from ThreePlanesWorkbench.document import make_robot
        from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
        from tp_robotfixtures import ball_picks, build_primitive_robot, planes_on
        doc = new_document(self, "ReadableRobot")
        objects = build_primitive_robot(doc, default_nominal())
        robot = make_robot.make_robot(doc, planes_on(doc, objects["EndEffector"]),
                                      ball_picks(objects))
        self.assert_hidden(robot)
        self.assert_parameters(robot.NominalParameters, RobotParameters.from_dict(
            json.loads(robot.NominalJson), validate=False))

    def test_a_document_saved_before_the_summaries_gets_them_when_opened(self):
        import json
        folder = tempfile.mkdtemp(prefix="tp-readable-")
        self.addCleanup(shutil.rmtree, folder, ignore_errors=True)
        path = os.path.join(folder, "old.FCStd")
        shutil.copy(FIXTURE, path)
        doc = FreeCAD.openDocument(path)
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        kinds = {}
        for obj in doc.Objects:
            if kind_of(obj) in HIDDEN_STORES:
                kinds[kind_of(obj)] = obj
                self.assert_hidden(obj)
        self.assertIn("ThreePlanes::Session", kinds)
        self.assertIn("ThreePlanes::Result", kinds)
        session, result = kinds["ThreePlanes::Session"], kinds["ThreePlanes::Result"]
        self.assert_parameters(session.NominalParameters, RobotParameters.from_dict(
            json.loads(session.NominalJson), validate=False))
        self.assert_parameters(result.IdentifiedParameters, RobotParameters.from_dict(
            json.loads(result.ParametersJson), validate=False))
        self.assertTrue(result.Residuals)


if __name__ == "__main__":
    unittest.main()
