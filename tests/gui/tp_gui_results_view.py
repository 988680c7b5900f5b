"""The results view: a calibration's tables, figures and identifiability report in a document
tab of their own (an MDI sub-window), from the Calibrate panel after a run, from the Show
results command and from a double-click on a Result, also after saving and reopening.

The campaign is the digital twin's, 12 poses besides home: the full method determines every unknown.
Table I is checked against the calibration's own parameters (identified - nominal to the
digits shown), a figure saved as PNG is read back (signature and size: the report's
6.4 x 3.6 inch figures at 150 dpi are 960 x 540 px), and the view of a reopened document
must say exactly what the view of the calibration said before it was kept.
"""
import os
import struct
import unittest

import FreeCAD
import FreeCADGui as Gui
from PySide import QtGui

from tpgui_helpers import (SHOTS, NarrowPanelCase, cut_widgets, events, save_panel,
                           wait_until)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path):
    """(width, height) from a PNG file's IHDR chunk; fails on anything not a PNG."""
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    assert head[12:16] == b"IHDR", f"{path}: no IHDR chunk first"
    return struct.unpack(">II", head[16:24])


def save_window(name):
    """Screenshot of FreeCAD's main window (the document area shows the view)."""
    events()
    os.makedirs(SHOTS, exist_ok=True)
    path = os.path.join(SHOTS, name)
    Gui.getMainWindow().grab().save(path)
    return path


