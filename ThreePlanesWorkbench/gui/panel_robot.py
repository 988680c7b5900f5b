"""Task panel: drive the robot, and run the measurement session pose by pose.

Every exchange with the controller runs in one worker thread (a ``QThread``
working off a queue of jobs), so the GUI never freezes and the serial link
has one reader. The motion layer does the work: ``open_controller``,
``MotionLimits`` (every move is checked against the strokes before it is
sent), ``Journal``/``MeasurementSession`` (each recorded pose is on disk
before the next move).

Stop is always enabled and bypasses the queue: for grbl it writes the
real-time feed hold ``!`` at once (the worker's wait then sees the hold and
finishes the stop); other dialects get their stop command. A fault stops the
robot and pauses the session; Resume reconnects and goes on where it stopped.

Probe points of each pose come from the digital twin when the simulator is
used, else the panel pauses and asks for the CMM's file of that pose. The
motor displacements and the controller's state shown are those read back
after each pose and after any stop or fault.

The journal is per document (:func:`default_journal_path`). Run with a
journal that exists asks: resume it (its own plan) or start a new journal;
a plan never goes into the poses file of a journal that exists.

The panel fits FreeCAD's default Combo View width (264 px): rows are short
(labels with tooltips), the status line is under STOP.

"Plan poses" asks the engine's planner (``engine.planning.plan_poses``) for K
poses within the workspace limits of its fields (translation mm, rotation deg,
maximum condition number, as ``plan --translation/--rotation/--max-condition``)
and the nominal's strokes, by its criterion (I or D, ``plan --criterion``), on
the same worker thread (the planner takes seconds), and writes them as the SPEC
poses CSV next to the journal. The fields start from the workbench preferences
and store what was planned with.
"""

import json
import os
import queue
import re
import time

import FreeCADGui
import numpy as np
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.engine import planning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.gui import preferences, session_data
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.panel_planes import ERROR_STYLE, OK_STYLE, WARN_STYLE

SIMULATOR_URL = "tpsim://threeplanes-gui?time_factor=0.05"
SIMULATOR_LABEL = "Simulator (digital twin)"
LINKS = 6
HOME_TIMEOUT_S = 120.0
#: Seconds between two updates of the h readouts during a move (the controller is
#: polled faster; a readout per poll would flood the GUI thread with repaints).
POSITION_REFRESH_S = 0.1
DEFAULT_PLAN_COUNT = 21
#: Seed of the planner's random candidates: the same panel inputs give the same plan.
PLAN_SEED = 0
ARCMIN_PER_RAD = 60.0 * 180.0 / np.pi
#: Texts of the criterion choices, in the order of planning.CRITERIA ("I", "D").
CRITERION_LABELS = ("I-optimal", "D-optimal")
#: Folder (in FreeCAD's user data folder) of the journals of documents never saved.
SESSIONS_FOLDER = os.path.join("ThreePlanes", "sessions")
#: The journal used with each open document in this FreeCAD run (by document Uid): the
#: next panel on the same document starts from it, so that it can be resumed.
_journal_of_document = {}


def plan_path_of(journal):
    """The poses CSV planned for ``journal``: next to it, named after it."""
    return os.path.splitext(journal)[0] + "-poses.csv"


def free_journal_path(path):
    """A journal path next to ``path`` that is free, as is its plan file: ``<stem>-2.jsonl``,
    ``-3``, ... (a stem ending in ``-N`` counts on from N)."""
    stem, ext = os.path.splitext(path)
    match = re.fullmatch(r"(.*)-(\d+)", stem)
    base, number = (match.group(1), int(match.group(2)) + 1) if match else (stem, 2)
    while True:
        candidate = f"{base}-{number}{ext or '.jsonl'}"
        if not os.path.exists(candidate) and not os.path.exists(plan_path_of(candidate)):
            return candidate
        number += 1


def journals_planned_from(poses_path):
    """The journals in the folder of ``poses_path`` whose sessions were planned from it
    (their header's ``poses_file``): that file is their record and must not change."""
    poses_path = os.path.abspath(poses_path)
    folder = os.path.dirname(poses_path)
    found = []
    for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
        if not name.endswith(".jsonl"):
            continue
        path = os.path.join(folder, name)
        try:
            with open(path, encoding="utf-8") as f:
                header = json.loads(f.readline())
        except (OSError, ValueError):
            continue  # not a journal (or unreadable): it names no poses file
        options = header.get("options") if isinstance(header, dict) else None
        if isinstance(options, dict) and options.get("poses_file") == poses_path:
            found.append(path)
    return found


def default_journal_path(doc):
    """The session journal the panel proposes for ``doc``.

    The journal used with the document before in this FreeCAD run; else, for a saved
    document, ``<document>-session.jsonl`` next to its file (reopening the document
    finds its journal to resume); else a new name of its own in FreeCAD's user data
    folder, ``ThreePlanes/sessions/<document>-<UTC time>-session.jsonl``. Never a name
    shared by documents of the same name, and never the temporary folder, which a
    reboot clears (the journal must survive a power cut).
    """
    import FreeCAD
    remembered = _journal_of_document.get(doc.Uid)
    if remembered:
        return remembered
    if doc.FileName:
        return os.path.splitext(doc.FileName)[0] + "-session.jsonl"
    folder = os.path.join(FreeCAD.getUserAppDataDir(), SESSIONS_FOLDER)
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    path = os.path.join(folder, f"{doc.Name}-{stamp}-session.jsonl")
    return free_journal_path(path) if os.path.exists(path) else path


