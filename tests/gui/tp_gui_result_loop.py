"""Closing the loop in the GUI: a Result exported (parameters JSON and report) and verified
(the desired poses driven with the nominal and with the Result, measured, Table II kept).

The campaign and both verification runs come from the digital twin, whose truth is
known: driven with the calibrated parameters it must land closer to the desired poses
than with the nominal (the twin's nominal errors are tens of um; a 12-pose calibration
at 1 um CMM noise leaves a few um).
"""
import json
import os
import unittest

import numpy as np

import FreeCADGui as Gui

from tpgui_helpers import NarrowPanelCase, cut_widgets, events, save_task_dock


class TestResultLoop(NarrowPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-loop-"
    document_name = "TpResultLoop"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.campaign = cls.write_campaign(os.path.join(cls.folder, "campaign"), 12)

    def calibrated(self):
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_session)
        session = make_session.make_session(self.doc, self.twin.nominal, nominal_source="twin")
        make_measurements.import_files(session, os.path.join(self.campaign, "points.csv"),
                          os.path.join(self.campaign, "motors.csv"))
        return session, calibrate_session.calibrate_session(session)

    def test_export_writes_the_parameters_json_and_the_report(self):
        from ThreePlanesWorkbench.engine.robot.params import RobotParameters
        from ThreePlanesWorkbench.gui import commands
        from ThreePlanesWorkbench.usecases.parameter_files import read_parameters
        _session, result = self.calibrated()
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(result)
        self.assertTrue(commands.COMMANDS["ThreePlanes_ExportResult"].IsActive())
        folder = os.path.join(self.folder, "export")
        asked = []
        original = commands.choose_export_folder
        commands.choose_export_folder = lambda r: asked.append(r.Label) or folder
        try:
            Gui.runCommand("ThreePlanes_ExportResult")
            events()
        finally:
            commands.choose_export_folder = original
        self.assertEqual(asked, [result.Label])
        exported = read_parameters(os.path.join(folder, "parameters.json"))
        identified = RobotParameters.from_dict(json.loads(result.ParametersJson))
        np.testing.assert_array_equal(exported.to_vector(), identified.to_vector())
        with open(os.path.join(folder, "report.html"), encoding="utf-8") as page:
            text = page.read()
        for figure in ("fig04_position_before.png", "fig10_phi_before_after.png"):
            self.assertIn(figure, text)
            self.assertGreater(os.path.getsize(os.path.join(folder, figure)), 1000)
        self.assertIn("Table I", text)

    def test_export_refused_into_a_file_names_it_and_writes_nothing(self):
        from ThreePlanesWorkbench.gui import commands
        from tpgui_helpers import answer
        _session, result = self.calibrated()
        blocker = os.path.join(self.folder, "not-a-folder")
        with open(blocker, "w") as f:
            f.write("x")
        original = commands.choose_export_folder
        commands.choose_export_folder = lambda r: blocker
        asked = answer("OK")
        try:
            Gui.runCommand("ThreePlanes_ExportResult")
            events()
        finally:
            commands.choose_export_folder = original
        self.assertTrue(asked and "not exported" in asked[0] and blocker in asked[0], asked)

    def test_verify_keeps_table_two_before_and_after(self):
        from ThreePlanesWorkbench.gui import commands
        from ThreePlanesWorkbench.usecases.pose_rms_words import pose_rms_change_words
        session, result = self.calibrated()
        desired_path, before, after = self.verification_runs(result, poses=8)
        self.assertTrue(commands.COMMANDS["ThreePlanes_Verify"].IsActive())
        from ThreePlanesWorkbench.gui.panel_verify import VerifyPanel
        panel = VerifyPanel(self.doc, commands.chosen_result(self.doc))  # as the command does
        Gui.Control.showDialog(panel)
        events()
        self.assertEqual(panel.result_combo.currentData(), result.Name)
        # Refused without the runs: said in the panel, which stays open, nothing added.
        panel.set_paths(desired_path, [], after)
        self.assertFalse(panel.accept())
        self.assertIn("both runs", panel.status_text())
        self.assertFalse([o for o in self.doc.Objects if o.Name.startswith("Verification")])
        panel.set_paths(desired_path, before, after)
        save_task_dock("verify-panel.png")
        self.assertEqual(cut_widgets(panel.form), [])
        accepted = panel.accept()  # refused, the panel stays open and says why
        self.assertTrue(accepted, "" if accepted else panel.status_text())
        verification = panel.outcome
        self.assertEqual(list(verification.Poses), list(range(1, 9)))
        self.assertIn(verification, session.Group)
        self.assertEqual(self.doc.UndoNames[0], f"Verify {result.Label}")
        # The calibrated model lands closer to the desired poses, in position and angle.
        for j in range(6):
            self.assertLess(verification.RmsAfter[j], 0.5 * verification.RmsBefore[j],
                            pose_rms_change_words(verification.RmsBefore,
                                                  verification.RmsAfter))
        sheet = verification.TableII
        self.assertEqual(sheet.get("C1"), "pre-calibration")
        self.assertAlmostEqual(float(sheet.get("D2")), verification.RmsAfter[0], places=9)
        self.assertIn("verification poses", sheet.get("A9"))
        # The Result's results view shows this Table II beside the fit's.
        from ThreePlanesWorkbench.gui.results_tabs import show_result
        view = show_result(result)
        events()
        self.assertEqual(len(view.verification_tables), 1)
        table = view.verification_tables[0]
        self.assertEqual(table.horizontalHeaderItem(3).text(), "post-calibration")
        self.assertEqual([float(table.item(r, 3).text()) for r in range(6)],
                         [round(v, 4) for v in verification.RmsAfter])
        view.subwindow.close()


    def test_the_overlay_toggle_restores_what_was_shown_even_after_a_reopen(self):
        import FreeCAD
        session, _result = self.calibrated()
        measured = [o for o in session.Group if o.Name.startswith("Measurement")]
        for obj in measured[1:]:  # as the import leaves them: the home pose's points only
            obj.Visibility = False
        shown_before = {o.Name: o.ViewObject.Visibility for o in self.doc.Objects
                        if hasattr(getattr(o, "Proxy", None), "Type")}
        self.assertIn(False, shown_before.values())
        Gui.runCommand("ThreePlanes_ToggleOverlays")
        events()
        self.assertFalse(any(self.doc.getObject(n).ViewObject.Visibility for n in shown_before))
        path = os.path.join(self.folder, "toggled.FCStd")
        self.doc.saveAs(path)
        name = self.doc.Name
        FreeCAD.closeDocument(name)
        self.doc = FreeCAD.openDocument(path)
        events()
        self.assertFalse(any(self.doc.getObject(n).ViewObject.Visibility for n in shown_before))
        Gui.runCommand("ThreePlanes_ToggleOverlays")
        events()
        self.assertEqual({n: self.doc.getObject(n).ViewObject.Visibility for n in shown_before},
                         shown_before)
        # Everything hidden by hand: the toggle shows every overlay.
        for n in shown_before:
            self.doc.getObject(n).ViewObject.Visibility = False
        Gui.runCommand("ThreePlanes_ToggleOverlays")
        events()
        self.assertTrue(all(self.doc.getObject(n).ViewObject.Visibility for n in shown_before))


    def test_drive_the_robot_computes_the_moves_with_a_chosen_result(self):
        from ThreePlanesWorkbench.engine.robot.params import RobotParameters
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel
        session, result = self.calibrated()
        panel = DriveRobotPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        try:
            choice = panel.nominal_choice
            # The session's nominal, or its Result: nothing else once the session decides.
            items = [choice.combo.itemData(i) for i in range(choice.combo.count())]
            self.assertEqual(items, [f"session:{session.Name}", f"result:{result.Name}"])
            self.assertTrue(choice.combo.isEnabled())
            self.assertFalse(choice.button.isEnabled())
            nominal = self.twin.nominal.to_vector()
            np.testing.assert_array_equal(panel.nominal().to_vector(), nominal)
            choice.combo.setCurrentIndex(1)
            identified = RobotParameters.from_dict(json.loads(result.ParametersJson))
            np.testing.assert_array_equal(panel.nominal().to_vector(), identified.to_vector())
            # The simulated robot stays the session's robot whatever model drives it.
            np.testing.assert_array_equal(choice.robot_nominal().to_vector(), nominal)
            save_task_dock("robot-panel-model-result.png")
            self.assertEqual(cut_widgets(panel.form), [])
        finally:
            panel.reject()
            events()


    def test_the_session_overlay_explains_itself_in_a_legend(self):
        from tpgui_helpers import save_view
        session, _result = self.calibrated()
        Gui.activeDocument().activeView().viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        events()
        provider = session.ViewObject.Proxy
        provider.triads  # drawn up to date
        legend = provider._legend
        texts = [text for text, _ in legend.lines]
        self.assertIn(f"solid triads: measured frames, deviation "
                      f"x{session.ViewObject.Exaggeration:g}", texts)
        self.assertIn("dashed triads: predicted by the nominal", texts)
        # the points' colours are the markers' own
        from ThreePlanesWorkbench.gui.view_providers import PLANE_COLOURS
        self.assertIn(("points on beta", PLANE_COLOURS["Beta"]), legend.lines)
        last = provider.root.getChild(provider.root.getNumChildren() - 1)
        self.assertEqual(last.getName().getString(), "ThreePlanesLegend")
        session.ViewObject.Exaggeration = 250.0
        session.ViewObject.CompareWith = "Latest result"
        events()
        provider.triads
        texts = [text for text, _ in provider._legend.lines]
        self.assertIn("solid triads: measured frames, deviation x250", texts)
        self.assertIn("dashed triads: predicted by the latest result", texts)
        save_view("session-legend.png")


if __name__ == "__main__":
    unittest.main()
