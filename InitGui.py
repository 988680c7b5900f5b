# ThreePlanes Workbench: GUI registration. Thin: the workbench lives in
# ThreePlanesWorkbench.gui.workbench; __file__ is undefined here (FreeCAD 0.20).
import FreeCADGui


class ThreePlanesWorkbench(FreeCADGui.Workbench):
    import ThreePlanesWorkbench as _package
    MenuText = "ThreePlanes"
    ToolTip = "Calibrate a parallel robot with a CMM by the three-planes method"
    Icon = _package.resource_path("icons", "ThreePlanesWorkbench.svg")
    del _package

    def Initialize(self):
        from ThreePlanesWorkbench.gui import workbench
        workbench.initialize(self)

    def Activated(self):
        from ThreePlanesWorkbench.gui import workbench
        workbench.activated(self)

    def Deactivated(self):
        pass

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(ThreePlanesWorkbench())