class TestResultsView(NarrowPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-results-"
    document_name = "TpResultsView"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.campaign = cls.write_campaign(os.path.join(cls.folder, "c12"), 12)

    def tearDown(self):
        from ThreePlanesWorkbench.gui.results_tabs import mdi_area
        for sub in mdi_area().subWindowList():
            if sub.widget() is not None and sub.widget().objectName() == "ThreePlanesResultsView":
                sub.close()
        events()
        super().tearDown()

    def calibrate_in_panel(self):
        from ThreePlanesWorkbench.gui.panel_calibrate import CalibratePanel
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel
        importer = ImportPointsPanel(self.doc)
        Gui.Control.showDialog(importer)
        events()
        importer.set_points([os.path.join(self.campaign, "points.csv")])
        importer.set_motors(os.path.join(self.campaign, "motors.csv"))
        accepted = importer.accept()  # refused, the panel stays open and says why
        self.assertTrue(accepted, "" if accepted else importer.status_text())
        events()
        panel = CalibratePanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("full"))
        self.assertFalse(panel.show_button.isEnabled())  # nothing to show before a run
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=90))
        events()
        self.assertIsNotNone(panel.outcome, panel.status_label.text())
        return panel

    def test_the_view_of_a_calibration_and_of_its_result_saved_and_reopened(self):
        from ThreePlanesWorkbench.gui import results_tabs, results_view
        from ThreePlanesWorkbench.usecases.results_content import TABLE_ONE_HEADER
        panel = self.calibrate_in_panel()
        # The panel is lean: a summary and Show results, nothing cut at the default width.
        self.assertTrue(panel.show_button.isEnabled())
        self.assertIn("in-sample fit", panel.summary_label.text())
        self.assertEqual(panel.identifiability_label.text(),
                         "The poses determine every parameter.")
        self.assertFalse(panel.form.findChildren(QtGui.QTableWidget))
        self.assertEqual(cut_widgets(panel.form), [])
        save_panel(panel.form, "calibrate-264-lean.png")

        panel.show_button.click()
        events()
        view = panel.results_view
        self.assertIn(view.subwindow, results_tabs.mdi_area().subWindowList())
        self.assertIs(results_tabs.mdi_area().activeSubWindow(), view.subwindow)
        # Table I: all 60 parameters with units and identified - nominal.
        table = view.table_one
        header = [table.horizontalHeaderItem(c).text() for c in range(table.columnCount())]
        self.assertEqual(header, list(TABLE_ONE_HEADER))
        self.assertEqual(table.rowCount(), 60)
        result = panel.outcome["result"]
        nominal = panel.job.inputs[0].to_vector()
        identified = result.params.to_vector()

        def cell(r, c):
            return table.item(r, c).text()

        for r in range(60):
            unit = "1" if cell(r, 0).startswith("u") else "mm"
            self.assertEqual(cell(r, 2), unit, cell(r, 0))
            fine = 10.0 ** -(6 if unit == "1" else 5)
            self.assertAlmostEqual(float(cell(r, 5)), identified[r] - nominal[r],
                                   delta=0.6 * fine)
            self.assertAlmostEqual(float(cell(r, 6)), result.std[r], delta=0.6 * fine)
        self.assertEqual((cell(0, 0), cell(59, 0)), ("P1x", "l6"))
        # the twin's joints are off by about a millimetre: identified - nominal shows it
        self.assertGreater(max(abs(float(cell(r, 5))) for r in range(60)), 0.3)
        save_window("results-view-table1.png")
        # Table II with its units, and the note that it is an in-sample fit.
        two = view.table_two
        self.assertEqual([two.item(r, 1).text() for r in range(6)], ["um"] * 3 + ["arcmin"] * 3)
        self.assertIn("in-sample", view.table_two_note.text())
        view.tabs.setCurrentIndex(1)
        save_window("results-view-table2.png")
        # The figures: rendered when their tab is shown; enlarge, save as PNG.
        view.tabs.setCurrentIndex(2)
        events()
        self.assertEqual(len(view.tiles), 8)
        self.assertIn("Residual pattern", view.content.figures[-1].title)
        # Two a row, as wide as the tab allows: no sideways scrolling.
        self.assertEqual(view.figures_scroll.horizontalScrollBar().maximum(), 0)
        self.assertGreater(view.tiles[0].picture.pixmap().width(), 300)
        save_window("results-view-figures.png")
        dialog = view.enlarge(0)
        events()
        size = dialog.picture.pixmap().size()
        self.assertEqual((size.width(), size.height()), (960, 540))
        dialog.grab().save(os.path.join(SHOTS, "results-view-figure-enlarged.png"))
        dialog.close()
        target = os.path.join(self.folder, "figure4.png")
        original = results_view.choose_png_path
        results_view.choose_png_path = lambda parent, name: target
        try:
            view.tiles[0].save_button.click()
        finally:
            results_view.choose_png_path = original
        self.assertEqual(png_size(target), (960, 540))
        self.assertEqual(QtGui.QImage(target).size().width(), 960)  # Qt reads it whole
        # The identifiability report in words, with the poses that would help.
        view.tabs.setCurrentIndex(3)
        text = view.identifiability.toPlainText()
        self.assertIn("These 13 poses determine every one of the 57 unknowns", text)
        self.assertIn("Poses that would help most", text)
        self.assertIn("from home: makes the worst determined combination", text)
        self.assertNotIn("Jacobian", text)
        save_window("results-view-identifiability.png")
        before_keeping = (text, [[table.item(r, c).text() for c in range(7)]
                                 for r in range(60)])

        # Kept, and shown from the document: the Show results command opens the same.
        self.assertTrue(panel.accept())
        events()
        kept = panel.created
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(kept)
        from ThreePlanesWorkbench.gui import commands
        self.assertTrue(commands.COMMANDS["ThreePlanes_ShowResults"].IsActive())
        Gui.runCommand("ThreePlanes_ShowResults")
        events()
        shown = self.shown_views()
        self.assertEqual(len(shown), 2)  # the calibration's and the Result's
        self.assertEqual(self.texts(shown[-1]), before_keeping)

        # Saved, closed and reopened: a double-click shows the same, from the file alone.
        path = os.path.join(self.folder, "results.FCStd")
        self.doc.saveAs(path)
        name = kept.Name
        FreeCAD.closeDocument(self.doc.Name)
        events()
        self.assertEqual(self.shown_views(), [])  # closed with their document
        self.doc = FreeCAD.openDocument(path)
        events()
        kept = self.doc.getObject(name)
        self.assertTrue(kept.ViewObject.Proxy.doubleClicked(kept.ViewObject))
        events()
        self.assertFalse(Gui.Control.activeDialog())  # a document tab, not a task panel
        reopened = self.shown_views()[-1]
        self.assertIn(kept.Label, reopened.subwindow.windowTitle())
        self.assertEqual(self.texts(reopened), before_keeping)
        # A second double-click brings the same Result's view back, not a second one.
        count = len(self.shown_views())
        kept.ViewObject.Proxy.doubleClicked(kept.ViewObject)
        events()
        self.assertEqual(len(self.shown_views()), count)

    @staticmethod
    def shown_views():
        from ThreePlanesWorkbench.gui.results_tabs import open_views
        events()  # a closed sub-window goes at the next events
        return open_views()

    @staticmethod
    def texts(view):
        table = view.table_one
        return (view.identifiability.toPlainText(),
                [[table.item(r, c).text() for c in range(7)] for r in range(60)])

    def test_an_under_determined_result_says_which_poses_would_help(self):
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_result, make_session)
        from ThreePlanesWorkbench.gui.results_tabs import show_result
        folder = self.write_campaign(os.path.join(self.folder, "c5"), 5)
        session = make_session.make_session(self.doc, self.twin.nominal, nominal_source="twin")
        make_measurements.import_files(session, os.path.join(folder, "points.csv"),
                                       os.path.join(folder, "motors.csv"))
        from ThreePlanesWorkbench.core.diagnostics import Diagnostics
        result = calibrate_session.calibrate_session(session, diagnostics=Diagnostics())
        view = show_result(result)
        events()
        view.tabs.setCurrentIndex(3)
        text = view.identifiability.toPlainText()
        self.assertIn("leave 18 of the 57 unknowns undetermined", text)
        self.assertIn("At least 3 more poses are needed", text)
        self.assertIn("What the data cannot determine (the signs say", text)
        self.assertIn("Almost any further pose helps as much: these poses are too few.", text)
        self.assertIn("Poses that would help most", text)
        self.assertRegex(text, r"a (tilt|rotation) about [XYZ] by [+-]\d+ deg from home: "
                               r"determines \d+ more of the undetermined combinations")
        self.assertTrue(view.warnings_label.isVisible())
        save_window("results-view-under-determined.png")
        # A Result made stale says so, and why it cannot advise on its poses.
        make_result.mark_stale(session, "the measurements were replaced")
        view = show_result(result)
        events()
        self.assertTrue(view.stale_label.isVisible())
        self.assertIn("cannot be worked out: the session's measurements changed",
                      view.identifiability.toPlainText())
        self.assertEqual(len(self.shown_views()), 1)  # the Result's view, refreshed
        # Deleting the Result closes its view.
        self.doc.removeObject(result.Name)
        self.assertEqual(self.shown_views(), [])


if __name__ == "__main__":
    unittest.main()
