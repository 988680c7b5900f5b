"""Task panel: calibrate, without freezing the GUI, then read Table I, Table II and the plots.

The engine's ``calibrate`` runs in a ``QThread``; its progress callback
feeds the progress bar and raises :class:`Cancelled` when the user presses
Cancel. When it is done the panel shows the paper's Table I (nominal and
identified parameters of a link), Table II (RMS pose errors before and after)
and Figures 4-10 (per-pose errors before and after), and OK keeps the result in
the document (one undoable transaction, through the document layer).

Before/after errors here are those of the calibration poses (the document
layer's ``calibration_pose_errors``): for every measured pose, measured bTp(k)
minus the pose that the nominal (before) or the identified (after) parameters
predict for its motor displacements; fit residuals, not an independent
verification.
"""

import io
import warnings

import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.gui import preferences, session_data
from ThreePlanesWorkbench.gui.commands import icon
from ThreePlanesWorkbench.gui.panel_planes import ERROR_STYLE, OK_STYLE, WARN_STYLE

METHODS = (("full", "Ours: all probe points at once (most accurate)"),
           ("seed", "The paper's: per link, eqn 9 on the measured poses"))


class Cancelled(Exception):
    """Raised from the progress callback to stop a calibration."""


class CalibrationWorker(QtCore.QThread):
    """Runs ``calibrate`` off the GUI thread; signals carry progress and the outcome."""

    progressed = QtCore.Signal(float, str)
    succeeded = QtCore.Signal(object)
    failed = QtCore.Signal(str)

    def __init__(self, nominal, measurements, motors, method):
        super().__init__()
        self.inputs = (nominal, measurements, motors, method)
        self.cancel_requested = False
        self.outcome = None

    def _progress(self, fraction, message):
        if self.cancel_requested:
            raise Cancelled()
        self.progressed.emit(float(fraction), str(message))

    def run(self):
        nominal, measurements, motors, method = self.inputs
        try:
            from ThreePlanesWorkbench.document.make import calibration_pose_errors
            from ThreePlanesWorkbench.engine.identification import calibrate
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = calibrate(nominal, measurements, motors, method=method,
                                   progress=self._progress)
                errors = calibration_pose_errors(nominal, result)
            self.outcome = {"result": result, "errors": errors,
                            "before": errors["before"], "after": errors["after"],
                            "warnings": [str(w.message) for w in caught]}
        except Cancelled:
            self.outcome = "cancelled"
            self.failed.emit("Cancelled: nothing was changed.")
            return
        except (InputError, ValueError) as error:
            self.outcome = error
            self.failed.emit(f"Calibration failed: {error}")
            return
        except Exception as error:  # noqa: BLE001 - a thread that dies silently freezes the panel
            self.outcome = error
            self.failed.emit(f"Calibration failed (internal error {type(error).__name__}: "
                             f"{error}); please report it.")
            return
        self.succeeded.emit(self.outcome)


class _Relay(QtCore.QObject):
    """Receives the worker's signals in the GUI thread (a QObject created there), so the
    connections are queued and the panel's widgets are only touched by the GUI thread."""

    def __init__(self, panel):
        super().__init__()
        self.panel = panel

    @QtCore.Slot(float, str)
    def progressed(self, fraction, message):
        self.panel._on_progress(fraction, message)

    @QtCore.Slot(object)
    def succeeded(self, outcome):
        self.panel._on_success(outcome)

    @QtCore.Slot(str)
    def failed(self, message):
        self.panel._on_failure(message)


def figure_png(spec, before, after, pose_numbers, pose_label, dpi=80):
    """PNG bytes of one of the report's Figures 4-10."""
    from ThreePlanesWorkbench.report.plots import make_figure
    fig = make_figure(spec, before, after, pose_numbers, dpi=dpi, pose_label=pose_label)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


