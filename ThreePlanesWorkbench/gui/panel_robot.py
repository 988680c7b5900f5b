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
used, else the panel pauses and asks for the CMM's file of that pose.

"Plan poses" asks the engine's planner (``engine.planning.plan_poses``) for K
poses within the workspace limits of its fields (translation mm, rotation deg,
maximum condition number, as ``plan --translation/--rotation/--max-condition``)
and the nominal's strokes, by its criterion (I or D, ``plan --criterion``), on
the same worker thread (the planner takes seconds), and writes them as the SPEC
poses CSV next to the journal. The fields start from the workbench preferences
and store what was planned with.
"""

import os
import queue
import tempfile

import FreeCADGui
import numpy as np
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.engine import planning
from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.gui import preferences, session_data
from ThreePlanesWorkbench.gui.commands import icon
from ThreePlanesWorkbench.gui.panel_planes import ERROR_STYLE, OK_STYLE, WARN_STYLE

SIMULATOR_URL = "tpsim://threeplanes-gui?time_factor=0.05"
SIMULATOR_LABEL = "Simulator (digital twin)"
LINKS = 6
HOME_TIMEOUT_S = 120.0
DEFAULT_PLAN_COUNT = 21
#: Seed of the planner's random candidates: the same panel inputs give the same plan.
PLAN_SEED = 0
ARCMIN_PER_RAD = 60.0 * 180.0 / np.pi
#: Texts of the criterion choices, in the order of planning.CRITERIA ("I", "D").
CRITERION_LABELS = ("I-optimal", "D-optimal")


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

    def __init__(self):
        super().__init__()
        self.jobs = queue.Queue()
        self.busy = False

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
                self.reported.emit("paused", f"Paused at pose {paused.pose}: {paused.fault}")
            except (MotionFault, InputError, ValueError, OSError) as error:
                self.reported.emit("error", f"{name}: {error}")
            except Exception as error:  # noqa: BLE001 - a dead worker would freeze the panel
                self.reported.emit("error", f"{name}: internal error {type(error).__name__}: "
                                            f"{error}; please report it")
            finally:
                self.busy = False
                self.reported.emit("idle", name)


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
        self.worker = RobotWorker()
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
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Drive the robot")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_DriveRobot")))
        layout = QtGui.QVBoxLayout(self.form)

        self.stop_button = QtGui.QPushButton("STOP")
        self.stop_button.setToolTip("Stop the robot now (feed hold); always available")
        self.stop_button.setStyleSheet("QPushButton { background: #d01010; color: white; "
                                       "font-weight: bold; font-size: 15px; padding: 6px; }")
        self.stop_button.clicked.connect(self.stop)
        layout.addWidget(self.stop_button)

        box = QtGui.QGroupBox("Controller")
        grid = QtGui.QGridLayout(box)
        self.port_combo = QtGui.QComboBox()
        self.port_combo.setEditable(True)
        self.port_combo.setToolTip("Serial device or pyserial URL, or the simulator")
        # long URLs must not widen the panel beyond the task view
        self.port_combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.port_combo.setMinimumContentsLength(12)
        refresh = QtGui.QToolButton()
        refresh.setText("\u21bb")
        refresh.setToolTip("List the serial ports again")
        refresh.clicked.connect(self.refresh_ports)
        self.dialect_combo = QtGui.QComboBox()
        self.dialect_combo.addItems(list(preferences.DIALECTS))
        self.dialect_combo.setCurrentText(preferences.dialect())
        self.connect_button = QtGui.QPushButton("Connect")
        self.connect_button.clicked.connect(self.connect)
        self.disconnect_button = QtGui.QPushButton("Disconnect")
        self.disconnect_button.clicked.connect(self.disconnect)
        grid.addWidget(QtGui.QLabel("Port"), 0, 0)
        grid.addWidget(self.port_combo, 0, 1, 1, 2)
        grid.addWidget(refresh, 0, 3)
        grid.addWidget(QtGui.QLabel("Dialect"), 1, 0)
        grid.addWidget(self.dialect_combo, 1, 1)
        grid.addWidget(self.connect_button, 1, 2)
        grid.addWidget(self.disconnect_button, 1, 3)
        self.state_label = QtGui.QLabel("disconnected")
        self.state_label.setObjectName("state")
        self.state_label.setWordWrap(True)
        self.state_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.state_button = QtGui.QToolButton()
        self.state_button.setText("?")
        self.state_button.setToolTip("Ask the controller for its state and position")
        self.state_button.clicked.connect(self.read_state)
        grid.addWidget(QtGui.QLabel("State"), 2, 0)
        grid.addWidget(self.state_label, 2, 1, 1, 2)
        grid.addWidget(self.state_button, 2, 3)
        layout.addWidget(box)

        position = QtGui.QGroupBox("Motor displacements h (mm)")
        pos_grid = QtGui.QGridLayout(position)
        self.position_labels = []
        for i in range(LINKS):
            label = QtGui.QLabel("-")
            label.setAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
            label.setMinimumWidth(50)
            pos_grid.addWidget(QtGui.QLabel(f"h{i + 1}"), i // 3, 2 * (i % 3))
            pos_grid.addWidget(label, i // 3, 2 * (i % 3) + 1)
            self.position_labels.append(label)
        layout.addWidget(position)

        jog = QtGui.QGroupBox("Jog one axis")
        jog_layout = QtGui.QVBoxLayout(jog)
        jog_row = QtGui.QHBoxLayout()
        jog_layout.addLayout(jog_row)
        self.axis_combo = QtGui.QComboBox()
        self.axis_combo.addItems([f"link {i + 1}" for i in range(LINKS)])
        self.step_spin = QtGui.QDoubleSpinBox()
        self.step_spin.setRange(0.001, 40.0)
        self.step_spin.setDecimals(3)
        self.step_spin.setValue(1.0)
        self.step_spin.setSuffix(" mm")
        self.jog_minus = QtGui.QPushButton("\u2212")
        self.jog_plus = QtGui.QPushButton("+")
        self.jog_minus.clicked.connect(lambda: self.jog(-1.0))
        self.jog_plus.clicked.connect(lambda: self.jog(+1.0))
        self.home_button = QtGui.QPushButton("Home")
        self.home_button.setToolTip("Run the controller's homing cycle (h = 0)")
        self.home_button.clicked.connect(self.home)
        for w in (self.axis_combo, self.step_spin, self.jog_minus, self.jog_plus):
            jog_row.addWidget(w)
        jog_layout.addWidget(self.home_button)
        layout.addWidget(jog)

        run = QtGui.QGroupBox("Measurement session")
        run_grid = QtGui.QGridLayout(run)
        self.poses_edit = QtGui.QLineEdit()
        self.poses_edit.setPlaceholderText("planned poses CSV (pose,x,y,z,phi,theta,psi)")
        poses_button = QtGui.QPushButton("File...")
        poses_button.clicked.connect(self._choose_poses)
        self.journal_edit = QtGui.QLineEdit(os.path.join(
            tempfile.gettempdir(), f"threeplanes-{self.doc.Name}-session.jsonl"))
        self.journal_edit.setToolTip("Session journal: every pose is on disk before the next "
                                     "move; an existing journal is resumed")
        self.run_button = QtGui.QPushButton("Run session")
        self.run_button.clicked.connect(self.run_session)
        self.pause_button = QtGui.QPushButton("Pause")
        self.pause_button.clicked.connect(self.pause)
        self.resume_button = QtGui.QPushButton("Resume")
        self.resume_button.setToolTip("Reconnect and go on from the pose that stopped")
        self.resume_button.clicked.connect(self.resume)
        self.points_button = QtGui.QPushButton("Probe points of this pose...")
        self.points_button.clicked.connect(self._choose_points)
        self.import_button = QtGui.QPushButton("Add the recorded poses to the document")
        self.import_button.clicked.connect(self.import_recorded)
        self.progress = QtGui.QProgressBar()
        self.progress.setRange(0, 1000)
        run_grid.addWidget(QtGui.QLabel("Poses"), 0, 0)
        run_grid.addWidget(self.poses_edit, 0, 1)
        run_grid.addWidget(poses_button, 0, 2)
        plan_row, limits_row = self._build_plan_rows()
        run_grid.addWidget(QtGui.QLabel("Plan"), 1, 0)
        run_grid.addLayout(plan_row, 1, 1, 1, 2)
        run_grid.addWidget(QtGui.QLabel("Limits"), 2, 0)
        run_grid.addLayout(limits_row, 2, 1, 1, 2)
        run_grid.addWidget(QtGui.QLabel("Journal"), 3, 0)
        run_grid.addWidget(self.journal_edit, 3, 1, 1, 2)
        buttons = QtGui.QHBoxLayout()
        for w in (self.run_button, self.pause_button, self.resume_button):
            buttons.addWidget(w)
        run_grid.addLayout(buttons, 4, 0, 1, 3)
        run_grid.addWidget(self.progress, 5, 0, 1, 3)
        run_grid.addWidget(self.points_button, 6, 0, 1, 3)
        run_grid.addWidget(self.import_button, 7, 0, 1, 3)
        layout.addWidget(run)

        self.status_label = QtGui.QLabel()
        self.status_label.setWordWrap(True)
        self.status_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.status_label.setMinimumHeight(5 * self.form.fontMetrics().lineSpacing())
        layout.addWidget(self.status_label)

    def _build_plan_rows(self):
        """The planner's inputs, two rows: count, criterion and the Plan button; the limits.

        Two rows of the session box rather than a box of their own: the panel must stay
        short enough for its status line to show without scrolling.
        """
        def spin(key, low, high, decimals, prefix, suffix, tip):
            widget = QtGui.QDoubleSpinBox()
            widget.setRange(low, high)
            widget.setDecimals(decimals)
            widget.setPrefix(prefix)
            widget.setSuffix(suffix)
            widget.setValue(preferences.get(key))
            widget.setToolTip(tip)
            return widget
        # The ranges are those planning.WorkspaceLimits accepts (rotation below 90 deg,
        # condition >= 1); both limits 0 is refused by it, in the status line.
        self.translation_spin = spin("PlanTranslation", 0.0, 500.0, 2, "\u00b1", " mm",
                                     "Translation limit: each of x, y, z of a planned pose "
                                     "within +- this")
        self.rotation_spin = spin("PlanRotation", 0.0, 89.99, 2, "\u00b1", " deg",
                                  "Rotation limit: each of phi, theta, psi of a planned pose "
                                  "within +- this")
        self.condition_spin = spin("PlanMaxCondition", 1.0, 1000.0, 2, "\u03ba \u2264 ", "",
                                   "Singularity margin: largest condition number (kappa) of the "
                                   "scaled inverse Jacobian at a planned pose (the default robot "
                                   "has 1.6 at home, about 2 at +-8 mm/+-4 deg)")
        self.criterion_combo = QtGui.QComboBox()
        for criterion, text in zip(planning.CRITERIA, CRITERION_LABELS):
            self.criterion_combo.addItem(text, criterion)
        self.criterion_combo.setCurrentIndex(
            self.criterion_combo.findData(preferences.plan_criterion()))
        # long texts must not widen the panel beyond the task view
        self.criterion_combo.setSizeAdjustPolicy(
            QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.criterion_combo.setMinimumContentsLength(6)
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
        plan_row, limits_row = QtGui.QHBoxLayout(), QtGui.QHBoxLayout()
        plan_row.addWidget(self.plan_count_spin)
        plan_row.addWidget(self.criterion_combo)
        plan_row.addWidget(self.plan_button, 1)
        for w in (self.translation_spin, self.rotation_spin, self.condition_spin):
            # share the row's width; their size hints (the largest value) would widen the panel
            w.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Fixed)
            w.setMinimumWidth(self.form.fontMetrics().horizontalAdvance("\u00b110.00 deg") + 24)
            limits_row.addWidget(w)
        return plan_row, limits_row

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
        from ThreePlanesWorkbench.motion.driver import open_controller
        axes = preferences.get("AxisLetters").strip() or None
        kwargs = {"axis_names": list(axes)} if axes and dialect == "grbl" else {}
        return open_controller(port, dialect=dialect, baudrate=preferences.get("BaudRate"),
                               **kwargs)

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
        if self.session is not None:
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
                self.worker.submit("stop", lambda worker: controller.stop())
        except Exception as error:  # noqa: BLE001 - the link may be gone; say so, never raise
            self._status(f"Stop could not be sent: {error}", ERROR_STYLE)
            return
        self._status("STOP sent.", WARN_STYLE)

    # -- session ------------------------------------------------------------------------
    def _choose_poses(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, "Planned poses", "",
                                                    "CSV (*.csv);;All files (*)")
        if path:
            self.poses_edit.setText(path)

    def plan_path(self):
        """Where the plan goes: next to the journal, named after it."""
        journal = self.journal_edit.text().strip()
        if not journal:
            raise InputError("no journal path: the plan is written next to the journal")
        return os.path.splitext(journal)[0] + "-poses.csv"

    def plan_poses(self, path=None):
        """Plan ``plan_count_spin`` poses on the worker, within :meth:`workspace_limits`, by
        the criterion chosen; write them to ``path`` (CSV, default :meth:`plan_path`)."""
        from ThreePlanesWorkbench.formats.atomic import check_writable
        from ThreePlanesWorkbench.formats.tables import write_poses
        count = self.plan_count_spin.value()
        criterion = self.criterion_combo.currentData()
        try:
            path = path or self.plan_path()
            # Document objects are read here, in the GUI thread, not by the worker.
            nominal = self.nominal()
            limits = self.workspace_limits()
            check_writable(path)
        except InputError as error:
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
                                                   f"into {path}; {error}.", bounded,
                                                   settings))
        self.worker.submit("plan poses", job)
        self.plan_button.setEnabled(False)  # until the worker's "idle" report

    def _choose_points(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, f"Probe points of pose "
                                                    f"{self.waiting_pose}", "",
                                                    "CMM files (*.csv *.dmi *.dmo *.qif);;All (*)")
        if path:
            self.give_points(path)

    def run_session(self):
        """Open (or resume) the journal and run every pending pose."""
        from ThreePlanesWorkbench.formats.tables import read_poses
        from ThreePlanesWorkbench.motion.session import Journal, MeasurementSession, plan_session
        try:
            path = self.journal_edit.text().strip()
            if os.path.exists(path):
                journal = Journal.open(path)
            else:
                poses_path = self.poses_edit.text().strip()
                numbers, vectors = read_poses(poses_path)
                header = plan_session(self.nominal(), numbers, vectors, self.limits(),
                                      source=poses_path, port=self.port)
                journal = Journal.create(path, header)
        except InputError as error:
            self._status(f"Cannot start: {error}", ERROR_STYLE)
            return
        self.journal = journal
        self.session = MeasurementSession(journal, self.controller, feed=preferences.get("Feed"))
        self._continue()

    def _continue(self):
        def job(worker):
            from ThreePlanesWorkbench.motion.cmm import TwinSource
            session = self.session

            def progress(fraction, message):
                worker.reported.emit("progress", (fraction, message))
            if self.twin is not None:
                # the simulated CMM measures every pose: the session's own loop
                session.source = TwinSource(self.twin)
                session.run(progress=progress)
                worker.reported.emit("position", self.controller.position().tolist())
                if session.state == "paused":
                    worker.reported.emit("paused", "Paused after the pose in progress.")
                else:
                    worker.reported.emit("done", f"All {len(session.journal.plan())} poses "
                                                 f"recorded in {session.journal.path}.")
                return
            planned = session.next_pose()
            if planned is None:
                progress(1.0, "all poses recorded")
                worker.reported.emit("done", f"All poses recorded in {session.journal.path}.")
                return
            progress(session.progress_fraction(), f"pose {planned.number}: moving")
            h_read = session.drive(planned)
            worker.reported.emit("position", h_read.tolist())
            self._pending = (planned, h_read)
            worker.reported.emit("need_points", planned.number)
        self.worker.submit("session", job)

    def give_points(self, path):
        """The CMM file of the pose the session waits for: record it, go on."""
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
            worker.reported.emit("state", f"reconnected to {port}")
        self.worker.submit("reconnect", job)
        self._continue()

    def import_recorded(self):
        """Add the journal's poses to the document's session (one undoable transaction)."""
        from ThreePlanesWorkbench.document import make
        records = self.journal.recorded()
        motors = {pose: np.asarray(r["h_read"], float) for pose, r in records.items()}
        measurements = self.journal.measurements()
        self.doc.openTransaction("Add the recorded poses")
        try:
            session = self.doc_session
            if session is None:
                planes = make.find(self.doc, "ThreePlanes::Planes")
                session = make.make_session(self.doc, self.nominal(),
                                            planes=planes[0] if planes else None,
                                            nominal_source="embedded default robot")
            self.imported = make.import_measurements(session, measurements, motors,
                                                     motors_source=self.journal.path)
        except InputError as error:
            self.doc.abortTransaction()
            self._status(f"Not added: {error}", ERROR_STYLE)
            return
        self.doc.commitTransaction()
        for measurement in self.imported:
            measurement.Visibility = False
        self.doc_session = session
        self._status(f"{len(self.imported)} poses added to {session.Label}.", OK_STYLE)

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
            self._status(payload + " Fix the cause, then Resume.", WARN_STYLE)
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
