# ThreePlanes Workbench: GUI registration. Thin: the workbench lives in
# ThreePlanesWorkbench.gui.workbench; __file__ is undefined here (FreeCAD 0.20).
import FreeCADGui

from ThreePlanesWorkbench.gui import view_hook

# Objects made or opened before the workbench is first activated get their view
# providers too (the document layer asks the GUI through this hook).
view_hook.install()


class ThreePlanesWorkbench(FreeCADGui.Workbench):
    import ThreePlanesWorkbench as _package
    MenuText = "ThreePlanes"
    ToolTip = "Calibrate a parallel robot with a CMM by the three-planes method"
    Icon = _package.resource_path("icons", "ThreePlanesWorkbench.svg")
    del _package

    def Initialize(self):
        # Late on purpose, as FreeCAD's workbenches do: loaded when first chosen.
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
