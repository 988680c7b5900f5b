"""Picking panels closed without OK or Cancel (``Gui.Control.closeDialog()``, as another
command or workbench does) leave no selection observer, gate or preview behind.

FreeCAD cannot list selection observers, so the test asks what they would do: a
later selection does not reach the closed panel, an edge (which both panels' gates
refuse) is selected again, the preview's node is gone from the view's scene graph,
and panels opened afterwards pick and refuse as they should.
"""
import unittest

import FreeCAD
import FreeCADGui as Gui

from tpgui_helpers import default_task_width, events, save_task_dock, set_task_dock_width


class TestPickingPanelClosed(unittest.TestCase):

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument("TpPanelClose")
        self.box = self.doc.addObject("Part::Box", "EndEffector")
        self.box.Length, self.box.Width, self.box.Height = 40, 30, 20
        self.doc.recompute()
        Gui.SendMsgToActiveView("ViewFit")
        self.scene = Gui.getDocument(self.doc.Name).activeView().getSceneGraph()

    def tearDown(self):
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        events()
        Gui.Selection.clearSelection()
        FreeCAD.closeDocument(self.doc.Name)

    def pick(self, sub):
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(self.doc.Name, self.box.Name, sub)
        events()
        return [s for sel in Gui.Selection.getSelectionEx() for s in sel.SubElementNames]

    def open(self, kind):
        if kind == "planes":
            from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
            panel = PickPlanesPanel(self.doc)
        else:
            from ThreePlanesWorkbench.gui.panel_robot_definition import DefineRobotPanel
            panel = DefineRobotPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        return panel

    def spy(self, panel):
        """The selections that reach ``panel``'s observer from now on (the panel's own
        handler still runs)."""
        seen = []
        own = panel.addSelection

        def add_selection(doc_name, obj_name, sub, pnt=None):
            seen.append(sub)
            return own(doc_name, obj_name, sub, pnt)
        panel.addSelection = add_selection  # FreeCAD looks the method up at each call
        return seen

    def close_without_buttons(self, kind):
        """Open a ``kind`` panel, check it observes and gates, close it with closeDialog;
        returns the closed panel, the selections it saw and its preview's node."""
        children = self.scene.getNumChildren()
        panel = self.open(kind)
        seen = self.spy(panel)
        self.assertEqual(self.pick("Edge1"), [])  # refused by the open panel's gate
        self.assertEqual(seen, [])
        rejected = panel.gate.rejected
        self.assertGreaterEqual(rejected, 1)
        node = panel.overlay.switch.node
        self.assertEqual(self.scene.getNumChildren(), children + 1)
        self.assertGreaterEqual(self.scene.findChild(node), 0)
        Gui.Control.closeDialog()
        events()
        self.assertFalse(Gui.Control.activeDialog())
        # The preview is gone from the scene graph; no gate refuses the edge any more; the
        # observer hears nothing.
        self.assertEqual(self.scene.findChild(node), -1)
        self.assertEqual(self.scene.getNumChildren(), children)
        self.assertEqual(self.pick("Edge1"), ["Edge1"])
        self.assertEqual(self.pick("Face1"), ["Face1"])
        self.assertEqual(panel.gate.rejected, rejected)
        self.assertEqual(seen, [])
        return panel

    def test_pick_planes_closed_by_close_dialog(self):
        old = self.close_without_buttons("planes")
        self.assertIsNone(old.slots["alpha"])  # Face1 picked after the close: not taken
        # A new panel picks and refuses as the first did, its preview drawn.
        children = self.scene.getNumChildren()
        panel = self.open("planes")
        self.assertEqual(self.pick("Edge2"), [])
        self.assertEqual(panel.gate.rejected, 1)
        self.pick("Face1")
        self.pick("Face3")
        self.pick("Face5")
        self.assertEqual([panel.slots[n][1] for n in ("alpha", "beta", "gamma")],
                         ["Face1", "Face3", "Face5"])
        self.assertEqual(self.scene.getNumChildren(), children + 1)
        save_task_dock("panel-close-planes-reopened.png")
        panel.reject()
        events()
        self.assertEqual(self.scene.getNumChildren(), children)

    def test_define_robot_closed_by_close_dialog(self):
        self.close_without_buttons("robot")
        panel = self.open("robot")
        self.assertEqual(self.pick("Edge1"), [])
        self.assertEqual(panel.gate.rejected, 1)
        panel.reject()
        events()
        self.assertEqual(self.pick("Edge1"), ["Edge1"])

    def test_panels_closed_in_turn_and_another_command_opens(self):
        """Closed without buttons over and over, by turns: every later form loads and
        picks (a stale handler would raise on a deleted widget, a traceback in the log)."""
        for kind in ("planes", "robot") * 4:
            self.close_without_buttons(kind)
        Gui.runCommand("ThreePlanes_ImportPoints")
        events()
        self.assertTrue(Gui.Control.activeDialog())
        Gui.Control.closeDialog()
        events()
        panel = self.open("planes")
        self.pick("Face2")
        self.assertEqual(panel.slots["alpha"][1], "Face2")
        panel.reject()


if __name__ == "__main__":
    unittest.main()
