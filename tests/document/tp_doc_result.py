"""The Result object: identified parameters, Table I / II spreadsheets, pose errors, aborts."""
import json
import unittest

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import (calibrate_session, make_measurements, make_result,
                                           make_session, session_contents)
from ThreePlanesWorkbench.engine.robot.params import SCHEMA, RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.errors import InputError
from tp_docfixtures import new_document, snapshot


def _calibrated(doc, poses=20):
    twin = make_twin(seed=7)
    h = twin.calibration_motors(poses)
    session = make_session.make_session(doc, twin.nominal, method="seed")
    make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
    return twin, doc, session


class TestResult(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.twin, cls.doc, cls.session = _calibrated(FreeCAD.newDocument("ResultSeed"))
        cls.result = calibrate_session.calibrate_session(cls.session)

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)

    def test_parameters_json_is_the_spec_schema_and_nearer_the_truth(self):
        data = json.loads(self.result.ParametersJson)
        self.assertEqual(data["schema"], SCHEMA)
        self.assertEqual(data["method"], "seed")
        identified = RobotParameters.from_dict(data, validate=False)  # seed: no home closure
        truth, nominal = self.twin.truth.to_vector(), self.twin.nominal.to_vector()
        before = np.sqrt(np.mean((nominal - truth) ** 2))
        after = np.sqrt(np.mean((identified.to_vector() - truth) ** 2))
        self.assertLess(after, 0.5 * before)
        self.assertEqual(self.result.Proxy.Type, "ThreePlanes::Result")
        self.assertIn(self.result, self.session.Group)
        self.assertEqual(len(self.result.StandardDeviations), 60)
        self.assertEqual(self.result.ParameterLabels[39], "link 4 l")
        self.assertEqual(list(self.result.PosesUsed), list(range(21)))
        # The seed method fits links one by one: no global rank or condition to show.
        self.assertEqual((self.result.Rank, self.result.Unknowns, self.result.Condition),
                         (-1, -1, -1.0))
        self.assertEqual(RobotParameters.from_dict(json.loads(self.result.NominalJson))
                         .to_vector().tolist(), nominal.tolist())

    def test_result_parameters_and_nominal_read_its_json_and_name_it_in_errors(self):
        for read, prop in ((session_contents.result_parameters, "ParametersJson"),
                           (session_contents.result_nominal, "NominalJson")):
            self.assertEqual(read(self.result).to_dict(),
                             RobotParameters.from_dict(json.loads(getattr(self.result, prop)),
                                                       validate=False).to_dict())
        doc = FreeCAD.newDocument("ResultBadJson")
        try:
            result = calibrate_session.calibrate_session(_calibrated(doc, poses=12)[2])
            for read, prop in ((session_contents.result_parameters, "ParametersJson"),
                               (session_contents.result_nominal, "NominalJson")):
                data = json.loads(getattr(result, prop))
                data["links"] = data["links"][:5]
                setattr(result, prop, json.dumps(data))
                with self.assertRaises(InputError) as caught:
                    read(result)
                self.assertIn(f"{result.Label}.{prop}", str(caught.exception))
                self.assertIn("expected 6 links, found 5", str(caught.exception))
            with self.assertRaises(InputError):
                session_contents.result_parameters(result.getParentGroup())
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_table_one_sheet_holds_nominal_and_identified(self):
        sheet = self.result.TableI
        self.assertEqual(sheet.TypeId, "Spreadsheet::Sheet")
        self.assertIn(sheet, self.result.Group)
        identified = RobotParameters.from_dict(json.loads(self.result.ParametersJson),
                                             validate=False)
        values = identified.to_vector()
        nominal = self.twin.nominal.to_vector()
        self.assertEqual(sheet.get("B1"), "parameter")
        for k in range(60):
            row = k + 2
            self.assertEqual(sheet.get(f"C{row}"), nominal[k])
            self.assertEqual(sheet.get(f"D{row}"), values[k])
            self.assertAlmostEqual(sheet.get(f"E{row}"), values[k] - nominal[k], places=12)
        self.assertEqual(sheet.get("B36"), "B4y")

    def test_table_two_sheet_and_rms_come_from_the_pose_errors(self):
        errors = json.loads(self.result.PoseErrorsJson)
        self.assertEqual(errors["kind"], "calibration poses")
        self.assertEqual(self.result.PoseErrorsKind, "calibration poses")
        before, after = np.array(errors["before"]), np.array(errors["after"])
        self.assertEqual(before.shape, (21, 6))
        rms_before = np.sqrt((before ** 2).mean(axis=0))
        rms_after = np.sqrt((after ** 2).mean(axis=0))
        np.testing.assert_allclose(self.result.RmsBefore, rms_before, rtol=1e-12)
        np.testing.assert_allclose(self.result.RmsAfter, rms_after, rtol=1e-12)
        self.assertTrue(np.all(rms_after < rms_before / 5))
        sheet = self.result.TableII
        self.assertEqual(sheet.get("A2"), "x")
        self.assertEqual(sheet.get("B5"), "arcmin")
        for k in range(6):
            self.assertEqual(sheet.get(f"C{k + 2}"), self.result.RmsBefore[k])
            self.assertEqual(sheet.get(f"D{k + 2}"), self.result.RmsAfter[k])


