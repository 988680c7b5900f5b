"""What the workbench shows: its toolbar, menu and preferences page, built from the commands."""

import FreeCAD

from ThreePlanesWorkbench.gui import commands, preferences


def initialize(workbench):
    """Register the commands, lay out the toolbar and menu, add the preferences page (once)."""
    commands.register_all()
    workbench.appendToolbar("ThreePlanes", commands.TOOLBAR)
    workbench.appendMenu("&ThreePlanes", commands.MENU)
    preferences.register_page()


def activated(workbench):
    FreeCAD.Console.PrintLog("ThreePlanes workbench activated\n")
