"""GUI commands of the workbench (FreeCAD command pattern: GetResources/Activated/IsActive).

Each command is enabled only when it makes sense: a document is open, no other
task panel is shown, and what it works on exists (a solid to pick faces on,
measurements to calibrate, overlays to toggle). Each command imports its panel
when activated, late on purpose: the workbench imports this module when it
loads, and the panels bring the engine, motion and report layers with them.
"""

import FreeCAD
import FreeCADGui

import ThreePlanesWorkbench
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import calibration_sessions
from ThreePlanesWorkbench.document.calibration_sessions import threeplanes_objects
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.overlay_toggle import overlay_views, toggle_overlays


def _free_to_start():
    """A document is open and no task panel is showing."""
    return FreeCAD.ActiveDocument is not None and not FreeCADGui.Control.activeDialog()


def _has_solid(doc):
    for obj in doc.Objects:
        shape = getattr(obj, "Shape", None)
        if shape is not None and not shape.isNull() and shape.Faces and obj.Visibility:
            return True
    return False


class _Command:
    name = ""
    icon_name = ""
    menu_text = ""
    tool_tip = ""
    status_tip = ""
    accel = ""

    def GetResources(self):
        resources = {"Pixmap": icon(self.icon_name), "MenuText": self.menu_text,
                     "ToolTip": self.tool_tip, "StatusTip": self.status_tip or self.tool_tip}
        if self.accel:
            resources["Accel"] = self.accel
        return resources


class PickPlanesCommand(_Command):
    icon_name = "ThreePlanes_PickPlanes"
    menu_text = "Pick the three planes"
    tool_tip = ("Pick the alpha, beta and gamma faces of the end-effector on the model; "
                "the nominal platform frame is drawn as you pick")
    status_tip = "Click three planar faces of the end-effector: alpha, then beta, then gamma"

    def Activated(self):
        from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel  # late: see above
        doc = FreeCAD.ActiveDocument
        existing = threeplanes_objects(doc, "Planes")  # re-pick rather than add a second one
        FreeCADGui.Control.showDialog(PickPlanesPanel(doc, existing[0] if existing else None))

    def IsActive(self):
        return _free_to_start() and _has_solid(FreeCAD.ActiveDocument)


class DefineRobotCommand(_Command):
    icon_name = "ThreePlanes_DefineRobot"
    menu_text = "Define the robot"
    tool_tip = ("Bind the nominal robot to the CAD model: pick each link's platform joint, "
                "carriage joint and track (or fill them from the naming convention); the "
                "nominal follows when the model changes")
    status_tip = "Pick the joints and tracks of the six links on the model"

    def Activated(self):
        from ThreePlanesWorkbench.gui.panel_robot_definition import DefineRobotPanel  # late
        doc = FreeCAD.ActiveDocument
        robots = threeplanes_objects(doc, "Robot")
        chosen = [o for o in FreeCADGui.Selection.getSelection(doc.Name) if o in robots]
        # Edit the selected Robot, else the document's first one, else define a new one.
        robot = (chosen or robots or [None])[0]
        FreeCADGui.Control.showDialog(DefineRobotPanel(doc, robot))

    def IsActive(self):
        return _free_to_start() and bool(threeplanes_objects(FreeCAD.ActiveDocument, "Planes"))


class ImportPointsCommand(_Command):
    icon_name = "ThreePlanes_ImportPoints"
    menu_text = "Import probe points..."
    tool_tip = ("Import CMM probe points (CSV, DMIS, QIF: one file or a session folder), "
                "map the CMM's labels to alpha, beta and gamma, and preview the planes")
    status_tip = "Import the probe points of the measured poses into the document"

    def Activated(self):
        from ThreePlanesWorkbench.gui.panel_import import ImportPointsPanel  # late: see above
        FreeCADGui.Control.showDialog(ImportPointsPanel(FreeCAD.ActiveDocument))

    def IsActive(self):
        return _free_to_start()