#: Advance (px) of a digit in the spreadsheet view's default font (Sans Serif 9 pt, measured
#: under Xvfb with QFontMetrics: the widest characters the tables show; letters average 5.8).
DIGIT_PX = 7
#: The cell's margins and grid line (px).
MARGIN_PX = 6


def shown_cells(sheet, rows, columns):
    """``{(row, column): text}`` of what FreeCAD's spreadsheet view shows: text as is,
    numbers with the Units preference's decimals, in their display unit when one is set."""
    places = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Units").GetInt("Decimals", 2)
    scale = {"um": 1000.0, "mm": 1.0}
    out = {}
    for r in range(1, rows + 1):
        for c in range(columns):
            address = f"{chr(ord('A') + c)}{r}"
            if not sheet.getContents(address):
                continue
            value = sheet.get(address)
            if isinstance(value, str):
                out[r, c] = value
            else:
                unit = sheet.getDisplayUnit(address)
                out[r, c] = (f"{value * scale[unit]:.{places}f} {unit}" if unit
                             else f"{value:.{places}f}")
    return out


class TestTableSheetsShowTheirTexts(unittest.TestCase):
    """Each column of Table I and Table II is as wide as the widest text it shows (the
    100 px default cut "post-calibration" and "identified - nominal"), and Table I shows
    the deviations and std of lengths in micrometres (in mm they read 0.00)."""

    @classmethod
    def setUpClass(cls):
        cls.twin, cls.doc, cls.session = _calibrated(FreeCAD.newDocument("ResultSheets"),
                                                     poses=12)
        cls.result = calibrate_session.calibrate_session(cls.session)

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)

    def assert_columns_fit(self, sheet, rows, columns, note_row=None):
        shown = shown_cells(sheet, rows, columns)
        widths = [sheet.getColumnWidth(chr(ord("A") + c)) for c in range(columns)]
        for (r, c), text in shown.items():
            need = DIGIT_PX * len(text) + MARGIN_PX
            if r == note_row:  # merged across the table
                self.assertGreaterEqual(sum(widths), need, text)
            else:
                self.assertGreaterEqual(widths[c], need, (sheet.Label, r, c, text))
        return shown, widths

    def test_table_one_columns_fit_and_small_lengths_read_in_micrometres(self):
        sheet = self.result.TableI
        shown, widths = self.assert_columns_fit(sheet, 61, 6)
        self.assertEqual(shown[1, 4], "identified - nominal")
        self.assertGreater(widths[4], 100)  # the default cut it
        nominal, std = self.twin.nominal.to_vector(), self.result.StandardDeviations
        identified = RobotParameters.from_dict(json.loads(self.result.ParametersJson),
                                               validate=False).to_vector()
        names = [label.split()[-1] for label in self.result.ParameterLabels]
        for k in range(60):
            row = k + 2
            # the cells keep mm; a length's deviation and std are shown in um
            self.assertAlmostEqual(sheet.get(f"E{row}"), identified[k] - nominal[k],
                                   places=12)
            unit = None if names[k].startswith("u") else "um"
            self.assertEqual(sheet.getDisplayUnit(f"E{row}"), unit, names[k])
            if np.isfinite(std[k]):
                self.assertEqual(sheet.get(f"F{row}"), std[k])
                self.assertEqual(sheet.getDisplayUnit(f"F{row}"), unit, names[k])
        # a std of a few um is readable: not "0.00"
        length_rows = [k for k in range(60) if not names[k].startswith("u")
                       and np.isfinite(std[k])]
        self.assertTrue(any(shown[k + 2, 5] != "0.00 um" for k in length_rows))

    def test_table_two_columns_fit_with_its_note_merged(self):
        sheet = self.result.TableII
        shown, widths = self.assert_columns_fit(sheet, 9, 4, note_row=9)
        self.assertEqual(shown[1, 3], "post-calibration")
        self.assertEqual(shown[9, 0], "RMS over the calibration poses")
        # the note does not widen the first column: it is merged across the table
        self.assertLess(widths[0], DIGIT_PX * len(shown[9, 0]))


