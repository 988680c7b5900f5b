"""From a vendor's STEP assembly to a calibration in the GUI, and a CAD change to the next one.

A robot of Part primitives (balls at the joints, cylinders for the rails, the
twin's end-effector) is exported to STEP and imported through FreeCAD's GUI
importer: plain solids in App::Part containers, nothing named for the
workbench. Then, through the panels only: the three planes are clicked, the
six links are clicked in the Define the robot panel, the twin's campaign is
imported into a new session whose nominal is that Robot, and the Calibrate
panel calibrates. A platform ball is moved 1 mm in the CAD model; the next
calibration's nominal has that joint moved by exactly that in {p}.
"""
import json
import os
import shutil
import sys
import tempfile
import unittest

import FreeCAD
import FreeCADGui as Gui
import ImportGui
import numpy as np

import ThreePlanesWorkbench
from ThreePlanesWorkbench.document import kinds
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
from PySide import QtGui
from tpgui_helpers import (cut_widgets, default_task_width, events, save_panel, save_view,
                           set_task_dock_width, shown_form, task_button, wait_until)

sys.path.insert(0, os.path.join(ThreePlanesWorkbench.ROOT_DIR, "tests", "document"))
from tp_robotfixtures import (assembly_path, build_primitive_robot, cylinder_face,
                              plane_face_names)

#: A STEP file keeps 13 significant digits of ~600 mm coordinates: 1e-8 mm covers it.
STEP_MM = 1e-8


class TestStepAssemblyToCalibration(unittest.TestCase):
    maxDiff = None

    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.mkdtemp(prefix="tp-gui-step-")
        cls.twin = make_twin(seed=3)
        cls.h = cls.twin.calibration_motors(12, rng=np.random.default_rng(5))
        write_simulated_campaign(cls.twin, cls.folder, cls.h)
        # The vendor's file: the robot drawn where the twin stands on the CMM table.
        vendor = FreeCAD.newDocument("TpVendor")
        objects = build_primitive_robot(vendor, cls.twin.nominal, dTp=cls.twin.mTb)
        cls.step = os.path.join(cls.folder, "robot.step")
        ImportGui.export([objects["Robot"]], cls.step)
        FreeCAD.closeDocument(vendor.Name)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder)

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument("TpStepRobot")
        # As File > Import with "Enable STEP compound merge" off (0.20 merges an assembly
        # into one solid by default), App::Link groups as the GUI importer makes them.
        ImportGui.insert(self.step, self.doc.Name, merge=False)
        self.doc.recompute()
        self.by_label = {o.Label: o for o in self.doc.Objects}
        Gui.SendMsgToActiveView("ViewFit")

    def tearDown(self):
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        events()
        FreeCAD.closeDocument(self.doc.Name)

    def click(self, label, sub):
        top, path = assembly_path(self.by_label[label], sub)
        Gui.Selection.addSelection(self.doc.Name, top.Name, path)
        events()

    def test_step_assembly_define_calibrate_edit_calibrate_again(self):
        for label in ("EndEffector", "PlatformBall1", "Rail6"):
            self.assertIn(label, self.by_label)  # the assembly's names survive STEP
        # 1. The three planes, clicked.
        from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
        planes_panel = PickPlanesPanel(self.doc)
        Gui.Control.showDialog(planes_panel)
        events()
        for name in plane_face_names(self.by_label["EndEffector"], self.twin.mTb):
            self.click("EndEffector", name)
        self.assertIsNotNone(planes_panel.frame, planes_panel.status_label.text())
        self.assertTrue(planes_panel.accept())
        events()
        # 2. The six links, clicked: ball, ball, rail.
        Gui.runCommand("ThreePlanes_DefineRobot")
        events()
        form = shown_form()
        for i in range(1, 7):
            self.click(f"PlatformBall{i}", "Face1")
            self.click(f"CarriageBall{i}", "Face1")
            self.click(f"Rail{i}", cylinder_face(self.by_label[f"Rail{i}"]))
        status = form.findChild(QtGui.QLabel, "status").text()
        self.assertIn("The six links define the robot", status)
        self.assertEqual(cut_widgets(form), [])
        save_panel(form, "robot-step-define.png")
        task_button("OK").click()
        events()
        self.assertFalse(Gui.Control.activeDialog())
        robot, = kinds.find(self.doc, "ThreePlanes::Robot")
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        save_view("robot-step-3d-view.png")

        # 3. Import the campaign into a new session whose nominal is the Robot.
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel
        importer = ImportPointsPanel(self.doc)
        Gui.Control.showDialog(importer)
        events()
        choice = importer.nominal_choice
        self.assertEqual(choice.choice(), ("robot", robot.Name))  # offered first
        self.assertEqual([choice.combo.itemText(k) for k in range(choice.combo.count())],
                         [robot.Label, "Default robot"])
        importer.set_points([os.path.join(self.folder, "points.csv")])
        importer.set_motors(os.path.join(self.folder, "motors.csv"))
        events()
        self.assertIn("Ready to import", importer.status_label.text())
        self.assertEqual(cut_widgets(importer.form), [])
        save_panel(importer.form, "robot-step-import.png")
        self.assertTrue(importer.accept())
        events()
        session, = kinds.find(self.doc, "ThreePlanes::Session")
        self.assertIs(session.Robot, robot)
        self.assertEqual(session.NominalSource, f"Robot: {robot.Label}")

        first = self.calibrate()
        nominal_1 = json.loads(first.NominalJson)
        np.testing.assert_allclose(np.array([k["P"] for k in nominal_1["links"]]),
                                   self.twin.nominal.P, atol=STEP_MM)

        # 4. The CAD changes: platform ball 2 moves 1 mm (in the platform part's frame, {p}).
        step = np.array([0.48, -0.6, 0.64])
        ball = self.by_label["PlatformBall2"]
        ball.Placement.Base = ball.Placement.Base + FreeCAD.Vector(*step)
        self.doc.recompute()
        second = self.calibrate()
        nominal_2 = json.loads(second.NominalJson)
        moved = np.array([k["P"] for k in nominal_2["links"]]) - \
            np.array([k["P"] for k in nominal_1["links"]])
        np.testing.assert_allclose(moved[1], step, atol=STEP_MM)
        np.testing.assert_allclose(np.delete(moved, 1, axis=0), 0.0, atol=1e-12)
        self.assertEqual(session.NominalJson, second.NominalJson)

    def calibrate(self):
        from ThreePlanesWorkbench.gui.panel_calibrate import CalibratePanel
        panel = CalibratePanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.run_button.click()
        self.assertTrue(wait_until(lambda: not panel.is_running(), timeout=60))
        events()
        self.assertIsNotNone(panel.outcome, panel.status_label.text())
        self.assertTrue(panel.accept())
        events()
        return panel.created


if __name__ == "__main__":
    unittest.main()
