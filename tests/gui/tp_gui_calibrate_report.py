"""Calibrate panel at the task dock's default width: its own diagnostics only, the in-sample
label of Table II, the identifiability report in words, and nothing cut at that width.

Campaigns come from the digital twin: 5 poses (home included) leave the full method
under-determined (rank 39 of 57 for this twin and seed), 12 poses determine it.
"""
import os
import unittest
import warnings
from contextlib import contextmanager

import FreeCADGui as Gui

from tpgui_helpers import (NarrowPanelCase, cut_widgets, events, fits_columns, save_task_dock,
                           wait_until)

UNRELATED = "FemMigrateApp.find_spec() not found; falling back to find_module()"
#: Warnings of other code that Python's and FreeCAD's default filters let through to
#: ``warnings.showwarning`` (an ImportWarning or DeprecationWarning never gets there, so
#: it would not show whether the recorder passes other warnings on).
UNRELATED_WARNINGS = ((UNRELATED, UserWarning),
                      ("invalid value encountered in divide", RuntimeWarning))


@contextmanager
def shown_warnings():
    """Collect ``(text, category)`` of every warning that reaches ``warnings.showwarning``
    (FreeCAD's report view otherwise), from any thread."""
    shown = []
    previous = warnings.showwarning
    warnings.showwarning = \
        lambda message, category, *args, **kw: shown.append((str(message), category))
    try:
        yield shown
    finally:
        warnings.showwarning = previous


