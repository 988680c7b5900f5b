"""The widgets of the Drive the robot panel, laid out for FreeCAD's default Combo View.

Rows short enough for 264 px (about 190 px inside a group box): no row needs
more, long texts wrap, labels are short and their tooltips say the rest; the
status line sits under STOP. :func:`build_form` sets the widgets as
attributes of the panel (``panel.stop_button``, ``panel.journal_edit``, ...)
and connects them to its methods.
"""

from PySide import QtCore, QtGui

from ThreePlanesWorkbench.engine import planning
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.robot_cmm import CmmBox
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.nominal_choice import NominalChoice

LINKS = 6
DEFAULT_PLAN_COUNT = 21
#: Texts of the criterion choices, in the order of planning.CRITERIA ("I", "D").
CRITERION_LABELS = ("I-optimal", "D-optimal")


def row_button(text):
    """A button for a row of several: a tool button as wide as its text needs, sharing the
    row (push buttons are at least 80 px in Qt's styles: three would not fit 264 px)."""
    button = QtGui.QToolButton()
    button.setText(text)
    button.setToolButtonStyle(QtCore.Qt.ToolButtonTextOnly)
    button.setSizePolicy(QtGui.QSizePolicy.Expanding, QtGui.QSizePolicy.Fixed)
    return button


