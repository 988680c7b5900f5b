"""What the workbench shows: its toolbar and menu, built from the registered commands."""

import FreeCAD

from ThreePlanesWorkbench.gui import commands


def initialize(workbench):
    """Register the commands and lay out the toolbar and menu (called once)."""
    commands.register_all()
    workbench.appendToolbar("ThreePlanes", commands.TOOLBAR)
    workbench.appendMenu("&ThreePlanes", commands.MENU)


def activated(workbench):
    FreeCAD.Console.PrintLog("ThreePlanes workbench activated\n")