def row_button(text):
    """A button for a row of several: a tool button as wide as its text needs, sharing the
    row (push buttons are at least 80 px in Qt's styles: three would not fit 264 px)."""
    button = QtGui.QToolButton()
    button.setText(text)
    button.setToolButtonStyle(QtCore.Qt.ToolButtonTextOnly)
    button.setSizePolicy(QtGui.QSizePolicy.Expanding, QtGui.QSizePolicy.Fixed)
    return button


class _Relay(QtCore.QObject):
    """Receives the worker's signals in the GUI thread (queued connections)."""

    def __init__(self, panel):
        super().__init__()
        self.panel = panel

    @QtCore.Slot(str, object)
    def report(self, kind, payload):
        self.panel._on_report(kind, payload)


class RobotWorker(QtCore.QThread):
    """Runs controller jobs one after the other; reports through ``reported(kind, payload)``.

    Kinds: ``busy`` (job name), ``idle``, ``position`` (h list or None), ``state`` (text),
    ``error`` (message), ``progress`` ((fraction, message)), ``paused`` (message),
    ``need_points`` (pose number), ``planned`` ((poses CSV path, message, whether the
    predicted error is bounded, {preference key: value planned with})), ``done`` (message).
    """

    reported = QtCore.Signal(str, object)

    def __init__(self, after_fault=None):
        super().__init__()
        self.jobs = queue.Queue()
        self.busy = False
        #: ``after_fault(worker)``, run on this thread after a job ended on a fault (a STOP
        #: included): reports where the robot really is.
        self.after_fault = after_fault

    def submit(self, name, job):
        self.jobs.put((name, job))

    def finish(self):
        self.jobs.put(None)

    def run(self):
        from ThreePlanesWorkbench.motion.driver import MotionFault
        from ThreePlanesWorkbench.motion.session import SessionPaused
        while True:
            item = self.jobs.get()
            if item is None:
                return
            name, job = item
            self.busy = True
            self.reported.emit("busy", name)
            try:
                job(self)
            except SessionPaused as paused:
                self.reported.emit("paused", f"Paused at pose {paused.pose}: {paused.fault}. "
                                             f"Fix the cause, then Resume.")
                self._after_fault()
            except MotionFault as error:
                self.reported.emit("error", f"{name}: {error}")
                self._after_fault()
            except (InputError, ValueError, OSError) as error:
                self.reported.emit("error", f"{name}: {error}")
            except Exception as error:  # noqa: BLE001 - a dead worker would freeze the panel
                self.reported.emit("error", f"{name}: internal error {type(error).__name__}: "
                                            f"{error}; please report it")
            finally:
                self.busy = False
                self.reported.emit("idle", name)

    def _after_fault(self):
        if self.after_fault is None:
            return
        try:
            self.after_fault(self)
        except Exception as error:  # noqa: BLE001 - reporting must not kill the worker
            self.reported.emit("state", f"unknown ({type(error).__name__}: {error})")


