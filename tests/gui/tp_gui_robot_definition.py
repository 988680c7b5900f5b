"""Define the robot panel: picking on a robot of primitives, the gate, checks next to each
link, the Coin drawing, the naming convention, at the default panel width."""
import os
import shutil
import sys
import tempfile
import unittest

import FreeCAD
import FreeCADGui as Gui
import numpy as np

import ThreePlanesWorkbench
from ThreePlanesWorkbench.document import cad_nominal, kinds, make_planes, make_session
from ThreePlanesWorkbench.document.robot_object import robot_nominal
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from PySide import QtGui
from tpgui_helpers import (cut_widgets, default_task_width, events, save_panel, save_view,
                           set_task_dock_width, shown_form, task_button, task_view)

# The document tests' robot of primitives (balls at the joints, cylinders for the rails).
sys.path.insert(0, os.path.join(ThreePlanesWorkbench.ROOT_DIR, "tests", "document"))
from tp_robotfixtures import (EXACT_MM, build_primitive_robot, cylinder_face,
                              planes_on)


class TestDefineRobotPanel(unittest.TestCase):
    maxDiff = None

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument("TpDefineRobot")
        self.objects = build_primitive_robot(self.doc, default_nominal())
        self.planes = planes_on(self.doc, self.objects["EndEffector"])
        Gui.SendMsgToActiveView("ViewFit")
        self.panel = None

    def tearDown(self):
        if Gui.Control.activeDialog() and self.panel is not None:
            self.panel.reject()
        events()
        FreeCAD.closeDocument(self.doc.Name)

    def open_panel(self, robot=None):
        from ThreePlanesWorkbench.gui.panel_robot_definition import DefineRobotPanel
        self.panel = DefineRobotPanel(self.doc, robot)
        Gui.Control.showDialog(self.panel)
        events()
        return self.panel

    def click(self, part, label, sub):
        """A click in the 3D view: the top-level assembly and the path to the element."""
        Gui.Selection.addSelection(self.doc.Name, "Robot", f"{part}.{self.objects[label].Name}."
                                   f"{sub}")
        events()

    def pick_link(self, i, rail=None):
        rail = rail or i
        self.click("Platform", f"PlatformBall{i}", "Face1")
        self.click("Base", f"CarriageBall{i}", "Face1")
        self.click("Base", f"Rail{rail}", cylinder_face(self.objects[f"Rail{rail}"]))

    def test_picking_the_six_links_with_a_wrong_track_then_its_fix(self):
        panel = self.open_panel()
        self.assertEqual((panel.link, panel.active), (1, "platform"))
        # A rail's flat cap is no joint centre: the gate refuses it and the status says why.
        self.click("Base", "Rail1", "Face2")
        self.assertIsNone(panel.picks[0].platform)
        self.assertGreaterEqual(panel.gate.rejected, 1)
        self.assertIn("Rail1.Face2 is a plane face, not a sphere", panel.gate.last_refusal)
        # said at once, under the status line, not only at the next pick
        self.assertTrue(panel.refusal_label.isVisible())
        self.assertIn("Refused: Rail1.Face2 is a plane face, not a sphere",
                      panel.refusal_label.text())
        self.assertEqual(cut_widgets(panel.form), [])
        save_panel(panel.form, "robot-definition-refused.png")
        # A ball's face is no track either.
        self.click("Platform", "PlatformBall1", "Face1")
        self.assertEqual(panel.active, "carriage")
        self.assertFalse(panel.refusal_label.isVisible())  # a feature taken: it goes
        self.click("Base", "CarriageBall1", "Face1")
        self.click("Base", "CarriageBall2", "Face1")
        self.assertEqual(panel.active, "track")
        self.assertIsNone(panel.picks[0].track)
        self.assertIn("CarriageBall2.Face1 is a sphere face, not a cylinder",
                      panel.gate.last_refusal)
        self.click("Base", "Rail1", cylinder_face(self.objects["Rail1"]))
        self.assertEqual(panel.link, 2)  # link 1 done: on to link 2
        self.assertEqual(panel.link_checks[0].text(), "features picked")
        for i in (2, 3, 4, 5, 6):
            self.pick_link(i, rail=4 if i == 3 else None)  # link 3 on link 4's rail
        # The check stands next to link 3, in red, as soon as link 3 is read.
        self.assertIn("the carriage joint is", panel.link_checks[2].text())
        self.assertIn("off its track's line", panel.link_checks[2].text())
        self.assertIn("b00000", panel.link_checks[2].styleSheet())
        self.assertTrue(all(panel.link_checks[k].text() == "features picked"
                            for k in (0, 1, 3, 4, 5)), [c.text() for c in panel.link_checks])
        self.assertIn("Link 3 fails a check", panel.status_label.text())
        self.assertFalse(panel.accept())  # OK refused while a check fails
        panel.link_radios[2].setChecked(True)
        events()
        self.assertEqual(panel.edit_box.title(), "Link 3")
        self.assertEqual(panel.fields["track"].text(), "Face1 of Rail4")
        self.assertEqual(cut_widgets(panel.form), [])
        save_panel(panel.form, "robot-definition-panel-check.png")
        panel.clear_slot("track")
        self.assertEqual(panel.active, "track")
        self.click("Base", "Rail3", cylinder_face(self.objects["Rail3"]))
        self.assertIn("condition number at home 1.5", panel.status_label.text())
        self.assertTrue(all(c.text() == "ok: l = 95.000 mm"
                            for c in panel.link_checks), [c.text() for c in panel.link_checks])
        # The values of the link edited, in {p}: the default robot's link 3.
        values = panel.values_label.text()
        p3 = default_nominal().P[2]
        self.assertIn("P " + "".join(f"{c:7.2f}" for c in p3), values)
        self.assertIn("stroke -40.000..40.000", values)
        self.assertIn("|P-B| 95.0000", values)
        self.assertIn("u   0.000  0.000  1.000", values)
        # Each row of numbers fits the label's width: none wraps.
        label = panel.values_label
        widest = max(label.fontMetrics().horizontalAdvance(line) for line in values.split("\n"))
        self.assertLessEqual(widest, label.contentsRect().width())
        # The drawing: six links over the model, link 3 highlighted (thick, orange).
        graph = Gui.activeDocument().activeView().getSceneGraph()
        self.assertGreaterEqual(graph.findChild(panel.overlay.switch.node), 0)
        self.assertEqual(len(panel.drawing.sketches), 6)
        self.assertTrue(all(s.stroke_ends is not None for s in panel.drawing.sketches))
        np.testing.assert_allclose(panel.drawing.sketches[2].direction,
                                   self.objects["Base"].getGlobalPlacement().Rotation.multVec(
                                       FreeCAD.Vector(0, 0, 1)), atol=1e-12)
        self.assertEqual(cut_widgets(panel.form), [])
        save_panel(panel.form, "robot-definition-panel.png")
        area = task_view(panel.form)
        area.verticalScrollBar().setValue(area.verticalScrollBar().maximum())
        save_panel(panel.form, "robot-definition-panel-values.png")
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        save_view("robot-definition-3d-view.png")
        self.assertTrue(panel.accept())
        events()
        robot, = kinds.find(self.doc, "ThreePlanes::Robot")
        self.assertIs(panel.created, robot)
        self.assertLess(graph.findChild(panel.drawing.node), 0)  # the panel's drawing is gone
        read = robot_nominal(robot)
        np.testing.assert_allclose(read.to_vector(), default_nominal().to_vector(), atol=EXACT_MM)
        # FreeCAD keeps a pick through the assembly as the element of the object itself.
        self.assertEqual((robot.Link3Track[0].Label, robot.Link3Track[1]),
                         ("Rail3", [cylinder_face(self.objects["Rail3"])]))
        # Double-click opens it again with its features; Cancel closes it as it was.
        self.assertTrue(robot.ViewObject.Proxy.doubleClicked(robot.ViewObject))
        events()
        form = shown_form()
        self.assertEqual(form.findChild(QtGui.QLineEdit, "fieldTrack").text(), "Face1 of Rail1")
        self.assertEqual(form.findChild(QtGui.QLabel, "linkCheck6").text(), "ok: l = 95.000 mm")
        task_button("Cancel").click()
        events()
        self.assertFalse(Gui.Control.activeDialog())
        self.assertEqual(len(kinds.find(self.doc, "ThreePlanes::Robot")), 1)
        # Saved and reopened in the GUI: the Robot draws its links and opens its panel again.
        folder = tempfile.mkdtemp(prefix="tp-gui-robot-")
        self.addCleanup(shutil.rmtree, folder)
        path = os.path.join(folder, "robot.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        events()
        robot, = kinds.find(self.doc, "ThreePlanes::Robot")
        proxy = robot.ViewObject.Proxy
        self.assertEqual(type(proxy).__name__, "RobotViewProvider")
        proxy.refresh()
        self.assertEqual(len(proxy._drawing.sketches), 6)
        self.assertTrue(all(s.state == "ok" for s in proxy._drawing.sketches))
        self.assertTrue(proxy.doubleClicked(robot.ViewObject))
        events()
        self.assertEqual(shown_form().findChild(QtGui.QLabel, "linkCheck3").text(),
                         "ok: l = 95.000 mm")
        task_button("Cancel").click()
        events()


class TestDefineRobotByConvention(unittest.TestCase):
    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument("TpRobotConvention")
        from ThreePlanesWorkbench.document import demo_model
        twin = make_twin(seed=3)
        self.built = demo_model.build_robot(self.doc, twin.nominal, dTb=twin.mTb)
        ee, faces = self.built["end_effector"], self.built["faces"]
        self.planes = make_planes.make_planes(self.doc, *[(ee, faces[n])
                                                          for n in ("alpha", "beta", "gamma")])
        Gui.SendMsgToActiveView("ViewFit")

    def tearDown(self):
        if Gui.Control.activeDialog():
            task_button("Cancel").click()
        events()
        FreeCAD.closeDocument(self.doc.Name)

    def test_fill_from_the_naming_convention(self):
        Gui.runCommand("ThreePlanes_DefineRobot")
        events()
        form = shown_form()
        form.findChild(QtGui.QPushButton, "fillButton").click()
        events()
        checks = [form.findChild(QtGui.QLabel, f"linkCheck{i}").text() for i in range(1, 7)]
        self.assertTrue(all(c == "ok: l = 95.000 mm" for c in checks), checks)
        self.assertEqual(form.findChild(QtGui.QLineEdit, "fieldTrack").text(), "T1")
        self.assertEqual(form.findChild(QtGui.QComboBox, "lengthFrom").currentText(),
                         "Link solid or line")
        save_panel(form, "robot-definition-convention.png")
        self.assertEqual(cut_widgets(form), [])
        task_button("OK").click()
        events()
        self.assertFalse(Gui.Control.activeDialog())
        robot, = kinds.find(self.doc, "ThreePlanes::Robot")
        np.testing.assert_allclose(
            robot_nominal(robot).to_vector(),
            cad_nominal.read_nominal_from_cad(self.planes, self.built["robot"]).to_vector(),
            atol=EXACT_MM)


if __name__ == "__main__":
    unittest.main()


class TestRobotAsTheDrivingModel(unittest.TestCase):
    """Drive the robot computes its moves with the Robot bound to the CAD model."""

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument("TpRobotDrive")
        self.objects = build_primitive_robot(self.doc, default_nominal())
        planes = planes_on(self.doc, self.objects["EndEffector"])
        from ThreePlanesWorkbench.document import make_robot
        from tp_robotfixtures import ball_picks
        self.robot = make_robot.make_robot(self.doc, planes, ball_picks(self.objects))
        self.panel = None

    def tearDown(self):
        if self.panel is not None and Gui.Control.activeDialog():
            self.panel.reject()
        events()
        FreeCAD.closeDocument(self.doc.Name)

    def open_panel(self):
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel
        self.panel = DriveRobotPanel(self.doc)
        Gui.Control.showDialog(self.panel)
        events()
        return self.panel

    def test_the_robot_is_offered_first_and_followed(self):
        panel = self.open_panel()
        choice = panel.nominal_choice
        self.assertEqual(choice.choice(), ("robot", self.robot.Name))
        self.assertEqual([choice.combo.itemText(k) for k in range(choice.combo.count())],
                         [self.robot.Label, "Default robot"])
        self.assertTrue(choice.combo.isEnabled())
        np.testing.assert_allclose(panel.nominal().to_vector(), default_nominal().to_vector(),
                                   atol=EXACT_MM)
        self.assertEqual(cut_widgets(panel.form), [])
        save_panel(panel.form, "robot-panel-model-choice.png")
        # The CAD changes: the next move is computed with the moved joint.
        ball = self.objects["PlatformBall5"]
        ball.Placement.Base = ball.Placement.Base + FreeCAD.Vector(0, 0, 1)
        self.doc.recompute()
        moved = panel.nominal().P - default_nominal().P
        np.testing.assert_allclose(moved[4], [0, 0, 1], atol=EXACT_MM)
        choice.combo.setCurrentIndex(choice.combo.findData("default:"))
        np.testing.assert_allclose(panel.nominal().P, default_nominal().P, atol=0)

    def test_a_session_made_from_the_robot_decides(self):
        session = make_session.make_session(self.doc, None, robot=self.robot)
        panel = self.open_panel()
        choice = panel.nominal_choice
        self.assertEqual(choice.choice(), ("session", session.Name))
        self.assertEqual(choice.combo.currentText(), session.Label)
        self.assertFalse(choice.combo.isEnabled())
        ball = self.objects["CarriageBall2"]
        ball.Placement.Base = ball.Placement.Base + FreeCAD.Vector(0, 0, 1)  # along track 2
        self.doc.recompute()
        moved = panel.nominal().B - default_nominal().B
        np.testing.assert_allclose(moved[1], [0, 0, 1], atol=EXACT_MM)
        self.assertEqual(cut_widgets(panel.form), [])
