"""The widgets of the Drive the robot panel: its form, ``resources/ui/drive_robot.ui``.

Rows short enough for 264 px (about 190 px inside a group box): no row needs
more, long texts wrap, labels are short and their tooltips say the rest; the
status line sits under STOP. :func:`build_form` loads the form with
``FreeCADGui.PySideUic.loadUi`` (as Draft's task panels do), sets its widgets
as attributes of the panel (``panel.stop_button``, ``panel.journal_edit``,
...), fills in what comes from the preferences and the document, puts in the
CMM box (``gui.robot_cmm``) and connects the widgets to the panel's methods.
"""

from PySide import QtCore, QtGui

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.plan import planning
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.robot_cmm import CmmBox
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.nominal_choice import NominalChoice

#: Texts of the criterion choices, in the order of planning.CRITERIA ("I", "D").
CRITERION_LABELS = ("I-optimal", "D-optimal")


def build_form(panel):
    """Load the form and give ``panel`` its widgets, set up and connected."""
    panel.form = load_form("drive_robot")
    panel.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_DriveRobot")))
    fm = panel.form.fontMetrics()

    find = finder(panel.form)

    panel.stop_button = find(QtGui.QPushButton, "stopButton")
    panel.stop_button.clicked.connect(panel.stop)
    panel.status_label = find(QtGui.QLabel, "status")
    panel.status_label.setMinimumHeight(3 * fm.lineSpacing())

    panel.port_combo = find(QtGui.QComboBox, "portCombo")
    # a chosen entry shows from its start (the field would scroll to its end)
    panel.port_combo.currentIndexChanged.connect(
        lambda _index: panel.port_combo.lineEdit().setCursorPosition(0))
    find(QtGui.QToolButton, "refreshButton").clicked.connect(panel.refresh_ports)
    panel.dialect_combo = find(QtGui.QComboBox, "dialectCombo")
    panel.dialect_combo.addItems(list(preferences.DIALECTS))
    panel.dialect_combo.setCurrentText(preferences.dialect())
    panel.origin_edit = find(QtGui.QLineEdit, "originEdit")
    find(QtGui.QLabel, "originLabel").setToolTip(panel.origin_edit.toolTip())
    panel.connect_button = find(QtGui.QPushButton, "connectButton")
    panel.connect_button.clicked.connect(panel.connect)
    panel.disconnect_button = find(QtGui.QPushButton, "disconnectButton")
    panel.disconnect_button.clicked.connect(panel.disconnect)
    panel.state_label = find(QtGui.QLabel, "state")
    panel.state_button = find(QtGui.QToolButton, "stateButton")
    panel.state_button.clicked.connect(panel.read_state)
    # The model the moves are computed with: the document session's, else the one chosen.
    panel.nominal_choice = NominalChoice(panel.doc, session=panel.doc_session,
                                         offer_results=True,
                                         combo=find(QtGui.QComboBox, "nominalChoice"),
                                         button=find(QtGui.QToolButton, "nominalButton"))

    panel.position_labels = [find(QtGui.QLabel, f"position{i + 1}") for i in range(LINKS)]
    for label in panel.position_labels:
        label.setMinimumWidth(fm.horizontalAdvance("-40.000") + 4)

    panel.axis_combo = find(QtGui.QComboBox, "axisCombo")
    panel.axis_combo.addItems([f"link {i + 1}" for i in range(LINKS)])
    panel.step_spin = find(QtGui.QDoubleSpinBox, "stepSpin")
    panel.jog_minus = find(QtGui.QToolButton, "jogMinus")
    panel.jog_plus = find(QtGui.QToolButton, "jogPlus")
    panel.jog_minus.clicked.connect(lambda: panel.jog(-1.0))
    panel.jog_plus.clicked.connect(lambda: panel.jog(+1.0))
    panel.home_button = find(QtGui.QToolButton, "homeButton")
    panel.home_button.clicked.connect(panel.home)

    panel.cmm = CmmBox(panel)  # its own form (robot_cmm.ui), in after the jog box
    layout = panel.form.layout()
    layout.insertWidget(layout.indexOf(find(QtGui.QGroupBox, "jogBox")) + 1, panel.cmm.box)
    # Tab goes through the CMM box where it stands, not after the last button.
    previous = panel.home_button
    for widget in panel.cmm.box.children():
        # isWidgetType asks the object, not its wrapper: a stale wrapper (gui/forms.py) can
        # name a QWidget where a layout now stands, and focusPolicy() on it would crash.
        if (isinstance(widget, QtGui.QWidget) and widget.isWidgetType()
                and widget.focusPolicy() & QtCore.Qt.TabFocus):
            QtGui.QWidget.setTabOrder(previous, widget)
            previous = widget

    panel.poses_edit = find(QtGui.QLineEdit, "posesEdit")
    panel.poses_button = find(QtGui.QToolButton, "posesButton")
    panel.poses_button.clicked.connect(panel.choose_poses)
    panel.journal_edit = find(QtGui.QLineEdit, "journalEdit")
    panel.journal_edit.setText(panel.default_journal())
    panel.journal_button = find(QtGui.QToolButton, "journalButton")
    panel.journal_button.clicked.connect(panel.choose_journal)
    for edit in (panel.poses_edit, panel.journal_edit):
        # a narrow field shows a few characters of a path: its tooltip shows it all
        def show_path(text, edit=edit, tip=edit.toolTip()):
            edit.setToolTip(f"{text}\n\n{tip}" if text else tip)
        edit.textChanged.connect(show_path)
        show_path(edit.text())
    _set_up_plan(panel, find)
    panel.run_button = find(QtGui.QToolButton, "runButton")
    panel.run_button.clicked.connect(panel.run_session)
    panel.pause_button = find(QtGui.QToolButton, "pauseButton")
    panel.pause_button.clicked.connect(panel.pause)
    panel.resume_button = find(QtGui.QToolButton, "resumeButton")
    panel.resume_button.clicked.connect(panel.resume)
    panel.progress = find(QtGui.QProgressBar, "progress")
    panel.points_button = find(QtGui.QPushButton, "pointsButton")
    panel.points_button.clicked.connect(panel.choose_points)
    panel.import_button = find(QtGui.QPushButton, "importButton")
    panel.import_button.clicked.connect(panel.import_recorded)


def _set_up_plan(panel, find):
    """The planner's inputs: the limits' start values from the preferences, the criteria,
    the labels' tooltips (their fields'), the Plan button."""
    for attribute, name, key in (("translation_spin", "translationSpin", "PlanTranslation"),
                                 ("rotation_spin", "rotationSpin", "PlanRotation"),
                                 ("condition_spin", "conditionSpin", "PlanMaxCondition")):
        spin = find(QtGui.QDoubleSpinBox, name)
        spin.setValue(preferences.get(key))
        setattr(panel, attribute, spin)
        label = find(QtGui.QLabel, name.replace("Spin", "Label"))
        label.setToolTip(spin.toolTip())
    panel.criterion_combo = find(QtGui.QComboBox, "criterionCombo")
    for criterion, text in zip(planning.CRITERIA, CRITERION_LABELS):
        panel.criterion_combo.addItem(text, criterion)
    panel.criterion_combo.setCurrentIndex(
        panel.criterion_combo.findData(preferences.plan_criterion()))
    panel.plan_count_spin = find(QtGui.QSpinBox, "planCountSpin")
    panel.plan_button = find(QtGui.QPushButton, "planButton")
    panel.plan_button.clicked.connect(lambda: panel.plan_poses())