class DriveRobotCommand(_Command):
    icon_name = "ThreePlanes_DriveRobot"
    menu_text = "Drive the robot..."
    tool_tip = ("Connect to the robot's controller (or the simulator), jog, home, stop, "
                "and run the measurement session pose by pose")
    status_tip = "Drive the robot and run the measurement session"

    def Activated(self):
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel  # late: see above
        FreeCADGui.Control.showDialog(DriveRobotPanel(FreeCAD.ActiveDocument))

    def IsActive(self):
        return _free_to_start()


class CalibrateCommand(_Command):
    icon_name = "ThreePlanes_Calibrate"
    menu_text = "Calibrate..."
    tool_tip = ("Identify the robot's 60 geometric parameters from the measured poses "
                "(our method or the paper's) and show Table I, Table II and the error plots")
    status_tip = "Calibrate the robot from the session's measurements"

    def Activated(self):
        from ThreePlanesWorkbench.gui.panel_calibrate import CalibratePanel  # late: see above
        FreeCADGui.Control.showDialog(CalibratePanel(FreeCAD.ActiveDocument))

    def IsActive(self):
        if not _free_to_start():
            return False
        return calibration_sessions.can_calibrate(FreeCAD.ActiveDocument)


def chosen_result(doc):
    """The Result selected in the tree, else the document's latest one (None: no Result)."""
    results = threeplanes_objects(doc, "Result")
    chosen = [o for o in FreeCADGui.Selection.getSelection(doc.Name) if o in results]
    return (chosen or results[-1:] or [None])[0]


def choose_export_folder(result):
    """Ask for the folder an export goes to ("" when cancelled); tests replace this."""
    from PySide import QtGui  # late: the workbench loads without Qt dialogs
    return QtGui.QFileDialog.getExistingDirectory(
        FreeCADGui.getMainWindow(), f"Export {result.Label}: parameters JSON and report")


class ExportResultCommand(_Command):
    icon_name = "ThreePlanes_ExportResult"
    menu_text = "Export the result..."
    tool_tip = ("Write the selected Result (else the latest) into a folder: parameters.json "
                "(the SPEC's schema, for the controller, ik and Drive the robot) and "
                "report.html with Table I, Table II and the figures")
    status_tip = "Export the calibrated parameters and the report"

    def Activated(self):
        # late: matplotlib
        from ThreePlanesWorkbench.document.result_report_data import result_report_data
        from ThreePlanesWorkbench.usecases.result_export import export_result
        from ThreePlanesWorkbench.gui.stale_result import confirm_stale  # late: Qt dialogs
        from PySide import QtGui
        doc = FreeCAD.ActiveDocument
        result = chosen_result(doc)
        if not confirm_stale(result, "Export"):
            return
        folder = choose_export_folder(result)
        if not folder:
            return
        try:
            parameters, report = export_result(result.ParametersJson,
                                               result_report_data(result), folder)
        except InputError as exc:
            QtGui.QMessageBox.critical(FreeCADGui.getMainWindow(), "Export refused",
                                       f"{result.Label} was not exported: {exc}")
            return
        text = f"{result.Label} exported: {parameters} and {report}"
        FreeCAD.Console.PrintMessage(text + "\n")
        FreeCADGui.getMainWindow().statusBar().showMessage(text, 15000)

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and bool(
            threeplanes_objects(FreeCAD.ActiveDocument, "Result"))


class ShowResultsCommand(_Command):
    icon_name = "ThreePlanes_ShowResults"
    menu_text = "Show results"
    tool_tip = ("Open the selected Result (else the latest) in a document tab: Table I with "
                "units and identified - nominal, Table II, the figures (enlarge, save as PNG) "
                "and what the poses determine, with the poses that would help")
    status_tip = "Show a calibration's tables, figures and identifiability report"

    def Activated(self):
        from ThreePlanesWorkbench.gui.results_tabs import show_result  # late: matplotlib
        show_result(chosen_result(FreeCAD.ActiveDocument))

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and bool(
            threeplanes_objects(FreeCAD.ActiveDocument, "Result"))


