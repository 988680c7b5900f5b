"""Export and Verify of a stale Result (its session's measurements replaced since it was
calibrated) say that it is stale and why, and go on only when the user says so; a Result
that is not stale asks nothing."""
import json
import os
import unittest

import FreeCADGui as Gui

from PySide import QtGui

from tpgui_helpers import NarrowPanelCase, cut_widgets, events, save_task_dock


class answering:
    """While in this block, a question box (QMessageBox.exec_) is answered with the button
    ``text`` at once, its text kept in ``asked``. Not modal: a question poller left
    running by an earlier test (tpgui_helpers.answer) cannot answer it instead."""

    def __init__(self, text):
        self.text, self.asked = text, []

    def __enter__(self):
        def exec_(box):
            self.asked.append(box.text())
            buttons = [b for b in box.buttons() if b.text().replace("&", "") == self.text]
            self.asked += [] if buttons else [f"no button {self.text!r}"]
            (buttons or [box.buttons()[-1]])[0].click()
            return 0
        self.original = QtGui.QMessageBox.exec_
        QtGui.QMessageBox.exec_ = exec_
        return self.asked

    def __exit__(self, *_):
        QtGui.QMessageBox.exec_ = self.original


class TestStaleResult(NarrowPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-stale-"
    document_name = "TpStaleResult"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.campaign = cls.write_campaign(os.path.join(cls.folder, "campaign"), 12)

    def calibrated(self, stale):
        """A session and its Result; ``stale``: then the measurements imported again (which
        replaces them and marks the Result, as the import panel does)."""
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_session)
        session = make_session.make_session(self.doc, self.twin.nominal, nominal_source="twin")
        files = (os.path.join(self.campaign, "points.csv"),
                 os.path.join(self.campaign, "motors.csv"))
        make_measurements.import_files(session, *files)
        result = calibrate_session.calibrate_session(session)
        if stale:
            make_measurements.import_files(session, *files)
            self.assertIn("replaced", result.StaleBecause)
        return session, result

    def export(self, result, button):
        """Run ThreePlanes_Export on ``result``, clicking ``button`` if asked; returns
        (the question's texts, the folder asked for or None)."""
        from ThreePlanesWorkbench.gui import commands
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(result)
        folder = os.path.join(self.folder, f"export-{self.id().split('.')[-1]}-{button}")
        chosen = []
        original = commands.choose_export_folder
        commands.choose_export_folder = lambda r: chosen.append(r.Label) or folder
        try:
            with answering(button) as asked:
                Gui.runCommand("ThreePlanes_ExportResult")
                events()
        finally:
            commands.choose_export_folder = original
        return asked, (folder if chosen else None)

    def test_export_of_a_stale_result_asks_and_cancel_writes_nothing(self):
        _session, result = self.calibrated(stale=True)
        asked, folder = self.export(result, "Cancel")
        self.assertEqual(len(asked), 1, asked)
        self.assertEqual(result.Label, "Result (stale)")  # named once as stale, not twice
        self.assertIn(f"Result is stale: {result.StaleBecause}", asked[0])
        self.assertIsNone(folder)  # not even asked where to
        self.assertEqual([f for f in os.listdir(self.folder) if "a_stale" in f], [])
        asked, folder = self.export(result, "Export anyway")
        self.assertEqual(len(asked), 1, asked)
        with open(os.path.join(folder, "parameters.json"), encoding="utf-8") as f:
            self.assertEqual(json.load(f)["links"], json.loads(result.ParametersJson)["links"])

    def test_export_of_a_current_result_asks_nothing(self):
        _session, result = self.calibrated(stale=False)
        asked, folder = self.export(result, "Cancel")
        self.assertEqual(asked, [])
        self.assertTrue(os.path.isfile(os.path.join(folder, "parameters.json")))

    def test_verify_of_a_stale_result_says_so_and_asks(self):
        from ThreePlanesWorkbench.gui import commands
        from ThreePlanesWorkbench.gui.panel_verify import VerifyPanel
        session, result = self.calibrated(stale=True)
        desired_path, before, after = self.verification_runs(result, poses=6)
        panel = VerifyPanel(self.doc, commands.chosen_result(self.doc))
        Gui.Control.showDialog(panel)
        events()
        # said as soon as the Result is chosen
        self.assertIn(f"Result is stale: {result.StaleBecause}", panel.status_text())
        self.assertNotIn("(stale) is stale", panel.status_text())
        panel.set_paths(desired_path, before, after)
        save_task_dock("verify-panel-stale.png")
        self.assertEqual(cut_widgets(panel.form), [])
        with answering("Cancel") as asked:
            self.assertFalse(panel.accept())
        self.assertEqual(len(asked), 1, asked)
        self.assertIn("Verify", asked[0])
        self.assertIn("Not verified", panel.status_text())
        self.assertFalse([o for o in self.doc.Objects if o.Name.startswith("Verification")])
        with answering("Verify anyway") as asked:
            accepted = panel.accept()  # closes the panel
        self.assertTrue(accepted, "" if accepted else panel.status_text())
        self.assertEqual(len(asked), 1, asked)
        self.assertIn(panel.outcome, session.Group)


if __name__ == "__main__":
    unittest.main()
