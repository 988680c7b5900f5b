"""The main job through the GUI: pick three faces, import the twin's files, calibrate, keep the result.

The digital twin (engine.simulate.twin) writes a measurement campaign in the SPEC's
files; the CAD end-effector is built with the twin's three planes, so the
imported points land on the model. Everything is driven through the panels'
widgets and the selection API; the engine is only used to make the inputs.
"""
import os
import shutil
import tempfile
import unittest

import FreeCAD
import FreeCADGui as Gui
import numpy as np
import Part

from tpgui_helpers import (cut_widgets, events, fits_columns, save_panel, save_view,
                           set_task_dock_width, task_button, wait_until)


def corner_solid(normals, size=40.0):
    """A solid whose faces through the origin have outward normals ``normals`` (3, 3)."""
    solid = Part.makeBox(2 * size, 2 * size, 2 * size, FreeCAD.Vector(-size, -size, -size))
    for n in normals:
        half = Part.makeBox(8 * size, 8 * size, 4 * size,
                            FreeCAD.Vector(-4 * size, -4 * size, -4 * size))  # z <= 0
        rotation = FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), FreeCAD.Vector(*n))
        half.Placement = FreeCAD.Placement(FreeCAD.Vector(), rotation)
        solid = solid.common(half)
    return solid


def relabel(path, labels):
    """Rewrite the plane column of a points CSV with CMM-style labels."""
    with open(path) as f:
        lines = f.read().splitlines()
    out = [lines[0]]
    for line in lines[1:]:
        cells = line.split(",")
        cells[1] = labels[cells[1]]
        out.append(",".join(cells))
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


