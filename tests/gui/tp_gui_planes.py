"""Pick-planes panel: the gate, the slots, live validation and the frame drawn as you pick."""
import unittest

import FreeCAD
import FreeCADGui as Gui
import numpy as np

from tpgui_helpers import (cut_widgets, default_task_width, events, save_panel, save_view,
                           set_task_dock_width)


class TestPickPlanesPanel(unittest.TestCase):
    maxDiff = None  # the lists of cut widgets are read in full

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        # the task dock's default width on this FreeCAD version: the panel must fit it
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument("TpPlanes")
        self.box = self.doc.addObject("Part::Box", "EndEffector")
        self.box.Length, self.box.Width, self.box.Height = 40, 30, 20
        self.box.Placement.Base = FreeCAD.Vector(5, -3, 2)
        self.cyl = self.doc.addObject("Part::Cylinder", "Shaft")
        self.cyl.Placement.Base = FreeCAD.Vector(60, 0, 0)
        self.doc.recompute()
        Gui.SendMsgToActiveView("ViewFit")
        from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
        self.panel = PickPlanesPanel(self.doc)
        Gui.Control.showDialog(self.panel)
        events()

    def tearDown(self):
        if Gui.Control.activeDialog():
            self.panel.reject()
        events()
        FreeCAD.closeDocument(self.doc.Name)

    def pick(self, obj, sub):
        Gui.Selection.addSelection(self.doc.Name, obj.Name, sub)
        events()

    def test_gate_refuses_edges_and_curved_faces(self):
        self.pick(self.box, "Edge1")
        # Said at once, not only at the next pick.
        self.assertTrue(self.panel.refusal_label.isVisible())
        self.assertEqual(self.panel.refusal_label.text(),
                         "Refused: EndEffector.Edge1 is not a planar face. Pick a planar "
                         "face for alpha.")
        self.assertEqual(self.panel.status_label.text(), "Pick alpha, beta, gamma.")
        self.assertEqual(cut_widgets(self.panel.form), [])
        save_panel(self.panel.form, "planes-panel-refused.png")
        self.pick(self.cyl, "Face1")  # the cylinder's lateral face
        self.assertIn("Shaft.Face1 is not a planar face", self.panel.refusal_label.text())
        self.assertIsNone(self.panel.slots["alpha"])
        self.assertEqual(self.panel.fields["alpha"].text(), "")
        self.assertGreaterEqual(self.panel.gate.rejected, 2)
        self.pick(self.cyl, "Face2")  # its flat top is a plane and is admitted
        self.assertEqual(self.panel.slots["alpha"], (self.cyl, "Face2"))
        self.assertFalse(self.panel.refusal_label.isVisible())  # a face picked: the refusal goes
        self.assertEqual(self.panel.status_label.text(), "Pick beta, gamma.")

    def test_three_faces_give_the_frame_of_the_corner(self):
        # Face6 top (+z) = alpha, Face2 (+x) = beta, Face4 (+y) = gamma.
        for sub in ("Face6", "Face2", "Face4"):
            self.pick(self.box, sub)
        self.assertEqual([self.panel.slots[n][1] for n in ("alpha", "beta", "gamma")],
                         ["Face6", "Face2", "Face4"])
        self.assertIn("define the platform frame", self.panel.status_label.text())
        self.assertIn("Condition number 1.00", self.panel.angles_label.text())
        # Closed form (SPEC 1): Z = n_alpha = +z, X = n_beta x n_alpha = x cross z = -y,
        # Y = Z x X = +x; origin the corner (x0+L, y0+W, z0+H). Exact up to rounding.
        expected = np.array([[0, 1, 0, 45], [-1, 0, 0, 27], [0, 0, 1, 22], [0, 0, 0, 1.0]])
        np.testing.assert_allclose(self.panel.frame, expected, atol=1e-9)
        np.testing.assert_allclose(self.panel.triad.transform, expected, atol=1e-9)
        # The triad hangs in the view's scene graph while the panel is open.
        graph = Gui.activeDocument().activeView().getSceneGraph()
        self.assertGreaterEqual(graph.findChild(self.panel.overlay.switch.node), 0)
        self.assertEqual(self.panel.overlay.switch.node.getNumChildren(), 4)  # 3 normals + triad
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        save_view("planes-3d-view-frame.png")
        # Every field shows its whole "FaceN of EndEffector", every button its text.
        self.assertEqual(cut_widgets(self.panel.form), [])
        self.assertEqual(self.panel.fields["beta"].text(), "Face2 of EndEffector")
        save_panel(self.panel.form, "planes-panel.png")
        self.panel.reject()
        events()
        self.assertLess(graph.findChild(self.panel.overlay.switch.node)
                        if self.panel.overlay else -1, 0)

    def test_parallel_faces_are_refused_with_the_angles(self):
        for sub in ("Face6", "Face5", "Face4"):
            self.pick(self.box, sub)
        self.assertIsNone(self.panel.frame)
        self.assertIn("nearly parallel", self.panel.status_label.text())
        # Re-pick beta: the frame appears.
        self.panel.clear_slot("beta")
        self.assertEqual(self.panel.active, "beta")
        self.pick(self.box, "Face1")
        self.assertIsNotNone(self.panel.frame)

    def test_oblique_planes_warn_about_conditioning(self):
        # A flat frustum: its top (+y) and two of its sides slope by atan(1/4) = 14 deg, so
        # the normals (0,1,0), (1,4,0)/sqrt17, (0,4,1)/sqrt17 have condition number 12.0.
        wedge = self.doc.addObject("Part::Wedge", "Frustum")
        wedge.Xmin, wedge.Xmax, wedge.Ymin, wedge.Ymax, wedge.Zmin, wedge.Zmax = 0, 10, 0, 1, 0, 10
        wedge.X2min, wedge.X2max, wedge.Z2min, wedge.Z2max = 4, 6, 4, 6
        wedge.Placement.Base = FreeCAD.Vector(0, 60, 0)
        self.doc.recompute()
        from ThreePlanesWorkbench.document.geometry import outward_plane, solid_face
        wanted = {"alpha": (0, 1, 0), "beta": (1, 4, 0), "gamma": (0, 4, 1)}
        for name, direction in wanted.items():
            direction = np.array(direction) / np.linalg.norm(direction)
            sub = next(f"Face{i + 1}" for i in range(len(wedge.Shape.Faces))
                       if np.allclose(outward_plane(*solid_face(wedge, f"Face{i + 1}"))[1],
                                      direction, atol=1e-9))
            self.pick(wedge, sub)
        self.assertIsNotNone(self.panel.frame)
        self.assertIn("Condition number 12.04", self.panel.angles_label.text())
        self.assertIn("Warning", self.panel.status_label.text())
        self.assertIn("amplifies probe noise", self.panel.status_label.text())
        self.assertEqual(cut_widgets(self.panel.form), [])
        save_panel(self.panel.form, "planes-panel-warning.png")
