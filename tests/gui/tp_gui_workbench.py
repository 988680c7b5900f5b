"""The workbench in FreeCAD's GUI under Xvfb: listed with its icon, activates, screenshots."""
import os
import unittest

import FreeCAD
import FreeCADGui as Gui
from PySide import QtGui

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
        doc = FreeCAD.newDocument("TpWorkbench")
        doc.addObject("Part::Box", "EndEffector")
        doc.recompute()
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        Gui.updateGui()
        view_png = os.path.join(SHOTS, "workbench-3d-view.png")
        window_png = os.path.join(SHOTS, "workbench-main-window.png")
        view.saveImage(view_png, 800, 600, "White")
        Gui.getMainWindow().grab().save(window_png)
        for path in (view_png, window_png):
            self.assertGreater(os.path.getsize(path), 1000, path)
        FreeCAD.closeDocument(doc.Name)

    def test_the_task_dock_is_found_and_its_default_width_is_this_versions(self):
        """The narrow-panel tests check the panels at DEFAULT_TASK_WIDTHS' width for the
        running FreeCAD: the width Qt gives the dock holding the task view on a fresh
        profile, the largest size hint of it and of the docks tabbed with it (0.20's
        Combo View alone, 1.0's Tasks with Model), with no task dialog open."""
        from tpgui_helpers import default_task_width, task_dock
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        dock = task_dock()
        expected = {0: "Combo View"}.get(int(FreeCAD.Version()[0]), "Tasks")
        self.assertEqual(dock.objectName(), expected)
        tabbed = [dock, *Gui.getMainWindow().tabifiedDockWidgets(dock)]
        self.assertEqual(max(d.sizeHint().width() for d in tabbed), default_task_width())


class TestCommandsAndPreferences(unittest.TestCase):
    """Every command has an SVG icon, a tooltip and status text, and is enabled only when it can act."""

    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")

    def test_every_command_has_an_svg_icon_tooltip_and_status_text(self):
        from ThreePlanesWorkbench.gui import commands
        for name, command in commands.COMMANDS.items():
            self.assertIn(name, Gui.listCommands())
            resources = command.GetResources()
            self.assertTrue(resources["Pixmap"].endswith(".svg"), name)
            self.assertTrue(os.path.isfile(resources["Pixmap"]), resources["Pixmap"])
            self.assertGreater(len(resources["ToolTip"]), 20, name)
            self.assertTrue(resources["StatusTip"], name)
            with open(resources["Pixmap"]) as svg:
                self.assertIn("<svg", svg.read())
        self.assertEqual(len(commands.TOOLBAR), 9)

    def test_commands_are_enabled_only_when_they_make_sense(self):
        from ThreePlanesWorkbench.gui import commands
        for name in list(FreeCAD.listDocuments()):
            FreeCAD.closeDocument(name)
        Gui.updateGui()
        c = commands.COMMANDS
        # No document: nothing to pick, import into, drive or calibrate.
        for name in ("ThreePlanes_PickPlanes", "ThreePlanes_DefineRobot",
                     "ThreePlanes_ImportPoints", "ThreePlanes_DriveRobot", "ThreePlanes_Calibrate",
                     "ThreePlanes_ToggleOverlays", "ThreePlanes_Verify",
                     "ThreePlanes_ExportResult", "ThreePlanes_ShowResults"):
            self.assertFalse(c[name].IsActive(), name)
        self.assertTrue(c["ThreePlanes_Preferences"].IsActive())
        doc = FreeCAD.newDocument("TpCommands")
        try:
            self.assertFalse(c["ThreePlanes_PickPlanes"].IsActive())  # no solid yet
            self.assertTrue(c["ThreePlanes_ImportPoints"].IsActive())
            self.assertFalse(c["ThreePlanes_Calibrate"].IsActive())  # nothing measured
            doc.addObject("Part::Box", "Box")
            doc.recompute()
            self.assertTrue(c["ThreePlanes_PickPlanes"].IsActive())
            self.assertFalse(c["ThreePlanes_DefineRobot"].IsActive())  # no Planes object yet
            # While a task panel is open, no other command starts.
            from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
            panel = PickPlanesPanel(doc)
            Gui.Control.showDialog(panel)
            QtGui.QApplication.processEvents()
            self.assertFalse(c["ThreePlanes_PickPlanes"].IsActive())
            self.assertFalse(c["ThreePlanes_ImportPoints"].IsActive())
            panel.reject()
            QtGui.QApplication.processEvents()
            self.assertTrue(c["ThreePlanes_ImportPoints"].IsActive())
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_preferences_page_is_registered_and_its_defaults_match(self):
        import xml.etree.ElementTree as ET
        from ThreePlanesWorkbench.gui import preferences
        tree = ET.parse(preferences.PAGE_UI)
        entries = {}
        for widget in tree.iter("widget"):
            props = {p.get("name"): p for p in widget.findall("property")}
            if "prefEntry" not in props:
                continue
            key = props["prefEntry"].find("cstring").text
            self.assertEqual(props["prefPath"].find("cstring").text, "Mod/ThreePlanes")
            value = props.get("value") or props.get("text")
            entries[key] = None if value is None else list(value)[0].text
        self.assertEqual(set(entries), set(preferences.DEFAULTS))
        for key, text in entries.items():
            default = preferences.DEFAULTS[key]
            if isinstance(default, float):
                self.assertAlmostEqual(float(text), default, msg=key)
            elif isinstance(default, str):
                self.assertEqual(text or "", default, key)
            elif text is not None:  # spin boxes; combo boxes default to index 0
                self.assertEqual(int(text), default, key)
        # Stored values come back typed; the page's widgets load from the same place.
        old = preferences.get("TriadSize")
        preferences.put("TriadSize", 35.5)
        self.assertEqual(preferences.get("TriadSize"), 35.5)
        self.assertEqual(FreeCAD.ParamGet(preferences.PARAM_PATH).GetFloat("TriadSize"), 35.5)
        preferences.put("TriadSize", old)
        from PySide import QtCore
        # Open Edit > Preferences on our page, screenshot it and close it.
        shots = []

        def grab_and_close():
            for widget in QtGui.QApplication.topLevelWidgets():
                if widget.isVisible() and isinstance(widget, QtGui.QDialog):
                    path = os.path.join(SHOTS, "preferences-page.png")
                    widget.grab().save(path)
                    shots.append(path)
                    widget.reject()
        QtCore.QTimer.singleShot(1500, grab_and_close)
        Gui.showPreferences(preferences.PAGE_GROUP, 0)
        self.assertEqual(len(shots), 1)