class TestWorkflow(unittest.TestCase):
    maxDiff = None  # the lists of cut widgets are read in full

    @classmethod
    def setUpClass(cls):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
        cls.folder = tempfile.mkdtemp(prefix="tp-gui-")
        cls.twin = make_twin(seed=3)
        cls.h = cls.twin.calibration_motors(12, rng=np.random.default_rng(5))
        write_simulated_campaign(cls.twin, cls.folder, cls.h)
        relabel(os.path.join(cls.folder, "points.csv"),
                {"alpha": "PLN_TOP", "beta": "PLN_SIDE", "gamma": "PLN_FRONT"})

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        set_task_dock_width()
        self.doc = FreeCAD.newDocument("TpWorkflow")
        part = self.doc.addObject("Part::Feature", "EndEffector")
        part.Shape = corner_solid(self.twin.plane_normals)
        self.doc.recompute()
        Gui.activeDocument().activeView().viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        self.part = part

    def tearDown(self):
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        events()
        FreeCAD.closeDocument(self.doc.Name)

    def face_with_normal(self, normal):
        from ThreePlanesWorkbench.document.geometry import outward_plane, solid_face
        for i in range(len(self.part.Shape.Faces)):
            sub = f"Face{i + 1}"
            if np.allclose(outward_plane(*solid_face(self.part, sub))[1], normal, atol=1e-7):
                return sub
        raise AssertionError(f"no face with normal {normal}")

    def pick_planes(self):
        from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
        panel = PickPlanesPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        for normal in self.twin.plane_normals:
            Gui.Selection.addSelection(self.doc.Name, self.part.Name, self.face_with_normal(normal))
            events()
        self.assertIsNotNone(panel.frame, panel.status_label.text())
        # The CAD corner is the platform frame's origin: the frame sits at the document origin
        # with Z along alpha's normal, exactly (faces built through the origin).
        np.testing.assert_allclose(panel.frame[:3, 3], 0.0, atol=1e-7)
        np.testing.assert_allclose(panel.frame[:3, 2], self.twin.plane_normals[0], atol=1e-9)
        self.assertTrue(panel.accept())
        events()
        self.assertFalse(Gui.Control.activeDialog())
        return panel.created

    def import_points(self, points=None, check_preview=True):
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel
        panel = ImportPointsPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.set_points([points or os.path.join(self.folder, "points.csv")])
        panel.set_motors(os.path.join(self.folder, "motors.csv"))
        events()
        return panel

    def test_pick_import_calibrate_and_keep_the_result(self):
        planes = self.pick_planes()
        self.assertEqual(planes.Proxy.Type, "ThreePlanes::Planes")
        self.assertAlmostEqual(planes.Condition, float(np.linalg.cond(self.twin.plane_normals)),
                               places=9)
        # Its view provider draws the nominal frame the document computed.
        np.testing.assert_allclose(planes.ViewObject.Proxy.triad.transform,
                                   np.array(planes.NominalFrame.toMatrix().A).reshape(4, 4),
                                   atol=1e-12)
        # Double-click re-opens the panel on the same object, its faces in the slots.
        self.assertTrue(planes.ViewObject.Proxy.doubleClicked(planes.ViewObject))
        events()
        self.assertTrue(Gui.Control.activeDialog())
        task_button("Cancel").click()  # as a user closes it: its preview goes with it
        events()
        self.assertFalse(Gui.Control.activeDialog())
        from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
        again = PickPlanesPanel(self.doc, planes)
        Gui.Control.showDialog(again)
        events()
        self.assertEqual(again.slots["alpha"], (self.part, planes.Alpha[1][0]))
        self.assertIsNotNone(again.frame)
        again.clear_slot("gamma")
        self.assertIsNone(again.frame)
        again.reject()
        events()
        undo_before = self.doc.UndoCount

        panel = self.import_points()
        labels = [panel.map_combos["alpha"].itemText(i)
                  for i in range(panel.map_combos["alpha"].count())]
        self.assertEqual(labels, ["(none)", "PLN_FRONT", "PLN_SIDE", "PLN_TOP"])
        self.assertIn("Choose the CMM label", panel.status_label.text())
        # alpha and beta swapped: named before import, against the faces picked.
        panel.set_mapping(alpha="PLN_SIDE", beta="PLN_TOP", gamma="PLN_FRONT")
        events()
        self.assertIn("alpha and beta look swapped against the faces picked in Planes",
                      panel.status_text())
        self.assertIn("Map the CMM's labels so that PLN_SIDE is beta, PLN_TOP is alpha.",
                      panel.status_text())
        save_panel(panel.form, "import-panel-swapped.png")
        self.assertEqual(cut_widgets(panel.form), [])  # the long message whole at 264 px
        self.assertFalse(panel.accept())
        panel.set_mapping(alpha="PLN_TOP", beta="PLN_SIDE", gamma="PLN_FRONT")
        events()
        self.assertIn("Ready to import", panel.status_label.text())
        poses = len(self.h)
        self.assertEqual(panel.table.rowCount(), 3 * poses)
        self.assertEqual(panel.table.item(0, 0).text(), "0 \u03b1")  # pose 0, alpha
        self.assertEqual(panel.table.item(0, 0).toolTip(), "pose 0, plane alpha: CMM label PLN_TOP")
        self.assertEqual(panel.table.item(0, 1).text(), "4")
        # 4 points with 1 um noise per coordinate: least-squares flatness of a few um.
        flatness_um = [float(panel.table.item(r, 2).text()) for r in range(3 * poses)]
        self.assertTrue(all(0.0 < f < 10.0 for f in flatness_um), flatness_um)
        # at the task dock's default width nothing is cut or off-screen
        self.assertEqual(cut_widgets(panel.form), [])
        self.assertTrue(fits_columns(panel.table))
        save_panel(panel.form, "import-panel.png")
        self.assertTrue(panel.accept())
        events()
        # One undoable transaction created the session and its poses.
        self.assertEqual(self.doc.UndoCount, undo_before + 1)
        sessions = [o for o in self.doc.Objects
                    if getattr(getattr(o, "Proxy", None), "Type", "") == "ThreePlanes::Session"]
        self.assertEqual(len(sessions), 1)
        session = sessions[0]
        self.assertIs(session.Planes, planes)
        self.assertEqual(len(session.Group), poses)
        self.assertEqual(session.PlaneMap, "alpha=PLN_TOP,beta=PLN_SIDE,gamma=PLN_FRONT")
        # The poses' own overlays start hidden (the session draws all their frames).
        self.assertEqual([m.ViewObject.Visibility for m in session.Group], [False] * poses)
        self.doc.undo()
        self.doc.recompute()
        self.assertEqual([o for o in self.doc.Objects if o.Name.startswith("Session")], [])
        self.doc.redo()
        self.doc.recompute()
        session = self.doc.getObject(session.Name)
        self.assertEqual(len(session.Group), poses)

        # Overlays: the session draws nominal and measured frames of every pose.
        vp = session.ViewObject.Proxy
        self.assertEqual(len(vp.triads), poses)
        measurement = session.Group[1]
        self.assertEqual(sum(len(m.points) for m in measurement.ViewObject.Proxy.markers.values()),
                         12)
        # At home the probe points, mapped through dTm = dTb . mTp(home)^-1, lie on the CAD
        # faces (built as the twin's true planes). The home frame is fitted from 4 points per
        # plane with 1 um noise: its tilt error (about 1e-3 rad for this seed) times the
        # 20-30 mm reach of the probed patch puts points up to a few 10 um off; a wrong
        # transform would put them millimetres away.
        home = next(m for m in session.Group if m.Pose == 0)
        for prefix, normal in zip(("Alpha", "Beta", "Gamma"), self.twin.plane_normals):
            shown = home.ViewObject.Proxy.markers[prefix].points
            self.assertLess(np.max(np.abs(shown @ normal)), 0.05)
            self.assertGreater(np.min(np.linalg.norm(shown, axis=1)), 1.0)
        from ThreePlanesWorkbench.gui.commands import COMMANDS
        self.assertTrue(COMMANDS["ThreePlanes_Calibrate"].IsActive())
        session.ViewObject.Exaggeration = 50.0
        events()
        from pivy import coin
        # The tree's toggle (Visibility) shows and hides the session's frames.
        session.ViewObject.Visibility = False
        self.assertEqual(vp.switch.whichChild.getValue(), coin.SO_SWITCH_NONE)
        session.ViewObject.Visibility = True
        self.assertEqual(vp.switch.whichChild.getValue(), coin.SO_SWITCH_ALL)
        self.assertEqual(len(vp.triads), poses)  # redrawn with the new factor
        # Showing a group shows its children too (FreeCAD); keep only home's points shown.
        for m in session.Group:
            m.ViewObject.Visibility = m is home
        self.assertEqual(sum(m.ViewObject.isVisible() for m in session.Group), 1)
        save_view("workflow-3d-view-session-frames.png")

        from ThreePlanesWorkbench.gui.panel_calibrate import CalibratePanel
        panel = CalibratePanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        self.assertTrue(panel.run_button.isEnabled())
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("full"))
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        self.assertIsNotNone(panel.outcome, panel.status_label.text())
        self.assertEqual(panel.progress.value(), 1000)
        # The panel sums the fit up; the tables and figures are in the results view.
        self.assertIn("in-sample fit", panel.summary_label.text())
        self.assertEqual(cut_widgets(panel.form), [])
        save_panel(panel.form, "calibrate-panel-summary.png")
        panel.show_button.click()
        events()
        view = panel.results_view
        self.assertEqual(view.table_one.rowCount(), 60)
        self.assertEqual(view.table_one.item(30, 0).text(), "P4x")
        self.assertEqual(view.table_two.rowCount(), 6)
        pre = [float(view.table_two.item(r, 2).text()) for r in range(6)]
        post = [float(view.table_two.item(r, 3).text()) for r in range(6)]
        # Errors of the calibration poses (measured - predicted): the nominal model misses by
        # ~100 um; the identified one only by what the measured home frame's own noise
        # (4 points per plane) leaves. Every component must improve.
        self.assertTrue(all(b > a for b, a in zip(pre, post)), (pre, post))
        self.assertGreater(pre[1], 5 * post[1])
        # Figures 4-10 and the model adequacy's residual pattern.
        self.assertEqual(len(view.content.figures), 8)
        self.assertIn("Residual pattern", view.content.figures[-1].title)
        # 12 poses determine every unknown: no warning, the report says so.
        self.assertEqual(panel.outcome["warnings"], [])
        self.assertIn("determine every one of the 57 unknowns",
                      view.identifiability.toPlainText())
        view.subwindow.close()
        self.assertTrue(panel.accept())
        events()
        result = panel.created
        self.assertEqual(result.Proxy.Type, "ThreePlanes::Result")
        import json
        data = json.loads(result.ParametersJson)
        self.assertEqual(data["method"], "full")
        # The panel's Table II shows what the document keeps (um and arc-minutes by default).
        np.testing.assert_allclose(result.RmsBefore, pre, atol=1e-4)
        np.testing.assert_allclose(result.RmsAfter, post, atol=1e-4)
        self.assertEqual(len(data["links"]), 6)
        # Check the kept parameters against the twin's truth (its own pose solver) on fresh
        # poses, as the paper's verification does: drive each model's IK, compare reached poses.
        from ThreePlanesWorkbench.engine.robot.params import RobotParameters
        from ThreePlanesWorkbench.engine.verify.verification import verify
        identified = RobotParameters.from_dict(data)
        desired = self.twin.random_poses(8, rng=np.random.default_rng(11))
        before = verify(self.twin.nominal, desired, self.twin.true_pose).statistics["rms"]
        after = verify(identified, desired, self.twin.true_pose).statistics["rms"]
        self.assertLess(np.max(after[:3]), np.min(before[:3]) / 5, (before, after))
        # Drawn against the identified model, the exaggerated deviations shrink.
        vp = session.ViewObject.Proxy

        def mean_gap():
            return np.mean([np.linalg.norm(drawn[:3, 3] - predicted[:3, 3])
                            for _, predicted, drawn in vp.frames()])
        against_nominal = mean_gap()
        session.ViewObject.CompareWith = "Latest result"
        events()
        against_result = mean_gap()
        self.assertLess(against_result, against_nominal / 3, (against_nominal, against_result))
        save_view("workflow-3d-view-after-calibration.png")
        # Saved and reopened, the overlays come back from the document's data alone.
        path = os.path.join(self.folder, "workflow.FCStd")
        self.doc.saveAs(path)
        session_name, home_name, result_name = session.Name, home.Name, result.Name
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        events()
        session = self.doc.getObject(session_name)
        self.assertEqual(len(session.ViewObject.Proxy.triads), poses)
        self.assertEqual(len(self.doc.getObject(home_name).ViewObject.Proxy.markers), 3)
        # Double-clicking the kept Result shows its tables and figures again, from the file,
        # in a document tab (the results view), not in a task panel.
        result = self.doc.getObject(result_name)
        self.assertTrue(result.ViewObject.Proxy.doubleClicked(result.ViewObject))
        events()
        self.assertFalse(Gui.Control.activeDialog())
        from ThreePlanesWorkbench.gui.results_tabs import mdi_area
        from ThreePlanesWorkbench.gui.results_view import ResultsView
        view = mdi_area().activeSubWindow().widget()
        self.assertIsInstance(view, ResultsView)
        self.assertEqual([view.table_two.item(r, 3).text() for r in range(6)],
                         [f"{v:.4f}" for v in post])
        self.assertEqual(len(view.content.figures), 8)
        view.subwindow.close()
        events()
        # The toolbar's toggle hides every overlay at once, and shows again exactly those
        # shown before.
        overlays = [o for o in self.doc.Objects if hasattr(getattr(o, "Proxy", None), "Type")]
        shown = [o.ViewObject.Visibility for o in overlays]
        Gui.runCommand("ThreePlanes_ToggleOverlays")
        events()
        self.assertFalse(any(o.ViewObject.Visibility for o in overlays))
        Gui.runCommand("ThreePlanes_ToggleOverlays")
        events()
        self.assertEqual([o.ViewObject.Visibility for o in overlays], shown)

    def test_import_errors_are_shown_in_the_panel_and_nothing_is_created(self):
        bad = os.path.join(self.folder, "bad-points.csv")
        with open(os.path.join(self.folder, "points.csv")) as f:
            lines = f.read().splitlines()
        lines[5] = lines[5].replace(lines[5].split(",")[3], "12.3.4")
        with open(bad, "w") as f:
            f.write("\n".join(lines) + "\n")
        panel = self.import_points(bad)
        text = panel.status_label.text()
        self.assertIn("bad-points.csv:6", text)
        self.assertTrue(text.startswith("Cannot read"), text)
        self.assertEqual(panel.table.rowCount(), 0)
        save_panel(panel.form, "import-panel-error.png")
        count = len(self.doc.Objects)
        self.assertFalse(panel.accept())
        self.assertEqual(len(self.doc.Objects), count)
        # Two planes mapped to one label is refused too.
        panel.set_points([os.path.join(self.folder, "points.csv")])
        panel.set_mapping(alpha="PLN_TOP", beta="PLN_TOP", gamma="PLN_FRONT")
        self.assertIn("its own CMM label", panel.status_label.text())
        panel.reject()

    def test_a_session_folder_of_dmis_files_imports(self):
        # One DMIS file per pose, the pose number the last integer of the file name (SPEC 2).
        folder = os.path.join(self.folder, "dmis-session")
        os.makedirs(folder, exist_ok=True)
        measured = self.twin.measure(self.h[:4], rng=np.random.default_rng(8))
        names = {"alpha": "PLN_TOP", "beta": "PLN_SIDE", "gamma": "PLN_FRONT"}
        for pose, planes in measured.by_pose().items():
            lines = ["DMISMN/'three planes',05.0", "UNITS/MM,ANGDEC"]
            for name, pp in planes.items():
                lines.append(f"MEAS/PLANE,F({names[name]}),{len(pp.xyz)}")
                lines += ["PTMEAS/CART," + ",".join(f"{v:.6f}" for v in (*p, *n))
                          for p, n in zip(pp.xyz, pp.ijk)]
                lines.append("ENDMES")
            lines.append("ENDFIL")
            with open(os.path.join(folder, f"corner_pose_{pose}.dmi"), "w") as f:
                f.write("\n".join(lines) + "\n")
        panel = self.import_points(folder)
        panel.set_mapping(alpha="PLN_TOP", beta="PLN_SIDE", gamma="PLN_FRONT")
        # motors.csv has 13 poses, the folder 4: said before importing, not an error
        self.assertIn("have no probe points and are not used", panel.status_label.text())
        self.assertEqual(panel.table.rowCount(), 12)
        self.assertEqual(sorted({panel.table.item(r, 0).text().split()[0] for r in range(12)}),
                         ["0", "1", "2", "3"])
        save_panel(panel.form, "import-panel-dmis-folder.png")
        self.assertEqual(cut_widgets(panel.form), [])  # the long warning shows whole
        self.assertTrue(panel.accept())
        events()
        session = panel.session
        self.assertEqual([m.Pose for m in session.Group], [0, 1, 2, 3])
        self.assertTrue(all(m.Source.endswith(".dmi") for m in session.Group))

    def test_calibration_can_be_cancelled(self):
        panel = self.import_points()
        panel.set_mapping(alpha="PLN_TOP", beta="PLN_SIDE", gamma="PLN_FRONT")
        self.assertTrue(panel.accept())
        events()
        from ThreePlanesWorkbench.gui.panel_calibrate import CalibratePanel
        panel = CalibratePanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.method_combo.setCurrentIndex(panel.method_combo.findData("seed"))
        panel.run()
        panel.cancel()  # before the worker's first progress report
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        self.assertIsNone(panel.outcome)
        self.assertIn("Cancelled", panel.status_label.text())
        self.assertTrue(panel.run_button.isEnabled())
        self.assertFalse(panel.accept())  # nothing to keep
        panel.reject()
        events()
        self.assertEqual([o for o in self.doc.Objects if o.Name.startswith("Result")], [])