def build_form(panel):
    """The widgets, in rows short enough for FreeCAD's default Combo View (264 px wide:
    about 190 px inside a group box): no row needs more, long texts wrap, labels are
    short and their tooltips say the rest."""
    panel.form = QtGui.QWidget()
    panel.form.setWindowTitle("Drive the robot")
    panel.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_DriveRobot")))
    layout = QtGui.QVBoxLayout(panel.form)
    layout.setContentsMargins(0, 0, 0, 0)  # the task box has margins of its own
    fm = panel.form.fontMetrics()

    panel.stop_button = QtGui.QPushButton("STOP")
    panel.stop_button.setToolTip("Stop the robot now (feed hold); always available")
    panel.stop_button.setStyleSheet("QPushButton { background: #d01010; color: white; "
                                   "font-weight: bold; font-size: 15px; padding: 6px; }")
    panel.stop_button.clicked.connect(panel.stop)
    layout.addWidget(panel.stop_button)
    # Under STOP: what happened is seen without scrolling down a narrow, tall panel.
    panel.status_label = QtGui.QLabel()
    panel.status_label.setObjectName("status")
    panel.status_label.setWordWrap(True)
    panel.status_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
    panel.status_label.setMinimumHeight(3 * fm.lineSpacing())
    panel.status_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
    layout.addWidget(panel.status_label)

    box = QtGui.QGroupBox("Controller")
    grid = QtGui.QGridLayout(box)
    panel.port_combo = QtGui.QComboBox()
    panel.port_combo.setEditable(True)
    panel.port_combo.setToolTip("Port: serial device or pyserial URL, or the simulator")
    # long URLs must not widen the panel beyond the task view
    panel.port_combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
    panel.port_combo.setMinimumContentsLength(10)
    # a chosen entry shows from its start (the field would scroll to its end)
    panel.port_combo.currentIndexChanged.connect(
        lambda _index: panel.port_combo.lineEdit().setCursorPosition(0))
    refresh = QtGui.QToolButton()
    refresh.setText("\u21bb")
    refresh.setToolTip("List the serial ports again")
    refresh.clicked.connect(panel.refresh_ports)
    panel.dialect_combo = QtGui.QComboBox()
    panel.dialect_combo.addItems(list(preferences.DIALECTS))
    panel.dialect_combo.setCurrentText(preferences.dialect())
    panel.dialect_combo.setToolTip("The controller's command language: grbl or PI GCS")
    panel.origin_edit = QtGui.QLineEdit()
    panel.origin_edit.setPlaceholderText("X,Y,Z,A,B,C or here")
    panel.origin_edit.setToolTip(
        "grbl controller that homes: the machine position (mm) of h = 0 of each link, "
        "X,Y,Z,A,B,C, or 'here' with the robot at its home pose. Empty: machine zero is "
        "h = 0 (a controller that does not home). Read at Connect; a session's journal "
        "keeps it for resume.")
    origin_label = QtGui.QLabel("Origin")
    origin_label.setToolTip(panel.origin_edit.toolTip())
    panel.connect_button = QtGui.QPushButton("Connect")
    panel.connect_button.clicked.connect(panel.connect)
    panel.disconnect_button = QtGui.QPushButton("Disconnect")
    panel.disconnect_button.clicked.connect(panel.disconnect)
    panel.state_label = QtGui.QLabel("disconnected")
    panel.state_label.setObjectName("state")
    panel.state_label.setWordWrap(True)
    panel.state_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
    panel.state_button = QtGui.QToolButton()
    panel.state_button.setText("?")
    panel.state_button.setToolTip("Ask the controller for its state and position")
    panel.state_button.clicked.connect(panel.read_state)
    # the port on a row of its own: the field gets the whole width for its name
    grid.addWidget(panel.port_combo, 0, 0, 1, 2)
    grid.addWidget(refresh, 0, 2)
    grid.addWidget(QtGui.QLabel("Dialect"), 1, 0)
    grid.addWidget(panel.dialect_combo, 1, 1, 1, 2)
    grid.addWidget(origin_label, 2, 0)
    grid.addWidget(panel.origin_edit, 2, 1, 1, 2)
    connection = QtGui.QHBoxLayout()
    for w in (panel.connect_button, panel.disconnect_button):
        connection.addWidget(w)
    grid.addLayout(connection, 3, 0, 1, 3)
    grid.addWidget(QtGui.QLabel("State"), 4, 0)
    grid.addWidget(panel.state_label, 4, 1)
    grid.addWidget(panel.state_button, 4, 2)
    # The model the moves are computed with: the document session's, else the one chosen.
    panel.nominal_choice = NominalChoice(panel.doc, session=panel.doc_session,
                                         offer_results=True)
    nominal_label = QtGui.QLabel("Model")
    nominal_label.setToolTip("The model the moves are computed with: the document's "
                             "session's nominal or one of its calibrated Results (to verify "
                             "it), else a Robot bound to the CAD model, the default robot or a "
                             "JSON file")
    # the choice on a row of its own under its label: a Robot's name gets the width
    grid.addWidget(nominal_label, 5, 0, 1, 3)
    grid.addWidget(panel.nominal_choice.combo, 6, 0, 1, 2)
    grid.addWidget(panel.nominal_choice.button, 6, 2)
    grid.setColumnStretch(1, 1)
    layout.addWidget(box)

    position = QtGui.QGroupBox("Motor displacements h (mm)")
    position.setToolTip("Read back from the controller after each move, stop or fault")
    pos_grid = QtGui.QGridLayout(position)
    panel.position_labels = []
    for i in range(LINKS):  # two links a row: h1 h2 / h3 h4 / h5 h6
        label = QtGui.QLabel("-")
        label.setAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
        label.setMinimumWidth(fm.horizontalAdvance("-40.000") + 4)
        pos_grid.addWidget(QtGui.QLabel(f"h{i + 1}"), i // 2, 2 * (i % 2))
        pos_grid.addWidget(label, i // 2, 2 * (i % 2) + 1)
        panel.position_labels.append(label)
    pos_grid.setColumnStretch(1, 1)
    pos_grid.setColumnStretch(3, 1)
    layout.addWidget(position)

    jog = QtGui.QGroupBox("Jog one axis")
    jog_grid = QtGui.QGridLayout(jog)
    panel.axis_combo = QtGui.QComboBox()
    panel.axis_combo.addItems([f"link {i + 1}" for i in range(LINKS)])
    panel.axis_combo.setToolTip("The link to move")
    panel.step_spin = QtGui.QDoubleSpinBox()
    panel.step_spin.setRange(0.001, 40.0)
    panel.step_spin.setDecimals(3)
    panel.step_spin.setValue(1.0)
    panel.step_spin.setSuffix(" mm")
    panel.step_spin.setToolTip("Step of one jog")
    panel.step_spin.setSizePolicy(QtGui.QSizePolicy.Expanding, QtGui.QSizePolicy.Fixed)
    panel.jog_minus = row_button("\u2212")
    panel.jog_plus = row_button("+")
    panel.jog_minus.setToolTip("Move the link down by the step")
    panel.jog_plus.setToolTip("Move the link up by the step")
    panel.jog_minus.clicked.connect(lambda: panel.jog(-1.0))
    panel.jog_plus.clicked.connect(lambda: panel.jog(+1.0))
    panel.home_button = row_button("Home")
    panel.home_button.setToolTip("Run the controller's homing cycle (h = 0)")
    panel.home_button.clicked.connect(panel.home)
    jog_grid.addWidget(panel.axis_combo, 0, 0)
    jog_grid.addWidget(panel.step_spin, 0, 1, 1, 2)
    for column, w in enumerate((panel.jog_minus, panel.jog_plus, panel.home_button)):
        jog_grid.addWidget(w, 1, column)
    layout.addWidget(jog)

    panel.cmm = CmmBox(panel)
    layout.addWidget(panel.cmm.box)

    run = QtGui.QGroupBox("Measurement session")
    run_layout = QtGui.QVBoxLayout(run)
    panel.poses_edit = QtGui.QLineEdit()
    panel.poses_edit.setPlaceholderText("poses CSV")
    panel.poses_edit.setToolTip("The planned poses (CSV: pose,x,y,z,phi,theta,psi); "
                               "Plan poses fills it in")
    poses_button = QtGui.QToolButton()
    poses_button.setText("...")
    poses_button.setToolTip("Choose the planned poses CSV")
    poses_button.clicked.connect(panel.choose_poses)
    panel.poses_button = poses_button
    panel.journal_edit = QtGui.QLineEdit(panel.default_journal())
    panel.journal_edit.setToolTip("Session journal: every pose is on disk before the next "
                                 "move. Run asks before resuming one that exists.")
    journal_button = QtGui.QToolButton()
    journal_button.setText("...")
    journal_button.setToolTip("Choose the journal file (a new one, or one to resume)")
    journal_button.clicked.connect(panel.choose_journal)
    panel.journal_button = journal_button
    for edit in (panel.poses_edit, panel.journal_edit):
        # a narrow field shows a few characters of a path: its tooltip shows it all
        def show_path(text, edit=edit, tip=edit.toolTip()):
            edit.setToolTip(f"{text}\n\n{tip}" if text else tip)
        edit.textChanged.connect(show_path)
        show_path(edit.text())
    panel.run_button = row_button("Run")
    panel.run_button.setToolTip("Run the session: drive to each pose, measure, record")
    panel.run_button.clicked.connect(panel.run_session)
    panel.pause_button = row_button("Pause")
    panel.pause_button.setToolTip("Pause after the pose in progress")
    panel.pause_button.clicked.connect(panel.pause)
    panel.resume_button = row_button("Resume")
    panel.resume_button.setToolTip("Reconnect and go on from the pose that stopped")
    panel.resume_button.clicked.connect(panel.resume)
    panel.points_button = QtGui.QPushButton("Points of this pose...")
    panel.points_button.setToolTip("The CMM's probe points file of the pose reached")
    panel.points_button.clicked.connect(panel.choose_points)
    panel.import_button = QtGui.QPushButton("Add poses to document")
    panel.import_button.setToolTip("Add the recorded poses to the document's session "
                                  "(asks before replacing its measurements)")
    panel.import_button.clicked.connect(panel.import_recorded)
    panel.progress = QtGui.QProgressBar()
    panel.progress.setRange(0, 1000)

    def file_row(text, edit, button):
        row = QtGui.QHBoxLayout()
        row.addWidget(QtGui.QLabel(text))
        row.addWidget(edit, 1)
        row.addWidget(button)
        return row
    run_layout.addLayout(file_row("Poses", panel.poses_edit, poses_button))
    run_layout.addLayout(build_plan_grid(panel))
    run_layout.addLayout(file_row("Journal", panel.journal_edit, journal_button))
    buttons = QtGui.QHBoxLayout()
    for w in (panel.run_button, panel.pause_button, panel.resume_button):
        buttons.addWidget(w)
    run_layout.addLayout(buttons)
    run_layout.addWidget(panel.progress)
    run_layout.addWidget(panel.points_button)
    run_layout.addWidget(panel.import_button)
    layout.addWidget(run)
    layout.addStretch(1)

def build_plan_grid(panel):
    """The planner's inputs: count and criterion, one limit a row, the Plan button."""
    def spin(key, low, high, decimals, suffix, tip):
        widget = QtGui.QDoubleSpinBox()
        widget.setRange(low, high)
        widget.setDecimals(decimals)
        widget.setSuffix(suffix)
        widget.setValue(preferences.get(key))
        widget.setToolTip(tip)
        return widget
    # The ranges are those planning.WorkspaceLimits accepts (rotation below 90 deg,
    # condition >= 1); both limits 0 is refused by it, in the status line.
    panel.translation_spin = spin("PlanTranslation", 0.0, 500.0, 2, " mm",
                                 "Translation limit: each of x, y, z of a planned pose "
                                 "within +- this")
    panel.rotation_spin = spin("PlanRotation", 0.0, 89.99, 2, " deg",
                              "Rotation limit: each of phi, theta, psi of a planned pose "
                              "within +- this")
    panel.condition_spin = spin("PlanMaxCondition", 1.0, 1000.0, 2, "",
                               "Singularity margin: largest condition number (kappa) of the "
                               "scaled inverse Jacobian at a planned pose (the default robot "
                               "has 1.6 at home, about 2 at +-8 mm/+-4 deg)")
    panel.criterion_combo = QtGui.QComboBox()
    for criterion, text in zip(planning.CRITERIA, CRITERION_LABELS):
        panel.criterion_combo.addItem(text, criterion)
    panel.criterion_combo.setCurrentIndex(
        panel.criterion_combo.findData(preferences.plan_criterion()))
    panel.criterion_combo.setToolTip(
        "I: least average predicted pose error over random poses within the limits, "
        "exchanged from the D_s design; D: D_s-optimal on the robot's parameters")
    panel.plan_count_spin = QtGui.QSpinBox()
    panel.plan_count_spin.setRange(2, 200)
    panel.plan_count_spin.setValue(DEFAULT_PLAN_COUNT)
    panel.plan_count_spin.setSuffix(" poses")
    panel.plan_count_spin.setToolTip("Poses of the plan, home included")
    panel.plan_button = QtGui.QPushButton("Plan poses")
    panel.plan_button.setToolTip(
        "Choose the poses that make the calibration most accurate (engine planner, "
        "within these limits and the strokes); writes the poses CSV next to the journal")
    panel.plan_button.clicked.connect(lambda: panel.plan_poses())
    for w in (panel.plan_count_spin, panel.translation_spin, panel.rotation_spin,
              panel.condition_spin):
        # may be narrower than their largest value (500.00 mm) needs: the row shares
        # the task view's width
        w.setSizePolicy(QtGui.QSizePolicy.Expanding, QtGui.QSizePolicy.Fixed)
    grid = QtGui.QGridLayout()
    grid.addWidget(panel.plan_count_spin, 0, 0)
    grid.addWidget(panel.criterion_combo, 0, 1)
    for row, (text, widget) in enumerate((("Translation \u00b1", panel.translation_spin),
                                          ("Rotation \u00b1", panel.rotation_spin),
                                          ("Condition \u2264", panel.condition_spin)), 1):
        label = QtGui.QLabel(text)
        label.setToolTip(widget.toolTip())
        grid.addWidget(label, row, 0)
        grid.addWidget(widget, row, 1)
    grid.addWidget(panel.plan_button, 4, 0, 1, 2)
    return grid

