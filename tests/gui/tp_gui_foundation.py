"""The workbench in FreeCAD's GUI under Xvfb: listed with its icon, activates, screenshots."""
import os
import unittest

import FreeCAD
import FreeCADGui as Gui

SHOTS = os.environ.get("TP_SCREENSHOTS", os.path.abspath("build/screenshots"))


class TestThreePlanesWorkbenchGui(unittest.TestCase):
    def test_workbench_is_listed_with_its_icon_and_activates(self):
        workbenches = Gui.listWorkbenches()
        self.assertIn("ThreePlanesWorkbench", workbenches)
        wb = workbenches["ThreePlanesWorkbench"]
        self.assertTrue(wb.Icon.endswith("ThreePlanesWorkbench.svg"))
        self.assertTrue(os.path.isfile(wb.Icon), wb.Icon)
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertEqual(Gui.activeWorkbench().name(), "ThreePlanesWorkbench")
        for name in ("ThreePlanes_About",):
            self.assertIn(name, Gui.listCommands())
        os.makedirs(SHOTS, exist_ok=True)
        doc = FreeCAD.newDocument("TpFoundation")
        doc.addObject("Part::Box", "EndEffector")
        doc.recompute()
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        Gui.updateGui()
        view_png = os.path.join(SHOTS, "foundation-3d-view.png")
        window_png = os.path.join(SHOTS, "foundation-main-window.png")
        view.saveImage(view_png, 800, 600, "White")
        Gui.getMainWindow().grab().save(window_png)
        for path in (view_png, window_png):
            self.assertGreater(os.path.getsize(path), 1000, path)
        FreeCAD.closeDocument(doc.Name)