class TestCalibrateReport(NarrowPanelCase, unittest.TestCase):
    maxDiff = None  # the lists of cut widgets are read in full
    folder_prefix = "tp-gui-cal-"
    document_name = "TpCalReport"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.campaigns = {poses: cls.write_campaign(os.path.join(cls.folder, f"c{poses}"), poses)
                         for poses in (5, 12)}

    def import_campaign(self, poses):
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel
        panel = ImportPointsPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.set_points([os.path.join(self.campaigns[poses], "points.csv")])
        panel.set_motors(os.path.join(self.campaigns[poses], "motors.csv"))
        accepted = panel.accept()  # refused, the panel stays open and its status says why
        self.assertTrue(accepted, "" if accepted else panel.status_text())
        events()

    def calibrate(self, method, job_class=None):
        from ThreePlanesWorkbench.gui import panel_calibrate
        panel = panel_calibrate.CalibratePanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.method_combo.setCurrentIndex(panel.method_combo.findData(method))
        original = panel_calibrate.CalibrationJob
        if job_class is not None:
            panel_calibrate.CalibrationJob = job_class
        try:
            panel.run_button.click()
        finally:
            panel_calibrate.CalibrationJob = original
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        self.assertIsNotNone(panel.outcome, panel.status_label.text())
        return panel

    def assert_fits(self, panel, shot):
        for index in range(panel.view_combo.count()):
            panel.view_combo.setCurrentIndex(index)
            self.assertIs(panel.tabs.currentIndex(), index)
            self.assertEqual(cut_widgets(panel.form), [], panel.view_combo.currentText())
            save_task_dock(f"{shot}-{index + 1}.png")

    def test_only_the_calibrations_own_warnings_reach_the_panel(self):
        self.import_campaign(5)
        from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
        from ThreePlanesWorkbench.gui import panel_calibrate

        class NoisyJob(panel_calibrate.CalibrationJob):
            """Other code warns on the worker thread while the engine runs (as FreeCAD's
            import hooks or numpy do there)."""

            def _progress(self, fraction, message):
                for text, category in UNRELATED_WARNINGS:
                    warnings.warn(text, category)
                super()._progress(fraction, message)

        filters = list(warnings.filters)
        with shown_warnings() as shown:
            hook = warnings.showwarning
            panel = self.calibrate("full", NoisyJob)
            # The worker left the process's warning machinery as it found it.
            self.assertIs(warnings.showwarning, hook)
        texts = panel.outcome["warnings"]
        # The engine's own: 5 poses do not determine the 57 unknowns.
        self.assertTrue(any("only 39 of 57 combinations" in t for t in texts), texts)
        # The others went on to where warnings went before, not to the panel (each is
        # shown at least once: the default filters show a warning once per place).
        for text, category in UNRELATED_WARNINGS:
            self.assertIn((text, category), shown)
            self.assertFalse(any(text in t for t in texts), texts)
            self.assertNotIn(text, panel.warnings_label.text() + panel.status_label.text())
        # ... and the calibration's own came back with its result, not as warnings too.
        self.assertFalse(set(texts) & {text for text, _ in shown}, shown)
        self.assertNotIn(ThreePlanesWarning, {category for _, category in shown}, shown)
        self.assertIn("only 39 of 57", panel.warnings_label.text())
        self.assertTrue(panel.warnings_label.isVisible())
        self.assertEqual(list(warnings.filters), filters)
        # The same data again: the same warning again (not once per process).
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        self.assertEqual(panel.outcome["warnings"], texts)

        # Item 5: Table II of the calibration poses says it is an in-sample fit.
        panel.view_combo.setCurrentIndex(1)
        self.assertIn("in-sample", panel.errors_note.text())
        self.assertIn("not a verification", panel.errors_note.text())
        self.assertEqual(panel.table_two.horizontalHeaderItem(2).text(), "post (fit)")
        # ... and what new poses would show cannot be predicted from 5 poses.
        self.assertIn("At new poses: not predictable: only 39 of 57", panel.predicted_label.text())
        self.assertTrue(fits_columns(panel.table_two))
        panel.view_combo.setCurrentIndex(0)  # Table I fits too, of one link and of all
        self.assertTrue(fits_columns(panel.table_one))
        panel.link_combo.setCurrentIndex(panel.link_combo.findText("all"))
        self.assertEqual(panel.table_one.rowCount(), 60)
        self.assertTrue(fits_columns(panel.table_one))
        self.assertEqual(panel.table_one.item(59, 1).text(), "l6")
        # Item 20: the identifiability report, in words, from the result's own figures.
        report = panel.outcome["result"].identifiability
        panel.view_combo.setCurrentIndex(3)
        text = panel.identifiability_label.text()
        self.assertIn("Only 39 of the 57 combinations", text)
        self.assertIn("Not separated by the data:", text)
        self.assertEqual(len(report["unresolved"]), 57 - 39)
        for item in report["unresolved"]:
            self.assertIn(item["phrase"], text)
        self.assertIn("Condition number infinite", text)
        self.assert_fits(panel, "calibrate-264-rank-deficient")

        # Which poses would help: at least 3 more (57 - 39 = 18, 6 equations a pose).
        self.assertIn("At least 3 more poses are needed", text)
        # OK asks first: not kept unless the user says so, and the status says why.
        from tpgui_helpers import answer
        asked = answer("Do not keep")
        self.assertFalse(panel.accept())
        self.assertIn("do not determine every parameter", asked[0] if asked else "no question")
        self.assertIn("At least 3 more poses", panel.status_label.text())
        self.assertFalse([o for o in self.doc.Objects if o.Name.startswith("Result")])
        # Kept when confirmed, and shown again from the document: the same report and label.
        asked = answer("Keep it")
        self.assertTrue(panel.accept())
        self.assertTrue(asked)
        events()
        result = panel.created
        from ThreePlanesWorkbench.gui.panel_calibrate import ResultPanel
        again = ResultPanel(result)
        Gui.Control.showDialog(again)
        events()
        self.assertEqual(again.identifiability_label.text(), text)
        # The calibration's warnings are kept with the Result and shown again.
        warned = panel.outcome["warnings"]
        self.assertTrue(any("combinations of the unknowns are determined" in w for w in warned))
        self.assertEqual(list(result.Warnings), warned)
        self.assertTrue(again.warnings_label.isVisible())
        self.assertEqual(again.warnings_label.text(), "\n".join(f"• {w}" for w in warned))
        self.assertIn("in-sample", again.errors_note.text())
        self.assertIn("in-sample", again.status_label.text())
        self.assertEqual(cut_widgets(again.form), [])
        again.view_combo.setCurrentIndex(3)
        save_task_dock("result-264-identifiability.png")

    def test_seed_method_report_per_link_and_a_determined_full_fit(self):
        self.import_campaign(12)
        panel = self.calibrate("seed")
        self.assertEqual(panel.outcome["warnings"], [])
        text = panel.identifiability_label.text()
        per_link = panel.outcome["result"].identifiability["per_link"]
        self.assertEqual(len(per_link), 6)
        for link in per_link:
            self.assertIn(f"link {link['link']}: rank {link['rank']} of 9", text)
        self.assert_fits(panel, "calibrate-264-seed")
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("full"))
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        self.assertIn("All 57 unknowns are determined", panel.identifiability_label.text())
        # Determined: the panel gives the engine's predicted error at new poses (um default).
        predicted = panel.outcome["result"].statistics["predicted_pose_error"]
        self.assertIn(f"{predicted['position_um']:.4g} um position", panel.predicted_label.text())
        self.assertIn("RMS per axis", panel.predicted_label.text())
        self.assertNotIn("Not separated", panel.identifiability_label.text())
        self.assertFalse(panel.warnings_label.isVisible())

    def test_the_drive_term_is_chosen_with_its_pitch_and_kept_in_the_result(self):
        self.import_campaign(12)
        from ThreePlanesWorkbench.gui import panel_calibrate
        panel = panel_calibrate.CalibratePanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        self.assertFalse(panel.pitch_edit.isEnabled())  # geometric: no pitch asked
        panel.model_combo.setCurrentIndex(panel.model_combo.findData("drive"))
        self.assertTrue(panel.pitch_edit.isEnabled())
        self.assertFalse(panel.gravity_edit.isEnabled())
        self.assertEqual(cut_widgets(panel.form), [])
        save_task_dock("calibrate-drive-model.png")
        panel.run_button.click()  # no pitch yet: refused in the panel, naming the field
        events()
        self.assertFalse(panel.is_running())
        self.assertIn("Pitch", panel.status_label.text())
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("seed"))
        panel.pitch_edit.setText("5")
        panel.run_button.click()
        events()
        self.assertIn("need the full method", panel.status_label.text())
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("full"))
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=120))
        events()
        self.assertIsNotNone(panel.outcome, panel.status_label.text())
        # This twin's drives are perfect: the engine tried the drive terms and fixed them
        # at zero, saying so (with real drive errors they go into the parameters: the
        # document test tp_doc_result.TestCalibrateSessionModels).
        result = panel.outcome["result"]
        self.assertIn("model", result.statistics)
        self.assertTrue(any("beyond the geometry" in w for w in panel.outcome["warnings"]),
                        panel.outcome["warnings"])