class TestResultTransactions(unittest.TestCase):
    def setUp(self):
        from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
        self.twin, self.doc, self.session = _calibrated(new_document(self, "ResultTx"),
                                                        poses=12)
        self.calibration = calibrate(self.twin.nominal,
                                     session_contents.session_measurements(self.session),
                                     session_contents.session_motors(self.session), method="seed")
        self.before = (snapshot(self.doc), self.doc.UndoCount, list(self.session.Group))

    def _unchanged(self):
        self.assertEqual(snapshot(self.doc), self.before[0])
        self.assertEqual(self.doc.UndoCount, self.before[1])
        self.assertEqual(list(self.session.Group), self.before[2])
        self.assertFalse(self.doc.HasPendingTransaction)

    def test_bad_pose_errors_are_refused(self):
        with self.assertRaises(InputError):
            make_result.make_result(self.session, self.calibration, pose_errors={
                "kind": "verification", "before": np.zeros((5, 6)), "after": np.zeros((4, 6))})
        self._unchanged()

    def test_failure_half_way_aborts_the_whole_result(self):
        # A kind that is no string fails when the property is set, after the Result
        # object exists and before its sheets do: the abort must remove everything.
        with self.assertRaises(TypeError):
            make_result.make_result(self.session, self.calibration, pose_errors={
                "kind": 5, "before": np.ones((3, 6)), "after": np.ones((3, 6))})
        self._unchanged()

    def test_undo_removes_result_and_sheets(self):
        make_result.make_result(self.session, self.calibration)
        self.assertEqual(len(self.doc.Objects), len(self.before[0]) + 3)
        self.doc.undo()
        self._unchanged_after_undo()

    def _unchanged_after_undo(self):
        self.assertEqual(snapshot(self.doc), self.before[0])
        self.assertEqual(list(self.session.Group), self.before[2])

    def test_warnings_are_kept_with_the_result_and_saved(self):
        import os
        import shutil
        import tempfile
        said = ["full method: motor 3 moved 0.907 % +- 0.123 % less than its displacements say",
                "full method: only 51 of 57 combinations of the unknowns are determined"]
        result = make_result.make_result(self.session, self.calibration, warnings=said)
        self.assertEqual(list(result.Warnings), said)
        folder = tempfile.mkdtemp(prefix="tp-result-warnings-")
        self.addCleanup(shutil.rmtree, folder, ignore_errors=True)
        path = os.path.join(folder, "kept.FCStd")
        self.doc.saveAs(path)
        name, label = self.doc.Name, result.Name
        FreeCAD.closeDocument(name)
        reopened = FreeCAD.openDocument(path)
        try:
            self.assertEqual(list(reopened.getObject(label).Warnings), said)
        finally:
            FreeCAD.closeDocument(reopened.Name)

    def test_calibrating_an_empty_session_is_refused(self):
        empty = make_session.make_session(self.doc, self.twin.nominal, label="Empty")
        with self.assertRaises(InputError) as ctx:
            calibrate_session.calibrate_session(empty)
        self.assertIn("Empty holds no measurements", str(ctx.exception))


if __name__ == "__main__":
    unittest.main()


class TestCalibrateSessionDiagnostics(unittest.TestCase):
    """``calibrate_session`` returns its diagnostics with the Result, not as warnings."""

    def test_an_under_determined_calibration_keeps_its_diagnostics_in_the_result(self):
        import warnings
        from ThreePlanesWorkbench.core.diagnostics import Diagnostics, ThreePlanesWarning
        doc = FreeCAD.newDocument("ResultDiagnostics")
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        _, _, session = _calibrated(doc, poses=4)  # home + 4: too few for the 57 unknowns
        session.Method = "full"
        found = Diagnostics()
        with warnings.catch_warnings(record=True) as issued:
            warnings.simplefilter("always")
            result = calibrate_session.calibrate_session(session, diagnostics=found)
        self.assertEqual([w for w in issued if issubclass(w.category, ThreePlanesWarning)], [])
        self.assertTrue(any("combinations of the unknowns" in t for t in found.messages()),
                        found.messages())
        self.assertEqual(list(result.Warnings), found.messages())


class TestCalibrateSessionModels(unittest.TestCase):
    """``calibrate_session`` with the drive term: the Result's parameters carry it."""

    def test_the_drive_terms_go_into_the_results_parameters(self):
        from ThreePlanesWorkbench.engine.simulate.twin_effects import (make_effects_twin,
                                                                       random_drives)
        doc = FreeCAD.newDocument("ResultDriveModel")
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        twin = make_effects_twin(3, drives=random_drives(np.random.default_rng(103)))
        h = twin.calibration_motors(30)
        session = make_session.make_session(doc, twin.nominal)
        make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
        drive = calibrate_session.calibrate_session(session, model="drive", screw_pitch_mm=5.0,
                                                    label="Drive")
        geometric = calibrate_session.calibrate_session(session, label="Geometric")
        with_drive = json.loads(drive.ParametersJson)
        self.assertEqual(len(with_drive["drive_model"]["motors"]), 6)
        self.assertNotIn("drive_model", json.loads(geometric.ParametersJson))
        # what Export and Drive the robot read: the same parameters, drive term included
        read = RobotParameters.from_dict(with_drive, validate=False)
        self.assertEqual(read.extra["drive_model"], with_drive["drive_model"])