class CalibratePanel:
    """The panel; ``form`` is its widget, ``outcome`` the finished calibration."""

    def __init__(self, doc, session=None):
        self.doc = doc
        found = session_data.sessions(doc)
        self.session = session or (found[0] if found else None)
        self.worker = None
        self.outcome = None
        self.shown = None
        self.created = None
        self.relay = _Relay(self)
        self._build_form(found)

    # -- widgets -------------------------------------------------------------
    def _build_form(self, found):
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Calibrate")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_Calibrate")))
        layout = QtGui.QVBoxLayout(self.form)
        self.setup_widget = QtGui.QWidget()
        setup = QtGui.QFormLayout(self.setup_widget)
        setup.setContentsMargins(0, 0, 0, 0)
        self.session_combo = QtGui.QComboBox()
        for s in found:
            self.session_combo.addItem(s.Label, s.Name)
        if self.session is not None:
            self.session_combo.setCurrentIndex(max(0, self.session_combo.findData(self.session.Name)))
        self.session_combo.currentIndexChanged.connect(self._session_changed)
        self.method_combo = QtGui.QComboBox()
        for key, text in METHODS:
            self.method_combo.addItem(text, key)
        if self.session is not None and getattr(self.session, "Method", "full") == "seed":
            self.method_combo.setCurrentIndex(1)
        for combo in (self.session_combo, self.method_combo):
            # long texts must not widen the panel beyond the task view
            combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
            combo.setMinimumContentsLength(12)
        setup.addRow("Session", self.session_combo)
        setup.addRow("Method", self.method_combo)
        layout.addWidget(self.setup_widget)
        row = QtGui.QHBoxLayout()
        self.run_button = QtGui.QPushButton(QtGui.QIcon(icon("ThreePlanes_Calibrate")), "Run")
        self.run_button.clicked.connect(self.run)
        self.cancel_button = QtGui.QPushButton("Cancel run")
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel)
        row.addWidget(self.run_button)
        row.addWidget(self.cancel_button)
        layout.addLayout(row)
        self.progress = QtGui.QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setValue(0)
        self.progress.setFormat("%p%")
        layout.addWidget(self.progress)
        self.status_label = QtGui.QLabel()
        self.status_label.setWordWrap(True)
        self.status_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.status_label.setMinimumHeight(3 * self.form.fontMetrics().lineSpacing())
        layout.addWidget(self.status_label)

        self.tabs = QtGui.QTabWidget()
        self.tabs.setEnabled(False)
        table_one = QtGui.QWidget()
        t1 = QtGui.QVBoxLayout(table_one)
        link_row = QtGui.QHBoxLayout()
        link_row.addWidget(QtGui.QLabel("Link"))
        self.link_combo = QtGui.QComboBox()
        self.link_combo.addItems([str(i) for i in range(1, 7)] + ["all"])
        self.link_combo.setCurrentIndex(3)  # the paper shows link 4
        self.link_combo.currentIndexChanged.connect(lambda _i: self._fill_table_one())
        link_row.addWidget(self.link_combo)
        link_row.addStretch(1)
        t1.addLayout(link_row)
        self.table_one = self._table()
        t1.addWidget(self.table_one)
        self.table_two = self._table()
        self.errors_note = QtGui.QLabel()
        self.errors_note.setWordWrap(True)
        table_two = QtGui.QWidget()
        t2 = QtGui.QVBoxLayout(table_two)
        t2.addWidget(self.table_two)
        t2.addWidget(self.errors_note)
        self.plots = QtGui.QWidget()
        self.plots_layout = QtGui.QVBoxLayout(self.plots)
        scroll = QtGui.QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(self.plots)
        self.tabs.addTab(table_one, "Table I")
        self.tabs.addTab(table_two, "Table II")
        self.tabs.addTab(scroll, "Figures 4-10")
        self.tabs.setMinimumHeight(420)
        layout.addWidget(self.tabs)
        self._session_changed()

    @staticmethod
    def _table():
        table = QtGui.QTableWidget(0, 0)
        table.verticalHeader().setVisible(False)
        table.setEditTriggers(QtGui.QAbstractItemView.NoEditTriggers)
        table.horizontalHeader().setSectionResizeMode(QtGui.QHeaderView.ResizeToContents)
        return table

    def _session_changed(self, _index=None):
        name = self.session_combo.currentData()
        self.session = self.doc.getObject(name) if name else None
        if self.session is None:
            self.run_button.setEnabled(False)
            self._status("The document has no calibration session: import measurements first.",
                         ERROR_STYLE)
            return
        count = len(session_data.measurements_of(self.session))
        self.run_button.setEnabled(count > 0)
        self._status(f"{self.session.Label}: {count} measured poses. Choose the method and run.",
                     "")

    def _status(self, text, style):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(style)

    # -- running ---------------------------------------------------------------
    def method(self):
        return self.method_combo.currentData()

    def run(self):
        """Start the calibration in a worker thread (returns at once)."""
        if self.is_running():
            return
        try:
            nominal, measurements, motors = session_data.calibration_inputs(self.session)
        except InputError as error:
            self._status(f"Cannot calibrate: {error}", ERROR_STYLE)
            return
        self.outcome = None
        self.tabs.setEnabled(False)
        self.progress.setValue(0)
        self._handled = False
        self.worker = CalibrationWorker(nominal, measurements, motors, self.method())
        self.worker.progressed.connect(self.relay.progressed, QtCore.Qt.QueuedConnection)
        self.worker.succeeded.connect(self.relay.succeeded, QtCore.Qt.QueuedConnection)
        self.worker.failed.connect(self.relay.failed, QtCore.Qt.QueuedConnection)
        self.run_button.setEnabled(False)
        self.cancel_button.setEnabled(True)
        self.method_combo.setEnabled(False)
        self._status("Calibrating...", "")
        self.worker.start()

    def cancel(self):
        if self.is_running():
            self.worker.cancel_requested = True
            self._status("Cancelling...", WARN_STYLE)

    def is_running(self):
        """The worker runs, or its last signal has not reached the panel yet."""
        return self.worker is not None and (self.worker.isRunning() or not self._handled)

    def _idle(self):
        self._handled = True
        self.run_button.setEnabled(True)
        self.cancel_button.setEnabled(False)
        self.method_combo.setEnabled(True)

    def _on_progress(self, fraction, message):
        self.progress.setValue(int(round(1000 * min(max(fraction, 0.0), 1.0))))
        self._status(message, "")

    def _on_failure(self, message):
        self._idle()
        self.progress.setValue(0)
        self._status(message, WARN_STYLE if message.startswith("Cancelled") else ERROR_STYLE)

    def _on_success(self, outcome):
        self._idle()
        self.outcome = outcome
        self.progress.setValue(1000)
        result = outcome["result"]
        self.show_results(nominal=self.worker.inputs[0], identified=result.params,
                          std=result.std, before=outcome["before"], after=outcome["after"],
                          pose_numbers=outcome["errors"]["pose_numbers"],
                          pose_label="calibration pose")
        text = (f"Done ({result.method}): {len(result.poses)} poses. "
                "OK keeps the result in the document.")
        if outcome["warnings"]:
            self._status(text + " Warning: " + "; ".join(outcome["warnings"]), WARN_STYLE)
        else:
            self._status(text, OK_STYLE)

    # -- results -----------------------------------------------------------------
    def show_results(self, nominal, identified, std, before, after, pose_numbers, pose_label):
        """Fill Table I, Table II and the figures (errors in um and arc-minutes)."""
        self.shown = {"nominal": nominal, "identified": identified, "std": std,
                      "before": before, "after": after, "pose_numbers": list(pose_numbers),
                      "pose_label": pose_label}
        self._fill_table_one()
        self._fill_table_two()
        self._fill_plots()
        self.tabs.setEnabled(True)

    def _fill(self, table, cells, numeric_from=2):
        table.clear()
        table.setColumnCount(len(cells[0]))
        table.setRowCount(len(cells) - 1)
        table.setHorizontalHeaderLabels(cells[0])
        for r, row in enumerate(cells[1:]):
            for c, text in enumerate(row):
                item = QtGui.QTableWidgetItem(text)
                if c >= numeric_from:
                    item.setTextAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
                table.setItem(r, c, item)

    def _fill_table_one(self):
        if not self.shown:
            return
        from ThreePlanesWorkbench.report.tables import table_one_cells, table_one_rows
        choice = self.link_combo.currentText()
        links = None if choice == "all" else [int(choice)]
        shown = self.shown
        self._fill(self.table_one, table_one_cells(
            table_one_rows(shown["nominal"], shown["identified"], shown["std"], links=links)))

    def _fill_table_two(self):
        from ThreePlanesWorkbench.report.tables import table_two_rows
        length_name, length_factor = preferences.length_unit()
        angle_name, angle_factor = preferences.angle_unit()
        cells = [["pose variable", "unit", "pre-calibration", "post-calibration"]]
        for name, unit, before, after in table_two_rows(self.shown["before"],
                                                        self.shown["after"]):
            # report units are um and arc-minutes; shown in the preferred units
            scale = length_factor / 1000.0 if unit == "um" else angle_factor / 60.0
            shown = length_name if unit == "um" else angle_name
            cells.append([name, shown, f"{before * scale:.4f}", f"{after * scale:.4f}"])
        self._fill(self.table_two, cells)
        self.errors_note.setText(
            "RMS over the calibration poses of measured minus predicted pose, with the "
            "nominal (pre) and the identified (post) parameters."
            if self.shown["pose_label"] == "calibration pose" else
            "RMS over the verification poses of reached minus desired pose, driven with the "
            "nominal (pre) and the identified (post) parameters.")

    def _fill_plots(self):
        from ThreePlanesWorkbench.report.plots import FIGURES
        while self.plots_layout.count():
            item = self.plots_layout.takeAt(0)
            if item.widget() is not None:
                item.widget().deleteLater()
        self.figure_labels = []
        shown = self.shown
        for spec in FIGURES:
            pixmap = QtGui.QPixmap()
            pixmap.loadFromData(figure_png(spec, shown["before"], shown["after"],
                                           shown["pose_numbers"], shown["pose_label"]))
            label = QtGui.QLabel()
            label.setPixmap(pixmap.scaledToWidth(340, QtCore.Qt.SmoothTransformation))
            label.setToolTip(spec[1])
            self.plots_layout.addWidget(label)
            self.figure_labels.append(label)

    # -- task dialog API -----------------------------------------------------
    def getStandardButtons(self):  # noqa: N802 - FreeCAD API
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Close)

    def accept(self):
        if self.is_running():
            self._status("Still calibrating: wait or cancel the run first.", WARN_STYLE)
            return False
        if not self.outcome:
            self._status("Run a calibration first (or Close).", WARN_STYLE)
            return False
        from ThreePlanesWorkbench.document import make
        try:
            self.created = make.make_result(self.session, self.outcome["result"],
                                            nominal=self.worker.inputs[0],
                                            pose_errors=self.outcome["errors"])
        except InputError as error:
            self._status(f"Not saved: {error}", ERROR_STYLE)
            return False
        FreeCADGui.Control.closeDialog()
        return True

    def reject(self):
        if self.is_running():
            self.worker.cancel_requested = True
            self.worker.wait(10000)
        FreeCADGui.Control.closeDialog()
        return True


class ResultPanel(CalibratePanel):
    """A kept Result, shown again (double-click it in the tree): its tables and figures."""

    def __init__(self, result):
        from ThreePlanesWorkbench.document import make
        self.doc = result.Document
        self.session = None
        self.worker = None
        self.outcome = None
        self.shown = None
        self.created = None
        self.result = result
        self._build_form([])
        self.form.setWindowTitle(f"Calibration result: {result.Label}")
        for widget in (self.setup_widget, self.run_button, self.cancel_button, self.progress):
            widget.hide()
        data = make.result_report_data(result)
        self.show_results(nominal=data.nominal, identified=data.identified, std=data.std,
                          before=data.errors_before, after=data.errors_after,
                          pose_numbers=data.pose_numbers, pose_label=data.pose_label)
        self._status(f"{result.Label}: method {result.Method}, {len(result.PosesUsed)} poses "
                     f"({result.PoseErrorsKind} errors).", OK_STYLE)

    def getStandardButtons(self):  # noqa: N802 - FreeCAD API
        return int(QtGui.QDialogButtonBox.Close)

    def reject(self):
        FreeCADGui.Control.closeDialog()
        return True