class VerifyCommand(_Command):
    icon_name = "ThreePlanes_Verify"
    menu_text = "Verify the calibration..."
    tool_tip = ("The paper's verification: the desired poses driven with the nominal and with "
                "a Result, both runs measured; Table II before/after kept as a Verification")
    status_tip = "Verify a Result with fresh poses driven with each model"

    def Activated(self):
        from ThreePlanesWorkbench.gui.panel_verify import VerifyPanel  # late: see above
        doc = FreeCAD.ActiveDocument
        FreeCADGui.Control.showDialog(VerifyPanel(doc, chosen_result(doc)))

    def IsActive(self):
        return _free_to_start() and bool(threeplanes_objects(FreeCAD.ActiveDocument, "Result"))


class ToggleOverlaysCommand(_Command):
    icon_name = "ThreePlanes_ToggleOverlays"
    menu_text = "Show/hide frame overlays"
    tool_tip = ("Hide the ThreePlanes overlays shown (frame triads and probe points), and show "
                "exactly those again at the next use (kept when the document is saved); each "
                "can also be toggled from the tree with Space")
    status_tip = "Toggle the nominal and measured frame triads in the 3D view"

    def Activated(self):
        toggle_overlays(FreeCAD.ActiveDocument)

    def IsActive(self):
        doc = FreeCAD.ActiveDocument
        return doc is not None and bool(overlay_views(doc))


class PreferencesCommand(_Command):
    icon_name = "ThreePlanes_Preferences"
    menu_text = "Preferences..."
    tool_tip = "Units shown, triad size, exaggeration, serial and CMM import defaults"
    status_tip = "Open the ThreePlanes preferences page"

    def Activated(self):
        FreeCADGui.showPreferences(preferences.PAGE_GROUP, 0)

    def IsActive(self):
        return True


class AboutCommand(_Command):
    icon_name = "ThreePlanesWorkbench"
    menu_text = "About ThreePlanes"
    tool_tip = "Version of the ThreePlanes Workbench and where its files live"

    def Activated(self):
        FreeCAD.Console.PrintMessage(
            f"ThreePlanes Workbench {ThreePlanesWorkbench.__version__} "
            f"({ThreePlanesWorkbench.ROOT_DIR})\n")

    def IsActive(self):
        return True


#: command name -> command object, in menu order
COMMANDS = {
    "ThreePlanes_PickPlanes": PickPlanesCommand(),
    "ThreePlanes_DefineRobot": DefineRobotCommand(),
    "ThreePlanes_ImportPoints": ImportPointsCommand(),
    "ThreePlanes_DriveRobot": DriveRobotCommand(),
    "ThreePlanes_Calibrate": CalibrateCommand(),
    "ThreePlanes_ShowResults": ShowResultsCommand(),
    "ThreePlanes_Verify": VerifyCommand(),
    "ThreePlanes_ExportResult": ExportResultCommand(),
    "ThreePlanes_ToggleOverlays": ToggleOverlaysCommand(),
    "ThreePlanes_Preferences": PreferencesCommand(),
    "ThreePlanes_About": AboutCommand(),
}
TOOLBAR = ["ThreePlanes_PickPlanes", "ThreePlanes_DefineRobot", "ThreePlanes_ImportPoints", "ThreePlanes_DriveRobot",
           "ThreePlanes_Calibrate", "ThreePlanes_ShowResults", "ThreePlanes_Verify", "ThreePlanes_ExportResult",
           "ThreePlanes_ToggleOverlays"]
MENU = TOOLBAR + ["Separator", "ThreePlanes_Preferences", "ThreePlanes_About"]


def register_all():
    for name, command in COMMANDS.items():
        FreeCADGui.addCommand(name, command)