class DriveRobotPanel:
    """The panel; ``form`` is its widget. ``controller``/``session`` are the motion objects."""

    def __init__(self, doc):
        self.doc = doc
        self.controller = None
        self.session = None          # motion.session.MeasurementSession
        self.journal = None
        self.twin = None
        self.port = None
        self.position = None
        self.state = "disconnected"
        self.waiting_pose = None     # pose number whose probe points the panel waits for
        self._pending = None         # (planned pose, h read back) of that pose
        self.imported = []
        self.closed = False
        found = session_data.sessions(doc)
        self.doc_session = found[0] if found else None
        self.relay = _Relay(self)
        self.worker = RobotWorker(after_fault=self._report_after_fault)
        self.worker.reported.connect(self.relay.report, QtCore.Qt.QueuedConnection)
        self.worker.start()
        self._build_form()
        self.refresh_ports()
        self._update_buttons()

    # -- parameters -----------------------------------------------------------------
    def nominal(self):
        """Parameters for the inverse kinematics: the session's nominal, else the default."""
        from ThreePlanesWorkbench.document import make
        from ThreePlanesWorkbench.engine.nominal import default_nominal
        if self.doc_session is not None:
            return make.session_nominal(self.doc_session)
        return default_nominal()

    def limits(self):
        from ThreePlanesWorkbench.motion.safety import MotionLimits
        return MotionLimits.for_params(self.nominal(), max_feed=max(preferences.get("Feed"), 1.0))

    # -- widgets --------------------------------------------------------------------
    def _build_form(self):
        """The widgets, in rows short enough for FreeCAD's default Combo View (264 px wide:
        about 190 px inside a group box): no row needs more, long texts wrap, labels are
        short and their tooltips say the rest."""
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Drive the robot")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_DriveRobot")))
        layout = QtGui.QVBoxLayout(self.form)
        layout.setContentsMargins(0, 0, 0, 0)  # the task box has margins of its own
        fm = self.form.fontMetrics()

        self.stop_button = QtGui.QPushButton("STOP")
        self.stop_button.setToolTip("Stop the robot now (feed hold); always available")
        self.stop_button.setStyleSheet("QPushButton { background: #d01010; color: white; "
                                       "font-weight: bold; font-size: 15px; padding: 6px; }")
        self.stop_button.clicked.connect(self.stop)
        layout.addWidget(self.stop_button)
        # Under STOP: what happened is seen without scrolling down a narrow, tall panel.
        self.status_label = QtGui.QLabel()
        self.status_label.setObjectName("status")
        self.status_label.setWordWrap(True)
        self.status_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.status_label.setMinimumHeight(3 * fm.lineSpacing())
        self.status_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        layout.addWidget(self.status_label)

        box = QtGui.QGroupBox("Controller")
        grid = QtGui.QGridLayout(box)
        self.port_combo = QtGui.QComboBox()
        self.port_combo.setEditable(True)
        self.port_combo.setToolTip("Port: serial device or pyserial URL, or the simulator")
        # long URLs must not widen the panel beyond the task view
        self.port_combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.port_combo.setMinimumContentsLength(10)
        # a chosen entry shows from its start (the field would scroll to its end)
        self.port_combo.currentIndexChanged.connect(
            lambda _index: self.port_combo.lineEdit().setCursorPosition(0))
        refresh = QtGui.QToolButton()
        refresh.setText("\u21bb")
        refresh.setToolTip("List the serial ports again")
        refresh.clicked.connect(self.refresh_ports)
        self.dialect_combo = QtGui.QComboBox()
        self.dialect_combo.addItems(list(preferences.DIALECTS))
        self.dialect_combo.setCurrentText(preferences.dialect())
        self.dialect_combo.setToolTip("The controller's command language: grbl or PI GCS")
        self.connect_button = QtGui.QPushButton("Connect")
        self.connect_button.clicked.connect(self.connect)
        self.disconnect_button = QtGui.QPushButton("Disconnect")
        self.disconnect_button.clicked.connect(self.disconnect)
        self.state_label = QtGui.QLabel("disconnected")
        self.state_label.setObjectName("state")
        self.state_label.setWordWrap(True)
        self.state_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.state_button = QtGui.QToolButton()
        self.state_button.setText("?")
        self.state_button.setToolTip("Ask the controller for its state and position")
        self.state_button.clicked.connect(self.read_state)
        # the port on a row of its own: the field gets the whole width for its name
        grid.addWidget(self.port_combo, 0, 0, 1, 2)
        grid.addWidget(refresh, 0, 2)
        grid.addWidget(QtGui.QLabel("Dialect"), 1, 0)
        grid.addWidget(self.dialect_combo, 1, 1, 1, 2)
        connection = QtGui.QHBoxLayout()
        for w in (self.connect_button, self.disconnect_button):
            connection.addWidget(w)
        grid.addLayout(connection, 2, 0, 1, 3)
        grid.addWidget(QtGui.QLabel("State"), 3, 0)
        grid.addWidget(self.state_label, 3, 1)
        grid.addWidget(self.state_button, 3, 2)
        grid.setColumnStretch(1, 1)
        layout.addWidget(box)

        position = QtGui.QGroupBox("Motor displacements h (mm)")
        position.setToolTip("Read back from the controller after each move, stop or fault")
        pos_grid = QtGui.QGridLayout(position)
        self.position_labels = []
        for i in range(LINKS):  # two links a row: h1 h2 / h3 h4 / h5 h6
            label = QtGui.QLabel("-")
            label.setAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
            label.setMinimumWidth(fm.horizontalAdvance("-40.000") + 4)
            pos_grid.addWidget(QtGui.QLabel(f"h{i + 1}"), i // 2, 2 * (i % 2))
            pos_grid.addWidget(label, i // 2, 2 * (i % 2) + 1)
            self.position_labels.append(label)
        pos_grid.setColumnStretch(1, 1)
        pos_grid.setColumnStretch(3, 1)
        layout.addWidget(position)

        jog = QtGui.QGroupBox("Jog one axis")
        jog_grid = QtGui.QGridLayout(jog)
        self.axis_combo = QtGui.QComboBox()
        self.axis_combo.addItems([f"link {i + 1}" for i in range(LINKS)])
        self.axis_combo.setToolTip("The link to move")
        self.step_spin = QtGui.QDoubleSpinBox()
        self.step_spin.setRange(0.001, 40.0)
        self.step_spin.setDecimals(3)
        self.step_spin.setValue(1.0)
        self.step_spin.setSuffix(" mm")
        self.step_spin.setToolTip("Step of one jog")
        self.step_spin.setSizePolicy(QtGui.QSizePolicy.Expanding, QtGui.QSizePolicy.Fixed)
        self.jog_minus = row_button("\u2212")
        self.jog_plus = row_button("+")
        self.jog_minus.setToolTip("Move the link down by the step")
        self.jog_plus.setToolTip("Move the link up by the step")
        self.jog_minus.clicked.connect(lambda: self.jog(-1.0))
        self.jog_plus.clicked.connect(lambda: self.jog(+1.0))
        self.home_button = row_button("Home")
        self.home_button.setToolTip("Run the controller's homing cycle (h = 0)")
        self.home_button.clicked.connect(self.home)
        jog_grid.addWidget(self.axis_combo, 0, 0)
        jog_grid.addWidget(self.step_spin, 0, 1, 1, 2)
        for column, w in enumerate((self.jog_minus, self.jog_plus, self.home_button)):
            jog_grid.addWidget(w, 1, column)
        layout.addWidget(jog)

        run = QtGui.QGroupBox("Measurement session")
        run_layout = QtGui.QVBoxLayout(run)
        self.poses_edit = QtGui.QLineEdit()
        self.poses_edit.setPlaceholderText("poses CSV")
        self.poses_edit.setToolTip("The planned poses (CSV: pose,x,y,z,phi,theta,psi); "
                                   "Plan poses fills it in")
        poses_button = QtGui.QToolButton()
        poses_button.setText("...")
        poses_button.setToolTip("Choose the planned poses CSV")
        poses_button.clicked.connect(self._choose_poses)
        self.poses_button = poses_button
        self.journal_edit = QtGui.QLineEdit(default_journal_path(self.doc))
        self.journal_edit.setToolTip("Session journal: every pose is on disk before the next "
                                     "move. Run asks before resuming one that exists.")
        journal_button = QtGui.QToolButton()
        journal_button.setText("...")
        journal_button.setToolTip("Choose the journal file (a new one, or one to resume)")
        journal_button.clicked.connect(self._choose_journal)
        self.journal_button = journal_button
        for edit in (self.poses_edit, self.journal_edit):
            # a narrow field shows a few characters of a path: its tooltip shows it all
            def show_path(text, edit=edit, tip=edit.toolTip()):
                edit.setToolTip(f"{text}\n\n{tip}" if text else tip)
            edit.textChanged.connect(show_path)
            show_path(edit.text())
        self.run_button = row_button("Run")
        self.run_button.setToolTip("Run the session: drive to each pose, measure, record")
        self.run_button.clicked.connect(self.run_session)
        self.pause_button = row_button("Pause")
        self.pause_button.setToolTip("Pause after the pose in progress")
        self.pause_button.clicked.connect(self.pause)
        self.resume_button = row_button("Resume")
        self.resume_button.setToolTip("Reconnect and go on from the pose that stopped")
        self.resume_button.clicked.connect(self.resume)
        self.points_button = QtGui.QPushButton("Points of this pose...")
        self.points_button.setToolTip("The CMM's probe points file of the pose reached")
        self.points_button.clicked.connect(self._choose_points)
        self.import_button = QtGui.QPushButton("Add poses to document")
        self.import_button.setToolTip("Add the recorded poses to the document's session "
                                      "(asks before replacing its measurements)")
        self.import_button.clicked.connect(self.import_recorded)
        self.progress = QtGui.QProgressBar()
        self.progress.setRange(0, 1000)

        def file_row(text, edit, button):
            row = QtGui.QHBoxLayout()
            row.addWidget(QtGui.QLabel(text))
            row.addWidget(edit, 1)
            row.addWidget(button)
            return row
        run_layout.addLayout(file_row("Poses", self.poses_edit, poses_button))
        run_layout.addLayout(self._build_plan_grid())
        run_layout.addLayout(file_row("Journal", self.journal_edit, journal_button))
        buttons = QtGui.QHBoxLayout()
        for w in (self.run_button, self.pause_button, self.resume_button):
            buttons.addWidget(w)
        run_layout.addLayout(buttons)
        run_layout.addWidget(self.progress)
        run_layout.addWidget(self.points_button)
        run_layout.addWidget(self.import_button)
        layout.addWidget(run)
        layout.addStretch(1)

    def _build_plan_grid(self):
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
        self.translation_spin = spin("PlanTranslation", 0.0, 500.0, 2, " mm",
                                     "Translation limit: each of x, y, z of a planned pose "
                                     "within +- this")
        self.rotation_spin = spin("PlanRotation", 0.0, 89.99, 2, " deg",
                                  "Rotation limit: each of phi, theta, psi of a planned pose "
                                  "within +- this")
        self.condition_spin = spin("PlanMaxCondition", 1.0, 1000.0, 2, "",
                                   "Singularity margin: largest condition number (kappa) of the "
                                   "scaled inverse Jacobian at a planned pose (the default robot "
                                   "has 1.6 at home, about 2 at +-8 mm/+-4 deg)")
        self.criterion_combo = QtGui.QComboBox()
        for criterion, text in zip(planning.CRITERIA, CRITERION_LABELS):
            self.criterion_combo.addItem(text, criterion)
        self.criterion_combo.setCurrentIndex(
            self.criterion_combo.findData(preferences.plan_criterion()))
        self.criterion_combo.setToolTip(
            "I: least average predicted pose error over random poses within the limits, "
            "exchanged from the D_s design; D: D_s-optimal on the robot's parameters")
        self.plan_count_spin = QtGui.QSpinBox()
        self.plan_count_spin.setRange(2, 200)
        self.plan_count_spin.setValue(DEFAULT_PLAN_COUNT)
        self.plan_count_spin.setSuffix(" poses")
        self.plan_count_spin.setToolTip("Poses of the plan, home included")
        self.plan_button = QtGui.QPushButton("Plan poses")
        self.plan_button.setToolTip(
            "Choose the poses that make the calibration most accurate (engine planner, "
            "within these limits and the strokes); writes the poses CSV next to the journal")
        self.plan_button.clicked.connect(lambda: self.plan_poses())
        for w in (self.plan_count_spin, self.translation_spin, self.rotation_spin,
                  self.condition_spin):
            # may be narrower than their largest value (500.00 mm) needs: the row shares
            # the task view's width
            w.setSizePolicy(QtGui.QSizePolicy.Expanding, QtGui.QSizePolicy.Fixed)
        grid = QtGui.QGridLayout()
        grid.addWidget(self.plan_count_spin, 0, 0)
        grid.addWidget(self.criterion_combo, 0, 1)
        for row, (text, widget) in enumerate((("Translation \u00b1", self.translation_spin),
                                              ("Rotation \u00b1", self.rotation_spin),
                                              ("Condition \u2264", self.condition_spin)), 1):
            label = QtGui.QLabel(text)
            label.setToolTip(widget.toolTip())
            grid.addWidget(label, row, 0)
            grid.addWidget(widget, row, 1)
        grid.addWidget(self.plan_button, 4, 0, 1, 2)
        return grid

    def workspace_limits(self):
        """``planning.WorkspaceLimits`` of the fields and the nominal's strokes (InputError)."""
        return planning.WorkspaceLimits(translation=self.translation_spin.value(),
                                        rotation=self.rotation_spin.value(),
                                        stroke=self.limits().stroke,
                                        max_condition=self.condition_spin.value())

    def _status(self, text, style=""):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(style)

    def _update_buttons(self):
        connected = self.controller is not None
        busy = self.worker.busy
        self.connect_button.setEnabled(not connected and not busy)
        self.disconnect_button.setEnabled(connected and not busy)
        for w in (self.jog_minus, self.jog_plus, self.home_button):
            w.setEnabled(connected and not busy and self.waiting_pose is None)
        self.state_button.setEnabled(connected and not busy)
        self.plan_button.setEnabled(not busy and self.session is None)
        for w in (self.poses_edit, self.poses_button, self.journal_edit, self.journal_button):
            w.setEnabled(self.session is None)  # the running session's journal stays put
        paused = self.session is not None and self.session.state == "paused"
        self.run_button.setEnabled(connected and not busy and self.session is None)
        self.pause_button.setEnabled(busy and self.session is not None)
        self.resume_button.setEnabled(not busy and paused)
        self.points_button.setEnabled(self.waiting_pose is not None and not busy)
        self.import_button.setEnabled(not busy and self.journal is not None
                                      and bool(self.journal.recorded()))
        self.stop_button.setEnabled(True)  # always

    def refresh_ports(self):
        from ThreePlanesWorkbench.motion.driver import list_ports
        current = self.port_combo.currentText()
        self.port_combo.clear()
        self.port_combo.addItem(SIMULATOR_LABEL, SIMULATOR_URL)
        for device, description, _hwid in list_ports():
            self.port_combo.addItem(f"{device} ({description})", device)
        default = preferences.get("SerialPort")
        if default:
            self.port_combo.addItem(default, default)
        index = self.port_combo.findText(current) if current else -1
        self.port_combo.setCurrentIndex(max(index, 0) if not default or current
                                        else self.port_combo.count() - 1)

    def port_url(self):
        data = self.port_combo.currentData()
        text = self.port_combo.currentText().strip()
        return data if data and self.port_combo.itemText(self.port_combo.currentIndex()) == text \
            else text

    # -- jobs -----------------------------------------------------------------------
    def _open(self, port, dialect):
        from ThreePlanesWorkbench.motion.dialects import open_controller
        axes = preferences.get("AxisLetters").strip() or None
        kwargs = {"axis_names": list(axes)} if axes and dialect == "grbl" else {}
        controller = open_controller(port, dialect=dialect,
                                     baudrate=preferences.get("BaudRate"), **kwargs)
        controller.on_position = self._live_position()
        return controller

    def _live_position(self):
        """The controller's ``on_position``: the h readouts follow a move, at most every
        :data:`POSITION_REFRESH_S` (called on the worker thread; the signal is queued)."""
        last = [0.0]

        def show(h):
            now = time.monotonic()
            if now - last[0] >= POSITION_REFRESH_S:
                last[0] = now
                self.worker.reported.emit("position", np.asarray(h, dtype=float).tolist())
        return show

    def _report_state(self, worker, note=""):
        """Ask the controller for its state (grbl ``?``) and position; report both."""
        from ThreePlanesWorkbench.motion.grbl import GrblController
        if isinstance(self.controller, GrblController):
            state, h = self.controller.status()
        else:  # PI GCS has no one-word state: its position answers for it
            state, h = "on line", self.controller.position()
        worker.reported.emit("state", f"{state}{note}")
        worker.reported.emit("position", None if h is None else np.asarray(h).tolist())

    def read_state(self):
        self.worker.submit("read state", lambda worker: self._report_state(worker))

    def connect(self):
        port, dialect = self.port_url(), self.dialect_combo.currentText()

        def job(worker):
            controller = self._open(port, dialect)
            self.controller, self.port = controller, port
            if port.startswith("tpsim://"):
                from ThreePlanesWorkbench.engine.twin import make_twin
                self.twin = make_twin(seed=0, nominal=self.nominal())
            self._report_state(worker, f" (connected to {port}, {dialect})")
        self.worker.submit("connect", job)

    def disconnect(self):
        def job(worker):
            if self.controller is not None:
                self.controller.close()
            self.controller = None
            worker.reported.emit("state", "disconnected")
            worker.reported.emit("position", None)
        self.worker.submit("disconnect", job)

    def jog(self, direction):
        link = self.axis_combo.currentIndex()
        step = direction * self.step_spin.value()

        def job(worker):
            from ThreePlanesWorkbench.motion.driver import move_timeout
            limits = self.limits()
            start = self.controller.position()
            target = start.copy()
            target[link] += step
            limits.check(target, f"jog of link {link + 1}")
            feed = limits.feed(preferences.get("Feed"))
            worker.reported.emit("state", f"moving link {link + 1} by {step:+.3f} mm")
            self.controller.move_and_wait(target, feed, move_timeout(start, target, feed))
            self._report_state(worker)
        self.worker.submit("jog", job)

    def home(self):
        def job(worker):
            worker.reported.emit("state", "homing")
            self.controller.home_cycle(HOME_TIMEOUT_S)
            self._report_state(worker, " (homed)")
        self.worker.submit("home", job)

    def stop(self):
        """Stop at once, whatever is running (GUI thread; never waits for the queue)."""
        if self.session is not None and self.is_busy():
            # Only a session in progress (or about to start) pauses: a request left by a
            # STOP between runs would stop the next run after one pose.
            self.session.request_pause()
        controller = self.controller
        if controller is None:
            self._status("Not connected: nothing to stop.", WARN_STYLE)
            return
        from ThreePlanesWorkbench.motion.grbl import GrblController
        try:
            if isinstance(controller, GrblController) and self.worker.busy:
                # real-time byte: the worker, polling the move, sees Hold and ends the stop
                controller.link.write(b"!", note="! (feed hold, STOP button)")
            elif self.worker.busy:
                controller.stop()
            else:
                def job(worker):
                    controller.stop()
                    self._report_state(worker, " (stopped)")
                self.worker.submit("stop", job)
        except Exception as error:  # noqa: BLE001 - the link may be gone; say so, never raise
            self._status(f"Stop could not be sent: {error}", ERROR_STYLE)
            return
        self._status("STOP sent.", WARN_STYLE)

    def _report_after_fault(self, worker):
        """After a fault or STOP (worker thread): the controller's state and position now,
        not those of the last report (the robot may have stopped mid-move)."""
        from ThreePlanesWorkbench.motion.driver import MotionFault
        controller = self.controller
        if controller is None:
            return
        if controller.link is not None and not controller.link.alive:
            worker.reported.emit("state", "link lost: position unknown until Resume "
                                          "reconnects")
            worker.reported.emit("position", None)
            return
        try:
            self._report_state(worker, " (after the stop)")
        except MotionFault as error:
            worker.reported.emit("state", f"no answer ({error}): position unknown")
            worker.reported.emit("position", None)

    # -- session ------------------------------------------------------------------------
    def ask(self, title, text, choices):
        """A modal question; ``choices`` are ``(key, button text)``, the first the default.
        Returns the key chosen, or None (Cancel, Escape)."""
        box = QtGui.QMessageBox(QtGui.QMessageBox.Question, title, text,
                                QtGui.QMessageBox.Cancel, self.form)
        buttons = {}
        for key, label in choices:
            buttons[key] = box.addButton(label, QtGui.QMessageBox.AcceptRole)
        box.setDefaultButton(buttons[choices[0][0]])
        box.exec_()
        clicked = box.clickedButton()
        return next((key for key, button in buttons.items() if button is clicked), None)

    def _choose_poses(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, "Planned poses", "",
                                                    "CSV (*.csv);;All files (*)")
        if path:
            self.poses_edit.setText(path)

    def _choose_journal(self):
        # No overwrite question: Run asks what to do with a journal that exists.
        path, _ = QtGui.QFileDialog.getSaveFileName(
            self.form, "Session journal", self.journal_edit.text().strip(),
            "Session journal (*.jsonl);;All files (*)",
            options=QtGui.QFileDialog.DontConfirmOverwrite)
        if path:
            self.journal_edit.setText(path)

    def _journal_path(self):
        """The journal field, as an absolute path (InputError when empty); the default
        folder of unsaved documents is made here, when first used."""
        path = self.journal_edit.text().strip()
        if not path:
            raise InputError("no journal path: type one or choose it with ...")
        path = os.path.abspath(path)
        folder = os.path.dirname(path)
        if not os.path.isdir(folder) and folder.endswith(SESSIONS_FOLDER):
            os.makedirs(folder, exist_ok=True)
        return path

    def plan_path(self):
        """Where the plan goes: next to the journal, named after it."""
        return plan_path_of(self._journal_path())

    def plan_poses(self, path=None):
        """Plan ``plan_count_spin`` poses on the worker, within :meth:`workspace_limits`, by
        the criterion chosen; write them to ``path`` (CSV, default :meth:`plan_path`).

        When the journal of the field exists, or its poses file exists (the plan of a
        journal, :func:`journals_planned_from` names it when it is in the same folder),
        that file is a session's record: the new plan goes with a new journal
        (:func:`free_journal_path`, put in the field)."""
        from ThreePlanesWorkbench.formats.atomic import check_writable
        from ThreePlanesWorkbench.formats.tables import write_poses
        count = self.plan_count_spin.value()
        criterion = self.criterion_combo.currentData()
        moved = ""
        try:
            if path is None:
                journal = self._journal_path()
                plan_file = plan_path_of(journal)
                users = [journal] if os.path.exists(journal) else \
                    journals_planned_from(plan_file)
                # A poses file that exists may be the record of a journal kept elsewhere
                # (another folder, another name): it is never written over either.
                if users or os.path.exists(plan_file):
                    new_journal = free_journal_path(journal)
                    self.journal_edit.setText(new_journal)
                    if not users:
                        moved = (f" The poses file {plan_file} exists (a session may have "
                                 f"been planned from it): this plan is for a new journal, "
                                 f"{new_journal}.")
                    elif users[0] != journal:
                        moved = (f" The journal {users[0]} exists and was planned from "
                                 f"{plan_file}: this plan is for a new journal, "
                                 f"{new_journal}.")
                    else:
                        moved = (f" The journal {journal} exists (its session was planned "
                                 f"already): this plan is for a new journal, {new_journal}.")
                path = self.plan_path()
            # Document objects are read here, in the GUI thread, not by the worker.
            nominal = self.nominal()
            limits = self.workspace_limits()
            check_writable(path)
        except (InputError, OSError) as error:
            self._status(f"Not planned: {error}", ERROR_STYLE)
            return
        # What a plan succeeds with becomes the next panel's default (Edit > Preferences too).
        settings = {"PlanTranslation": limits.translation, "PlanRotation": limits.rotation,
                    "PlanMaxCondition": limits.max_condition,
                    "PlanCriterion": planning.CRITERIA.index(criterion)}
        within = (f"within \u00b1{limits.translation:g} mm, \u00b1{limits.rotation:g} deg, "
                  f"condition \u2264 {limits.max_condition:g}")

        def job(worker):
            def progress(fraction, message):
                worker.reported.emit("progress", (fraction, f"Planning {count} poses: {message}"))
            plan = planning.plan_poses(nominal, count, limits,
                                       rng=np.random.default_rng(PLAN_SEED),
                                       random_plans=0, progress=progress, criterion=criterion)
            write_poses(path, np.arange(count), plan.poses)  # home first, as planned
            predicted = plan.predicted
            bounded = bool(np.isfinite(predicted.position_rms))
            if bounded:
                error = (f"predicted post-calibration pose error "
                         f"{predicted.position_rms * 1000:.2f} um, "
                         f"{predicted.orientation_rms * ARCMIN_PER_RAD:.3f}' (RMS per axis "
                         f"over {plan.held_out} poses, CMM noise 1 um)")
            else:
                error = (f"predicted post-calibration pose error unbounded: {count} poses leave "
                         f"some parameters undetermined; plan more poses")
            worker.reported.emit("planned", (path, f"{count} poses planned "
                                                   f"({plan.criterion}-optimal) {within} "
                                                   f"into {path}; {error}.{moved}", bounded,
                                                   settings))
        _journal_of_document[self.doc.Uid] = self.journal_edit.text().strip()
        self.worker.submit("plan poses", job)
        self.plan_button.setEnabled(False)  # until the worker's "idle" report

    def _choose_points(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, f"Probe points of pose "
                                                    f"{self.waiting_pose}", "",
                                                    "CMM files (*.csv *.dmi *.dmo *.qif);;All (*)")
        if path:
            self.give_points(path)

    def _new_journal(self, path):
        """Create the journal ``path`` from the poses of the Poses field (InputError)."""
        from ThreePlanesWorkbench.formats.tables import read_poses
        from ThreePlanesWorkbench.motion.session import Journal, plan_session
        poses_path = self.poses_edit.text().strip()
        if not poses_path:
            raise InputError("no planned poses: choose a poses CSV or Plan poses")
        poses_path = os.path.abspath(poses_path)
        if poses_path == path:
            raise InputError("the journal cannot be the poses file", file=path)
        numbers, vectors = read_poses(poses_path)
        header = plan_session(self.nominal(), numbers, vectors, self.limits(),
                              source=poses_path, port=self.port,
                              dialect=self.dialect_combo.currentText(), poses_file=poses_path)
        return Journal.create(path, header)

    def _existing_journal(self, path):
        """Ask what to do with the journal ``path`` that exists: ``(journal, note)`` to run,
        or None when not run (the status line says why)."""
        from ThreePlanesWorkbench.motion.session import Journal
        journal = Journal.open(path)
        plan = journal.plan()
        recorded = journal.recorded()
        planned_from = journal.header.get("options", {}).get("poses_file")
        new_path = free_journal_path(path)
        poses_path = self.poses_edit.text().strip()
        choice = self.ask(
            "The journal exists",
            f"The journal {path} exists: {len(recorded)} of its {len(plan)} poses are "
            f"recorded" + (f" (planned from {planned_from})" if planned_from else "") + ".\n\n"
            f"Resume it: its own plan, the poses not recorded yet"
            + (f" (the Poses field {poses_path} is not used)" if poses_path else "") + ".\n"
            f"New journal: start {new_path} with the poses of the Poses field.",
            [("resume", "Resume it"), ("new", "New journal")])
        if choice == "resume":
            return journal, (f"Resuming {path} ({len(recorded)} of {len(plan)} poses "
                             f"recorded; its own plan). ")
        if choice == "new":
            self.journal_edit.setText(new_path)
            return self._new_journal(new_path), ""
        self._status(f"Not started: the journal {path} exists; resume it or choose another "
                     f"file.", WARN_STYLE)
        return None

    def run_session(self):
        """Run every pending pose of the journal of the Journal field: a new journal from the
        Poses field, or, when it exists, as the user answers (resume it or a new journal)."""
        from ThreePlanesWorkbench.motion.session import MeasurementSession
        note = ""
        try:
            path = self._journal_path()
            if os.path.exists(path):
                chosen = self._existing_journal(path)
                if chosen is None:
                    return
                journal, note = chosen
            else:
                journal = self._new_journal(path)
            session = MeasurementSession(journal, self.controller, feed=preferences.get("Feed"))
        except (InputError, OSError) as error:
            self._status(f"Cannot start: {error}", ERROR_STYLE)
            return
        _journal_of_document[self.doc.Uid] = journal.path
        self.journal, self.session = journal, session
        self._status(note + "Running...")
        self._continue()

    def _continue(self):
        """Go on with the pending poses on the worker (step API): drive, show where the
        robot is, measure (twin) or wait for the CMM file, record, honour a pause."""
        from ThreePlanesWorkbench.motion.cmm import TwinSource
        session = self.session
        if self.twin is not None:
            session.source = TwinSource(self.twin)

        def job(worker):
            total = len(session.journal.plan())
            while True:
                planned = session.next_pose()
                if planned is None:
                    worker.reported.emit("progress", (1.0, "all poses recorded"))
                    self._report_state(worker)
                    worker.reported.emit("done", f"All {total} poses recorded in "
                                                 f"{session.journal.path}.")
                    return
                done = total - len(session.pending())
                worker.reported.emit("progress", (session.progress_fraction(),
                                                  f"pose {planned.number} ({done + 1} of "
                                                  f"{total}): moving"))
                worker.reported.emit("state", f"moving to pose {planned.number}")
                h_read = session.drive(planned)
                worker.reported.emit("position", h_read.tolist())
                worker.reported.emit("state", f"at pose {planned.number}")
                if session.source is None:
                    self._pending = (planned, h_read)
                    worker.reported.emit("need_points", planned.number)
                    return
                worker.reported.emit("progress", (session.progress_fraction(),
                                                  f"pose {planned.number}: measuring"))
                session.record(planned, h_read, session.measure(planned, h_read))
                if session.take_pause_request():
                    self._report_state(worker, " (paused)")
                    worker.reported.emit("paused", f"Paused after pose {planned.number}.")
                    return
        self.worker.submit("session", job)

    def give_points(self, path):
        """The CMM file of the pose the session waits for: record it, go on (or stay paused
        when Pause was pressed meanwhile)."""
        from ThreePlanesWorkbench.formats.load import read_points
        planned, h_read = self._pending
        try:
            measurements = read_points(path)
            measurements.require_planes()
            self.session.record(planned, h_read, measurements)
        except InputError as error:
            self._status(f"Pose {planned.number} not recorded: {error}", ERROR_STYLE)
            return
        self.waiting_pose = None
        if self.session.take_pause_request():
            self._on_report("paused", f"Paused after pose {planned.number}.")
            return
        self._continue()

    def pause(self):
        if self.session is not None:
            self.session.request_pause()
            self._status("Pausing after the pose in progress...", WARN_STYLE)

    def resume(self):
        """Reconnect (the link may have dropped) and go on with the pending poses."""
        port, dialect = self.port, self.dialect_combo.currentText()

        def job(worker):
            if self.controller is not None:
                self.controller.close()
            self.controller = self._open(port, dialect)
            self.session.reconnect(self.controller)
            self._report_state(worker, f" (reconnected to {port})")
        self.worker.submit("reconnect", job)
        self._continue()

    def import_recorded(self):
        """Add the journal's poses to the document's session (one undoable transaction);
        asks first when the session holds measurements: replace them, or add to them."""
        from ThreePlanesWorkbench.document import make
        records = self.journal.recorded()
        motors = {pose: np.asarray(r["h_read"], float) for pose, r in records.items()}
        measurements = self.journal.measurements()
        session = self.doc_session
        replace, stale = True, []
        if session is not None and session.Document is self.doc:
            held = session_data.measurements_of(session)
            if held:
                stale = session_data.results_of(session)
                results = (f" and {len(stale)} calibration result(s) computed from them "
                           f"({', '.join(r.Label for r in stale)}), which stay"
                           if stale else "")
                choice = self.ask(
                    "Add the recorded poses",
                    f"{session.Label} holds {len(held)} measured pose(s){results}.\n\n"
                    f"Replace: its measurements become the {len(records)} recorded poses of "
                    f"{self.journal.path}.\nAdd: the recorded poses join them (their pose "
                    f"numbers must be new).",
                    [("replace", "Replace"), ("add", "Add")])
                if choice is None:
                    self._status("Not added: the session's measurements are unchanged.",
                                 WARN_STYLE)
                    return
                replace = choice == "replace"
        self.doc.openTransaction("Add the recorded poses")
        try:
            if session is None:
                planes = make.find(self.doc, "ThreePlanes::Planes")
                session = make.make_session(self.doc, self.nominal(),
                                            planes=planes[0] if planes else None,
                                            nominal_source="embedded default robot")
            self.imported = make.import_measurements(session, measurements, motors,
                                                     replace=replace,
                                                     motors_source=self.journal.path)
        except InputError as error:
            self.doc.abortTransaction()
            self._status(f"Not added: {error}", ERROR_STYLE)
            return
        self.doc.commitTransaction()
        for measurement in self.imported:
            measurement.Visibility = False
        self.doc_session = session
        if replace and stale:
            self._status(f"{len(records)} poses replace the measurements of {session.Label}. "
                         f"{', '.join(r.Label for r in stale)} was calibrated from the "
                         f"replaced measurements: calibrate again.", WARN_STYLE)
        else:
            self._status(f"{len(records)} poses added to {session.Label} "
                         f"({len(self.imported)} measured poses now).", OK_STYLE)

    # -- reports from the worker ----------------------------------------------------------
    def _on_report(self, kind, payload):
        if self.closed:
            return  # reports still queued when the panel closed: its widgets are gone
        if kind == "position":
            self.position = None if payload is None else np.asarray(payload, float)
            for i, label in enumerate(self.position_labels):
                label.setText("-" if payload is None else f"{payload[i]:.3f}")
        elif kind == "state":
            self.state = payload
            self.state_label.setText(payload)
        elif kind == "error":
            self._status(payload, ERROR_STYLE)
        elif kind == "paused":
            self._status(payload, WARN_STYLE)
        elif kind == "progress":
            fraction, message = payload
            self.progress.setValue(int(round(1000 * fraction)))
            self._status(message)
        elif kind == "need_points":
            self.waiting_pose = payload
            self._status(f"Pose {payload} reached: measure it with the CMM, then give its "
                         "probe points file.", WARN_STYLE)
        elif kind == "done":
            self._status(payload, OK_STYLE)
        elif kind == "planned":
            path, message, bounded, settings = payload
            for key, value in settings.items():
                preferences.put(key, value)
            self.poses_edit.setText(path)
            self.progress.setValue(1000)
            self._status(message, OK_STYLE if bounded else WARN_STYLE)
        self._update_buttons()

    def is_busy(self):
        return self.worker.busy or not self.worker.jobs.empty()

    # -- task dialog API ----------------------------------------------------------------
    def getStandardButtons(self):  # noqa: N802 - FreeCAD API
        return int(QtGui.QDialogButtonBox.Close)

    def reject(self):
        if self.session is not None:
            self.session.request_pause()
        if self.controller is not None:
            controller = self.controller
            self.worker.submit("close", lambda worker: controller.close())
        self.worker.finish()
        self.worker.wait(15000)
        self.closed = True
        if self.journal is not None:
            self.journal.unlock()
        FreeCADGui.Control.closeDialog()
        return True
