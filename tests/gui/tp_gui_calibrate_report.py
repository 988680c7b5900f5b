"""Calibrate panel at the task dock's default width: its own diagnostics only, the in-sample
label of Table II, the identifiability report in words (in the results view the panel
opens), and nothing cut at that width.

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
        self.assertEqual(cut_widgets(panel.form), [])
        save_task_dock(f"{shot}.png")

    @staticmethod
    def results_view(panel):
        """The results view of the panel's calibration (its Show results button)."""
        panel.show_button.click()
        events()
        return panel.results_view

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

        # Table II of the calibration poses says it is an in-sample fit.
        self.assertIn("in-sample fit, not a verification", panel.summary_label.text())
        view = self.results_view(panel)
        self.assertIn("in-sample", view.table_two_note.text())
        self.assertIn("not a verification", view.table_two_note.text())
        self.assertEqual(view.table_two.horizontalHeaderItem(3).text(),
                         "post-calibration (fit)")
        # ... and what new poses would show cannot be predicted from 5 poses.
        self.assertIn("At new poses: not predictable: only 39 of 57", panel.predicted_label.text())
        self.assertTrue(fits_columns(view.table_two))
        self.assertEqual(view.table_one.rowCount(), 60)
        self.assertEqual(view.table_one.item(59, 0).text(), "l6")
        # The identifiability report, in words, from the result's own figures.
        report = panel.outcome["result"].identifiability
        self.assertEqual(len(report["unresolved"]), 57 - 39)
        text = view.identifiability.toPlainText()
        self.assertIn("leave 18 of the 57 unknowns undetermined", text)
        self.assertIn("What the data cannot determine", text)
        self.assertIn("Poses that would help most", text)
        self.assert_fits(panel, "calibrate-264-rank-deficient")

        # Which poses would help: at least 3 more (57 - 39 = 18, 6 equations a pose).
        self.assertIn("At least 3 more poses are needed", text)
        self.assertIn("At least 3 more poses are needed", panel.identifiability_label.text())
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
        from ThreePlanesWorkbench.gui.results_tabs import show_result
        again = show_result(result)
        events()
        self.assertEqual(again.identifiability.toPlainText(), text)
        # The calibration's warnings are kept with the Result and shown again.
        warned = panel.outcome["warnings"]
        self.assertTrue(any("combinations of the unknowns are determined" in w for w in warned))
        self.assertEqual(list(result.Warnings), warned)
        self.assertTrue(again.warnings_label.isVisible())
        self.assertEqual(again.warnings_label.text(), "\n".join(f"• {w}" for w in warned))
        self.assertIn("in-sample", again.table_two_note.text())
        again.subwindow.close()
        view.subwindow.close()

    def test_seed_method_report_per_link_and_a_determined_full_fit(self):
        self.import_campaign(12)
        panel = self.calibrate("seed")
        self.assertEqual(panel.outcome["warnings"], [])
        per_link = panel.outcome["result"].identifiability["per_link"]
        self.assertEqual(len(per_link), 6)
        self.assertTrue(all(link["rank"] == 9 for link in per_link), per_link)
        self.assertEqual(panel.identifiability_label.text(),
                         "The poses determine every parameter.")
        view = self.results_view(panel)
        text = view.identifiability.toPlainText()
        self.assertIn("fits each link's 9 parameters on its own", text)
        self.assertIn("Every link's parameters are determined", text)
        view.subwindow.close()
        self.assert_fits(panel, "calibrate-264-seed")
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("full"))
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        view = self.results_view(panel)
        self.assertIn("determine every one of the 57 unknowns", view.identifiability.toPlainText())
        self.assertNotIn("cannot determine", view.identifiability.toPlainText())
        view.subwindow.close()
        # Determined: the panel gives the engine's predicted error at new poses (um default).
        predicted = panel.outcome["result"].statistics["predicted_pose_error"]
        self.assertIn(f"{predicted['position_um']:.4g} um position", panel.predicted_label.text())
        self.assertIn("RMS per axis", panel.predicted_label.text())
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

