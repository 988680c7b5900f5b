"""GUI commands of the workbench (FreeCAD command pattern: GetResources/Activated/IsActive)."""

import FreeCAD
import FreeCADGui

import ThreePlanesWorkbench
from ThreePlanesWorkbench import resource_path


class AboutCommand:
    """Shows the version and where the product contract lives."""

    def GetResources(self):
        return {"Pixmap": resource_path("icons", "ThreePlanesWorkbench.svg"),
                "MenuText": "About ThreePlanes",
                "ToolTip": "Version of the ThreePlanes Workbench and where its files live"}

    def Activated(self):
        FreeCAD.Console.PrintMessage(
            f"ThreePlanes Workbench {ThreePlanesWorkbench.__version__} "
            f"({ThreePlanesWorkbench.ROOT_DIR})\n")

    def IsActive(self):
        return True


#: command name -> command object, in menu order
COMMANDS = {"ThreePlanes_About": AboutCommand()}
TOOLBAR = []
MENU = ["ThreePlanes_About"]


def register_all():
    for name, command in COMMANDS.items():
        FreeCADGui.addCommand(name, command)
