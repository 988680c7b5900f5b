"""Import panel reads on its worker: progress in the status line, the panel responsive,
nothing kept of a read that fails or is cancelled (at the default task width).

The big file is the twin's campaign with every plane's 4 points densified to 2,000
(convex combinations of them: on the same plane), 3.7 MB: the CSV reader reports
after each 1 MiB it reads, so the panel sees three reports before the end.
"""
import os
import threading
import unittest

import FreeCADGui as Gui
import numpy as np
from PySide import QtCore

from tpgui_helpers import NarrowPanelCase, cut_widgets, events, save_task_dock, wait_until

#: probe points per plane of the big file
PER_PLANE = 2000


def densify(source, target, per_plane, bad_line=None):
    """Write ``target``: the points CSV ``source`` with each plane's points replaced by
    ``per_plane`` random convex combinations of them (the same plane, the same vector);
    with ``bad_line``, that line's x is "oops". Returns the number of lines written."""
    with open(source) as f:
        header, *rows = f.read().splitlines()
    planes = {}
    for row in rows:
        cells = row.split(",")
        planes.setdefault((cells[0], cells[1]), []).append(cells)
    rng = np.random.default_rng(7)
    out = [header]
    for (pose, plane), cells in planes.items():
        xyz = np.array([[float(c) for c in row[2:5]] for row in cells])
        weights = rng.dirichlet(np.ones(len(xyz)), size=per_plane)
        ijk = ",".join(cells[0][5:8])
        out += [f"{pose},{plane},{x!r},{y!r},{z!r},{ijk}" for x, y, z in (weights @ xyz).tolist()]
    if bad_line is not None:
        cells = out[bad_line - 1].split(",")
        cells[2] = "oops"
        out[bad_line - 1] = ",".join(cells)
    with open(target, "w") as f:
        f.write("\n".join(out) + "\n")
    return len(out)


class PausedRead:
    """Holds the panel's read after its first progress report until :meth:`release` (or
    until the read is cancelled): the test looks at the panel mid-read without racing
    the reader. Installed over ``panel_import.read_points`` (the real reader runs)."""

    def __init__(self, module):
        self.module = module
        self.real = module.read_points
        self.released = threading.Event()
        self.job = None

    def __enter__(self):
        def read_points(paths, progress=None, **options):
            def held(done, total):
                progress(done, total)  # the panel's own callback: reports, or stops the read
                while not self.released.wait(0.01):
                    if self.job is not None and self.job.cancelled.is_set():
                        break
            return self.real(paths, progress=held, **options)
        self.module.read_points = read_points
        return self

    def release(self):
        self.released.set()

    def __exit__(self, *exc):
        self.released.set()
        self.module.read_points = self.real


