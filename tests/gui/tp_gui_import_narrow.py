"""Import panel at the task dock's default width (FreeCAD's own), and its units choice.

The files are the digital twin's campaign (mm, no units line); an inch copy is
the same points divided by 25.4 with no declaration, as a CMM set to inches writes.
"""
import os
import unittest

import FreeCADGui as Gui
import numpy as np

from tpgui_helpers import NarrowPanelCase, cut_widgets, events, fits_columns, save_task_dock


def write_scaled(source, target, factor, header_line=None):
    """Copy a SPEC points CSV with x, y, z multiplied by ``factor`` (i, j, k kept)."""
    with open(source) as f:
        lines = f.read().splitlines()
    out = ([header_line] if header_line else []) + [lines[0]]
    for line in lines[1:]:
        cells = line.split(",")
        cells[2:5] = [repr(float(c) * factor) for c in cells[2:5]]
        out.append(",".join(cells))
    with open(target, "w") as f:
        f.write("\n".join(out) + "\n")


#: the label combos' first item (no CMM label chosen), as gui.panel_import names it
NOT_MAPPED = "(none)"


class TestImportNarrow(NarrowPanelCase, unittest.TestCase):
    maxDiff = None  # the lists of cut widgets are read in full
    folder_prefix = "tp-gui-import-"
    document_name = "TpImportNarrow"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        # a deep folder with long names: the path is much longer than the field
        cls.deep = cls.write_campaign(
            os.path.join(cls.folder, "a rather long folder name of the CMM exports",
                         "campaign of the robot's calibration"), 4)
        cls.points = os.path.join(cls.deep, "points.csv")
        cls.motors = os.path.join(cls.deep, "motors.csv")
        cls.inch = os.path.join(cls.folder, "points-inch.csv")
        write_scaled(cls.points, cls.inch, 1 / 25.4)
        cls.declared_mm = os.path.join(cls.folder, "points-declared-mm.csv")
        write_scaled(cls.points, cls.declared_mm, 1.0, header_line="# units: mm")

    def setUp(self):
        from ThreePlanesWorkbench.gui import preferences
        super().setUp()
        self.saved_units = preferences.get("ImportUnits")

    def tearDown(self):
        from ThreePlanesWorkbench.gui import preferences
        preferences.put("ImportUnits", self.saved_units)
        super().tearDown()

    def open_panel(self):
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel
        panel = ImportPointsPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        return panel

    def flatness(self, panel):
        return np.array([float(panel.table.item(r, 2).text())
                         for r in range(panel.table.rowCount())])

    def test_every_control_fits_and_the_file_name_shows(self):
        panel = self.open_panel()
        save_task_dock("import-264-empty.png")
        self.assertEqual(cut_widgets(panel.form), [])
        # The .ui form keeps a child's margins in the task view (the loader gives it a
        # window's): the width a code-built form had (gui/forms.load_form).
        from PySide import QtGui
        self.assertFalse(panel.form.isWindow())
        child_margin = panel.form.style().pixelMetric(QtGui.QStyle.PM_LayoutLeftMargin, None,
                                                      panel.form)
        self.assertEqual(panel.form.layout().contentsMargins().left(), child_margin)
        panel.set_points([self.points])
        panel.set_motors(self.motors)
        events()
        self.assertIn("Ready to import", panel.status_text())
        self.assertEqual(panel.table.rowCount(), 3 * 5)  # home and 4 poses
        save_task_dock("import-264-ready.png")
        self.assertEqual(cut_widgets(panel.form), [])
        self.assertTrue(fits_columns(panel.table), "the preview scrolls sideways")
        # The paths are longer than their fields: each field shows its end, the file name.
        for edit, path in ((panel.points_edit, self.points), (panel.motors_edit, self.motors)):
            fm = edit.fontMetrics()
            self.assertGreater(fm.horizontalAdvance(path), edit.width())
            self.assertEqual(edit.cursorPosition(), len(path))
            cursor = edit.cursorRect()
            name = os.path.basename(path)
            self.assertGreaterEqual(cursor.center().x() - fm.horizontalAdvance(name), 0)
            self.assertLessEqual(cursor.center().x(), edit.width())
            self.assertEqual(edit.toolTip(), path)
        # Pose and plane share the first column, the CMM label is its tooltip.
        self.assertEqual(panel.table.item(1, 0).text(), "0 \u03b2")
        self.assertEqual(panel.table.item(1, 0).toolTip(), "pose 0, plane beta: CMM label beta")
        # A long error message with a path wraps instead of being cut.
        panel.set_points([os.path.join(self.deep, "no such file.csv")])
        self.assertTrue(panel.status_text().startswith("Cannot read"), panel.status_text())
        save_task_dock("import-264-error.png")
        self.assertEqual(cut_widgets(panel.form), [])

    def test_skipped_files_are_a_note_and_every_status_text_fits(self):
        from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
        panel = self.open_panel()
        # The campaign folder: its points, and the project's tables and JSON files beside
        # them, which the reader skips on purpose. Information, not a warning.
        panel.set_points([self.deep])
        events()
        self.assertEqual(panel.status_text(), "Ready to import.")
        self.assertEqual(panel.status_label.styleSheet(), OK_STYLE)
        note = panel.notes_text()
        self.assertTrue(note.startswith(f"Note: {self.deep}: skipped "), note)
        for skipped in ("nominal.json", "motors.csv (motor displacements)", "not probe points",
                        "of no known type"):
            self.assertIn(skipped, note)
        # the label names the folder by its name (the Points field holds the path)
        self.assertIn("campaign of the robot's calibration: skipped 2 entries",
                      panel.notes_label.text().replace("\u200b", ""))
        self.assertTrue(panel.notes_label.isVisible())
        self.assertEqual(panel.notes_label.styleSheet(), "")  # the default text colour
        save_task_dock("import-264-skipped-note.png")
        self.assertEqual(cut_widgets(panel.form), [])
        # A single file skips nothing: no note.
        panel.set_points([self.points])
        self.assertEqual(panel.notes_text(), "")
        self.assertFalse(panel.notes_label.isVisible())
        # The other status texts, each whole at 264 px.
        panel.set_points([self.deep])
        texts = []
        for mapping, style in (({"alpha": "beta"}, ERROR_STYLE),   # beta twice
                               ({"alpha": NOT_MAPPED}, WARN_STYLE)):
            combo = panel.map_combos["alpha"]
            combo.setCurrentIndex(combo.findText(mapping["alpha"]))
            events()
            texts.append(panel.status_text())
            self.assertEqual(panel.status_label.styleSheet(), style, panel.status_text())
            self.assertIn("skipped", panel.notes_text())  # what was read stays told
            self.assertEqual(cut_widgets(panel.form), [], panel.status_text())
        self.assertEqual(texts, ["Each plane needs its own CMM label.",
                                 "Choose the CMM label of alpha."])
        save_task_dock("import-264-unmapped.png")
        panel.set_mapping(alpha="alpha")
        self.assertEqual(panel.status_text(), "Ready to import.")
        # A motors file that does not pair with the points: the longest "Cannot import".
        short = os.path.join(self.folder, "motors-short.csv")
        with open(self.motors) as f:
            lines = f.read().splitlines()
        with open(short, "w") as f:
            f.write("\n".join(lines[:-1]) + "\n")
        panel.set_motors(short)
        self.assertTrue(panel.status_text().startswith("Cannot import"), panel.status_text())
        save_task_dock("import-264-cannot-import.png")
        self.assertEqual(cut_widgets(panel.form), [], panel.status_text())

    def test_inch_files_read_with_the_units_chosen(self):
        from ThreePlanesWorkbench.gui import preferences
        panel = self.open_panel()
        self.assertEqual(panel.units(), None)  # the default: as the file says, else mm
        panel.set_motors(self.motors)
        panel.set_points([self.points])
        mm_flatness = self.flatness(panel)
        # The inch file read as mm (the reviewer's case): 25.4 times too flat.
        panel.set_points([self.inch])
        self.assertTrue(np.all(self.flatness(panel) < mm_flatness / 10 + 1e-3))
        panel.set_units("inch")
        self.assertEqual(panel.units(), "inch")
        # Same points, read back in mm: the same flatness to the 3 decimals shown (um).
        np.testing.assert_allclose(self.flatness(panel), mm_flatness, atol=2e-3)
        self.assertIn("Ready to import", panel.status_text())
        save_task_dock("import-264-inch.png")
        self.assertEqual(cut_widgets(panel.form), [])
        # A file that declares mm while the user says inch is refused, not guessed at.
        panel.set_points([self.declared_mm])
        self.assertIn("declares mm but the units option says inch", panel.status_text())
        panel.set_points([self.inch])
        panel.set_mapping(alpha="alpha", beta="beta", gamma="gamma")
        accepted = panel.accept()  # refused, the panel stays open and its status says why
        self.assertTrue(accepted, "" if accepted else panel.status_text())
        events()
        # The document keeps mm: home's alpha points are the mm file's, to rounding.
        from ThreePlanesWorkbench.document import session_contents
        kept = session_contents.session_measurements(panel.session).by_pose()[0]["alpha"].xyz
        raw = np.loadtxt(self.points, delimiter=",", skiprows=1, usecols=(2, 3, 4),
                         max_rows=len(kept))
        np.testing.assert_allclose(kept, raw, atol=1e-9)
        # The preference gives the next panel its start value.
        preferences.put("ImportUnits", 2)
        again = self.open_panel()
        self.assertEqual(again.units(), "inch")
        self.assertEqual(again.units_combo.currentText(), "inch")
        again.reject()
