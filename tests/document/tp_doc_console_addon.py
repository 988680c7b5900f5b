"""The package in FreeCAD's console: installed addon on the path, engine usable, no GUI pulled in."""
import os
import sys
import unittest

import FreeCAD


class TestThreePlanesInstalledInConsole(unittest.TestCase):
    def test_addon_folder_is_on_freecad_path(self):
        import ThreePlanesWorkbench
        mod_dir = os.path.join(FreeCAD.getUserAppDataDir(), "Mod", "ThreePlanes")
        self.assertTrue(os.path.isdir(mod_dir), mod_dir)
        self.assertEqual(os.path.realpath(mod_dir), os.path.realpath(ThreePlanesWorkbench.ROOT_DIR))

    def test_console_mode_has_no_gui(self):
        self.assertFalse(FreeCAD.GuiUp)
        import ThreePlanesWorkbench.engine.robot.params
        self.assertNotIn("ThreePlanesWorkbench.gui", sys.modules)