class TestImportProgress(NarrowPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-read-"
    document_name = "TpImportProgress"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        campaign = cls.write_campaign(os.path.join(cls.folder, "campaign"), 4)
        cls.motors = os.path.join(campaign, "motors.csv")
        cls.big = os.path.join(cls.folder, "big.csv")
        cls.lines = densify(os.path.join(campaign, "points.csv"), cls.big, PER_PLANE)
        cls.bad = os.path.join(cls.folder, "bad.csv")
        cls.bad_line = cls.lines - 10  # past the third MiB
        densify(os.path.join(campaign, "points.csv"), cls.bad, PER_PLANE, bad_line=cls.bad_line)
        cls.size = os.path.getsize(cls.big)

    def open_panel(self):
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel
        panel = ImportPointsPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        return panel

    def type_points(self, panel, path):
        """As a user does: type the path and leave the field (the read starts, returns)."""
        panel.points_edit.setText(path)
        panel.points_edit.editingFinished.emit()

    def test_progress_while_reading_and_the_panel_responds(self):
        from ThreePlanesWorkbench.gui import panel_import
        self.assertGreater(self.size, 3 * 2 ** 20)
        panel = self.open_panel()
        panel.set_motors(self.motors)
        with PausedRead(panel_import) as paused:
            self.type_points(panel, self.big)
            paused.job = panel.read_job
            self.assertTrue(panel.reading())
            self.assertTrue(wait_until(lambda: panel.read_progress, timeout=30))
            # Mid-read: the status line tells the bytes, the GUI thread runs a timer, OK
            # is refused, the document is untouched.
            self.assertEqual(panel.read_progress, [("points", 2 ** 20, self.size)])
            self.assertEqual(panel.status_text(),
                             f"Reading points: 1.0 of {self.size / 1e6:.1f} MB "
                             f"({100 * 2 ** 20 / self.size:.0f} %)...")
            fired = []
            QtCore.QTimer.singleShot(0, lambda: fired.append(True))
            self.assertTrue(wait_until(lambda: fired, timeout=5))
            self.assertTrue(panel.reading())
            save_task_dock("import-264-reading.png")
            self.assertEqual(cut_widgets(panel.form), [])
            self.assertFalse(panel.accept())
            self.assertIn("Still reading", panel.status_text())
            self.assertEqual(self.doc.Objects, [])
            paused.release()
            self.assertTrue(panel.wait_read())
        points = [(done, total) for what, done, total in panel.read_progress if what == "points"]
        before_end = [done for done, total in points if done < total]
        self.assertGreaterEqual(len(before_end), 2, panel.read_progress)
        self.assertEqual(before_end, sorted(before_end))
        self.assertEqual(points[-1], (self.size, self.size))
        self.assertIn(("motors", os.path.getsize(self.motors), os.path.getsize(self.motors)),
                      panel.read_progress)
        self.assertEqual(panel.status_text(), "Ready to import.")
        self.assertEqual(panel.table.rowCount(), 3 * 5)
        self.assertEqual(panel.table.item(0, 1).text(), str(PER_PLANE))
        save_task_dock("import-264-read-big.png")
        self.assertTrue(panel.accept())
        events()
        self.assertEqual(len(panel.created), 5)

    def test_closed_by_close_dialog_mid_read(self):
        """Closed without Cancel (as another command closes it): the read is cancelled
        with the form, its later reports reach no deleted widget (a traceback would
        fail the run), nothing is added."""
        from ThreePlanesWorkbench.gui import panel_import
        panel = self.open_panel()
        with PausedRead(panel_import) as paused:
            self.type_points(panel, self.big)
            job = paused.job = panel.read_job
            self.assertTrue(wait_until(lambda: panel.read_progress, timeout=30))
            Gui.Control.closeDialog()
            self.assertTrue(job.cancelled.is_set())
            self.assertFalse(panel.reading())
        panel.worker.finish()
        self.assertFalse(panel.worker.isRunning())
        events()
        self.assertEqual(len(panel.read_progress), 1)  # nothing shown after the close
        self.assertIsNone(panel.raw)
        self.assertFalse(Gui.Control.activeDialog())
        self.assertEqual(self.doc.Objects, [])

    def test_labels_chosen_stay_chosen_when_the_files_are_read_again(self):
        panel = self.open_panel()
        panel.set_points([self.big])
        panel.set_mapping(alpha="gamma", gamma="alpha")
        chosen = {name: combo.currentText() for name, combo in panel.map_combos.items()}
        self.assertEqual(chosen, {"alpha": "gamma", "beta": "beta", "gamma": "alpha"})
        panel.set_units("mm")  # read again, on the worker
        self.assertFalse(panel.reading())
        self.assertEqual({name: combo.currentText() for name, combo in panel.map_combos.items()},
                         chosen)
        panel.reject()

    def test_a_bad_line_late_in_a_big_file_names_file_and_line(self):
        panel = self.open_panel()
        self.type_points(panel, self.bad)
        self.assertTrue(panel.wait_read())
        self.assertGreaterEqual(len([r for r in panel.read_progress if r[1] < r[2]]), 2,
                                panel.read_progress)
        self.assertTrue(panel.status_text().startswith(f"Cannot read: {self.bad}:{self.bad_line}:"),
                        panel.status_text())
        self.assertIn("oops", panel.status_text())
        self.assertIsNone(panel.raw)
        self.assertEqual(panel.table.rowCount(), 0)
        self.assertFalse(panel.accept())
        self.assertEqual(self.doc.Objects, [])
        save_task_dock("import-264-read-error.png")
        self.assertEqual(cut_widgets(panel.form), [])
        panel.reject()

    def test_cancel_mid_read_keeps_nothing_and_a_new_read_replaces_the_old(self):
        from ThreePlanesWorkbench.gui import panel_import
        panel = self.open_panel()
        # A read replaced by another: the first one's results never reach the panel.
        with PausedRead(panel_import) as paused:
            self.type_points(panel, self.big)
            first = paused.job = panel.read_job
            self.assertTrue(wait_until(lambda: panel.read_progress, timeout=30))
            self.type_points(panel, self.bad)  # cancels the first (held) read
            self.assertTrue(first.cancelled.is_set())
        self.assertTrue(panel.wait_read())
        self.assertTrue(panel.status_text().startswith(f"Cannot read: {self.bad}:"),
                        panel.status_text())
        self.assertIsNone(panel.raw)
        # Cancel pressed mid-read: the read stops, the dialog closes, nothing is added.
        with PausedRead(panel_import) as paused:
            self.type_points(panel, self.big)
            job = paused.job = panel.read_job
            self.assertTrue(wait_until(lambda: panel.read_progress, timeout=30))
            panel.reject()
            self.assertTrue(job.cancelled.is_set())
            self.assertFalse(panel.worker.isRunning())  # the read stopped, no thread left
        events()
        self.assertFalse(Gui.Control.activeDialog())
        self.assertIsNone(panel.raw)
        self.assertEqual(self.doc.Objects, [])


if __name__ == "__main__":
    unittest.main()
