"""Task panel: calibrate, without freezing the GUI, then read Table I, Table II and the plots.

The engine's ``calibrate`` runs as a job of the panel's worker
(:class:`~.worker.TaskWorker`, off the GUI thread); its progress callback
feeds the progress bar and raises :class:`Cancelled` when the user presses
Cancel. When it is done the panel shows the paper's Table I (nominal and
identified parameters of a link), Table II (RMS pose errors before and after)
and Figures 4-10 (per-pose errors before and after), and OK keeps the result in
the document (one undoable transaction, through the document layer).

Before/after errors here are those of the calibration poses (the document
layer's ``calibration_pose_errors``): for every measured pose, measured bTp(k)
minus the pose that the nominal (before) or the identified (after) parameters
predict for its motor displacements; an in-sample fit, not an independent
verification, and the panel says so. The diagnostics the calibration returns
with its result (and only those) are listed under the status line, and
the identifiability report (rank, condition, what the poses cannot separate) has
a view of its own.

The panel fits FreeCAD's default Combo View (264 px): the views are chosen with
a combo box instead of a tab bar that would be cut, figures scale to the width.
"""

import io
import json
import math

import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import make
from ThreePlanesWorkbench.document.make import calibration_pose_errors
from ThreePlanesWorkbench.engine.identifiability import EQUATIONS_PER_POSE, more_poses_needed
from ThreePlanesWorkbench.engine.model_calibration import calibrate_model
from ThreePlanesWorkbench.gui import preferences, session_data
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
from ThreePlanesWorkbench.gui.worker import TaskWorker
from ThreePlanesWorkbench.report.tables import table_one_cells, table_one_rows, table_two_rows

#: (key, text shown, tooltip): short texts, the panel is narrow
METHODS = (("full", "full (all points)", "Ours: all probe points at once (most accurate)"),
           ("seed", "seed (paper, eqn 9)", "The paper's: per link, eqn 9 on the measured poses"))
#: The models beyond the 60 geometric parameters (engine/model_calibration.py): key given
#: to calibrate_model, combo text, tooltip.
MODELS = (("geometric", "geometric (60)", "The paper's 60 geometric parameters"),
          ("drive", "+ drives", "Per motor: scale, lead error at the screw pitch, backlash"),
          ("compliance", "+ compliance", "Links shortened under the platform's weight"),
          ("drive,compliance", "+ drives, compliance", "Both terms"))
#: The views of the results (combo text, tooltip), in the order of the stacked pages.
VIEWS = (("Table I: parameters", "Nominal and identified parameters of a link (the paper's Table I)"),
         ("Table II: pose errors", "RMS pose errors before and after (the paper's Table II)"),
         ("Figures 4-10", "Per-pose errors before and after (the paper's Figures 4-10)"),
         ("Identifiability", "What the poses determine: rank, condition, combinations "
                             "of parameters they cannot separate"))
IN_SAMPLE_NOTE = ("Fit at the calibration poses (in-sample), not a verification: RMS of "
                  "measured minus predicted pose at the poses the parameters were fitted to "
                  "(pre: nominal, post: identified). It looks good even when the calibration "
                  "is poor; only poses left out of the fit (verify) show the accuracy reached.")
IN_SAMPLE_STYLE = "color: #a05000;"  # the warning colour, not bold: a note to read, not an alarm
VERIFICATION_NOTE = ("RMS over the verification poses (not used in the fit) of reached minus "
                     "desired pose, driven with the nominal (pre) and the identified (post) "
                     "parameters.")


class Cancelled(Exception):
    """Raised from the progress callback to stop a calibration."""


class CalibrationJob:
    """``calibrate`` and the calibration poses' errors, as a job of the panel's worker.

    Reports ``progress`` ((fraction, message)), then ``succeeded`` (the outcome
    dict) or ``failed`` (the message shown); ``cancel_requested`` stops it at
    the next progress callback.
    """

    def __init__(self, nominal, measurements, motors, method, model_options=None):
        self.inputs = (nominal, measurements, motors, method)
        #: calibrate_model's model, screw_pitch_mm, gravity (default: geometric)
        self.model_options = dict(model_options or {})
        self.cancel_requested = False
        self.outcome = None
        self.report = None

    def _progress(self, fraction, message):
        if self.cancel_requested:
            raise Cancelled()
        self.report("progress", (float(fraction), str(message)))

    def __call__(self, report):
        self.report = report
        nominal, measurements, motors, method = self.inputs
        try:
            # The calibration's own diagnostics come back with its result (other
            # threads' warnings never reach this list).
            diagnostics = Diagnostics()
            # The chosen model, checked against the CMM's noise (engine/adequacy.py).
            result = calibrate_model(nominal, measurements, motors, method=method,
                                     progress=self._progress, diagnostics=diagnostics,
                                     **self.model_options)
            errors = calibration_pose_errors(nominal, result)
            self.outcome = {"result": result, "errors": errors,
                            "before": errors["before"], "after": errors["after"],
                            "warnings": diagnostics.messages()}
        except Cancelled:
            self.outcome = "cancelled"
            report("failed", "Cancelled: nothing was changed.")
            return
        except (InputError, ValueError) as error:
            self.outcome = error
            report("failed", f"Calibration failed: {error}")
            return
        except Exception as error:  # a job that dies silently freezes the panel
            self.outcome = error
            report("failed", f"Calibration failed (internal error {type(error).__name__}: "
                             f"{error}); please report it.")
            return
        report("succeeded", self.outcome)


class FigureLabel(QtGui.QLabel):
    """A figure that scales to the width it is given (never wider than the panel)."""

    def __init__(self, pixmap, max_width=340):
        super().__init__()
        self.original = pixmap
        self.max_width = max_width
        self.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.setMinimumWidth(80)
        self._scale(max_width)

    def _scale(self, width):
        width = max(1, min(int(width), self.max_width))
        if self.pixmap() is None or self.pixmap().width() != width:
            self.setPixmap(self.original.scaledToWidth(width, QtCore.Qt.SmoothTransformation))

    def hasHeightForWidth(self):  # Qt API
        return True

    def heightForWidth(self, width):  # Qt API
        w = min(width, self.max_width)
        return int(math.ceil(w * self.original.height() / max(self.original.width(), 1)))

    def sizeHint(self):  # Qt API
        return QtCore.QSize(self.max_width, self.heightForWidth(self.max_width))

    def resizeEvent(self, event):  # Qt API
        self._scale(event.size().width())
        super().resizeEvent(event)


def identifiability_text(data):
    """The identifiability report in words (plain text), from ``CalibrationResult.identifiability``.

    ``data`` is the dict of the full method (rank, unknowns, rows, condition,
    observability, unresolved, weak) or of the seed method (per_link), as
    calibrated or as read back from a Result's JSON (inf/NaN there are null).
    """
    def number(value):
        return "infinite" if value is None or not math.isfinite(float(value)) else f"{float(value):.3g}"

    if not data:
        return "This result holds no identifiability figures."
    lines = []
    if "per_link" in data:
        lines.append("The paper's method fits each link's 9 parameters on its own "
                     "(eqn 9); per link:")
        for link in data["per_link"]:
            short = link["free_parameters"] - link["rank"]
            lines.append(f"• link {link['link']}: rank {link['rank']} of "
                         f"{link['free_parameters']}, condition {number(link['condition'])}"
                         + (f" ({short} combination{'s' if short > 1 else ''} not determined)"
                            if short > 0 else ""))
    else:
        rank, unknowns = data["rank"], data["unknowns"]
        if rank < unknowns:
            lines.append(f"Only {rank} of the {unknowns} combinations of unknowns are determined "
                         f"by these poses ({data['rows']} residuals): the measurements cannot "
                         f"tell apart the parameters of each combination below, so the "
                         f"identified values along it are not measured. "
                         f"{more_poses_text(data)}")
        else:
            lines.append(f"All {unknowns} unknowns are determined by these poses "
                         f"({data['rows']} residuals).")
        obs = data.get("observability") or {}
        lines.append(f"Condition number {number(data.get('condition'))} (column-scaled "
                     f"Jacobian; large = some combinations hardly determined)"
                     + (f", O1 {number(obs.get('O1'))}, O3 {number(obs.get('O3'))}."
                        if obs else "."))
        if data.get("unresolved"):
            lines.append("Not separated by the data:")
            lines += [f"• {item['phrase']}" for item in data["unresolved"]]
        if data.get("weak"):
            lines.append("Most weakly determined (scaled singular value):")
            lines += [f"• {item['phrase']} ({number(item.get('singular_value'))})"
                      for item in data["weak"]]
    if data.get("note"):
        lines.append(f"({data['note']})")
    return "\n".join(lines)


def more_poses_text(data):
    """What the poses lack, in words ("" when they determine every unknown): how many more
    poses at least (``engine.identifiability.more_poses_needed``)."""
    if not data:
        return ""
    if "per_link" in data:  # the paper's method: each pose adds one equation per link
        needed = max((link["free_parameters"] - link["rank"] for link in data["per_link"]),
                     default=0)
        adds = "one equation per link"
    elif data.get("rank") is not None and data.get("unknowns") is not None:
        needed = more_poses_needed(data["rank"], data["unknowns"])
        adds = f"at most {EQUATIONS_PER_POSE} equations"
    else:
        return ""
    if needed <= 0:
        return ""
    poses = "1 more pose is" if needed == 1 else f"{needed} more poses are"
    return (f"At least {poses} needed (each pose adds {adds}), moving the links differently "
            f"from the poses measured (Drive the robot: Plan poses).")


def predicted_text(prediction):
    """The full method's predicted error at new poses in words ('' without a prediction)."""
    if not prediction:
        return ""
    if prediction.get("position_um") is None:
        return f"At new poses: {prediction.get('note', 'not predictable')}."
    length_name, length_factor = preferences.length_unit()
    angle_name, angle_factor = preferences.angle_unit()
    return (f"Predicted at new poses in the calibrated range (from the parameters' covariance): "
            f"{prediction['position_um'] * length_factor / 1000.0:.4g} {length_name} position, "
            f"{prediction['angle_arcmin'] * angle_factor / 60.0:.4g}"
            f"{'' if angle_name == chr(39) else ' '}{angle_name} angle, RMS per axis "
            f"(as Table II's x, y, z and phi, theta, psi) over {prediction.get('poses', 0)} "
            f"poses.")


def figure_png(spec, before, after, pose_numbers, pose_label, dpi=80):
    """PNG bytes of one of the report's Figures 4-10."""
    # Late on purpose: matplotlib takes a second to load, needed only once results are shown.
    from ThreePlanesWorkbench.report.plots import make_figure
    return figure_bytes(make_figure(spec, before, after, pose_numbers, dpi=dpi,
                                    pose_label=pose_label))


def figure_bytes(fig):
    """PNG bytes of a matplotlib Figure."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


class CalibratePanel:
    """The panel; ``form`` is its widget, ``outcome`` the finished calibration."""

    def __init__(self, doc, session=None):
        self.doc = doc
        found = session_data.sessions(doc)
        self.session = session or (found[0] if found else None)
        self.worker = TaskWorker(self._on_report)
        self.job = None
        self.outcome = None
        self.shown = None
        self.created = None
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
        for i, (key, text, tip) in enumerate(METHODS):
            self.method_combo.addItem(text, key)
            self.method_combo.setItemData(i, tip, QtCore.Qt.ToolTipRole)
        self.method_combo.setToolTip("\n".join(f"{t}: {tip}" for _k, t, tip in METHODS))
        if self.session is not None and getattr(self.session, "Method", "full") == "seed":
            self.method_combo.setCurrentIndex(1)
        self.model_combo = QtGui.QComboBox()
        for i, (key, text, tip) in enumerate(MODELS):
            self.model_combo.addItem(text, key)
            self.model_combo.setItemData(i, tip, QtCore.Qt.ToolTipRole)
        self.model_combo.setToolTip("Terms identified beside the 60 geometric parameters")
        self.model_combo.currentIndexChanged.connect(self._model_changed)
        self.pitch_edit = QtGui.QLineEdit()
        self.pitch_edit.setPlaceholderText("mm, e.g. 5")
        self.pitch_edit.setToolTip("Lead of the tracks' ball screws (mm per turn): the period "
                                   "of the lead error the drive term identifies")
        self.gravity_edit = QtGui.QLineEdit()
        self.gravity_edit.setPlaceholderText("e.g. 0,-1,0")
        self.gravity_edit.setToolTip("Direction of gravity in the base frame {b} (GX,GY,GZ); "
                                     "the paper's set-up is 0,-1,0")
        for combo in (self.session_combo, self.method_combo, self.model_combo):
            # long texts must not widen the panel beyond the task view
            combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
            combo.setMinimumContentsLength(12)
        setup.addRow("Session", self.session_combo)
        setup.addRow("Method", self.method_combo)
        setup.addRow("Model", self.model_combo)
        setup.addRow("Pitch", self.pitch_edit)
        setup.addRow("Gravity", self.gravity_edit)
        self._model_changed()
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
        # The calibration's warnings, one per line (they are long: wrapped, selectable).
        self.warnings_label = QtGui.QLabel()
        self.warnings_label.setObjectName("warnings")
        self.warnings_label.setWordWrap(True)
        self.warnings_label.setSizePolicy(QtGui.QSizePolicy.Ignored,
                                          QtGui.QSizePolicy.Preferred)
        self.warnings_label.setStyleSheet(WARN_STYLE)
        self.warnings_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        self.warnings_label.hide()
        layout.addWidget(self.warnings_label)

        # A combo box chooses the view: a tab bar of four would be cut at 264 px.
        view_row = QtGui.QHBoxLayout()
        view_row.addWidget(QtGui.QLabel("Show"))
        self.view_combo = QtGui.QComboBox()
        for i, (text, tip) in enumerate(VIEWS):
            self.view_combo.addItem(text)
            self.view_combo.setItemData(i, tip, QtCore.Qt.ToolTipRole)
        self.view_combo.setSizeAdjustPolicy(
            QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.view_combo.setMinimumContentsLength(8)
        view_row.addWidget(self.view_combo, 1)
        self.view_widget = QtGui.QWidget()
        self.view_widget.setLayout(view_row)
        view_row.setContentsMargins(0, 0, 0, 0)
        self.view_widget.setEnabled(False)
        layout.addWidget(self.view_widget)
        self.tabs = QtGui.QStackedWidget()
        self.tabs.setEnabled(False)
        self.view_combo.currentIndexChanged.connect(self.tabs.setCurrentIndex)
        self.tabs.currentChanged.connect(self._view_changed)
        table_one = QtGui.QWidget()
        t1 = QtGui.QVBoxLayout(table_one)
        t1.setContentsMargins(0, 0, 0, 0)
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
        # six rows: shown whole, never a scroll bar of their own
        self.table_two.setSizeAdjustPolicy(QtGui.QAbstractScrollArea.AdjustToContents)
        self.table_two.setVerticalScrollBarPolicy(QtCore.Qt.ScrollBarAlwaysOff)
        self.errors_note = QtGui.QLabel()
        self.errors_note.setObjectName("errors_note")
        self.errors_note.setWordWrap(True)
        self.errors_note.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        table_two = QtGui.QWidget()
        t2 = QtGui.QVBoxLayout(table_two)
        t2.setContentsMargins(0, 0, 0, 0)
        # The note first: what these numbers are is the thing not to miss.
        t2.addWidget(self.errors_note)
        t2.addWidget(self.table_two)
        # What a verification would show, as the full method predicts it (or why it cannot).
        self.predicted_label = QtGui.QLabel()
        self.predicted_label.setObjectName("predicted")
        self.predicted_label.setWordWrap(True)
        self.predicted_label.setSizePolicy(QtGui.QSizePolicy.Ignored,
                                           QtGui.QSizePolicy.Preferred)
        t2.addWidget(self.predicted_label)
        self.plots = QtGui.QWidget()
        self.plots_layout = QtGui.QVBoxLayout(self.plots)
        self.plots_layout.setContentsMargins(0, 0, 0, 0)
        scroll = QtGui.QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarAlwaysOff)
        scroll.setWidget(self.plots)
        self.identifiability_label = QtGui.QLabel()
        self.identifiability_label.setObjectName("identifiability")
        self.identifiability_label.setWordWrap(True)
        self.identifiability_label.setAlignment(QtCore.Qt.AlignTop | QtCore.Qt.AlignLeft)
        self.identifiability_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        self.identifiability_label.setSizePolicy(QtGui.QSizePolicy.Ignored,
                                                 QtGui.QSizePolicy.Preferred)
        ident_scroll = QtGui.QScrollArea()
        ident_scroll.setWidgetResizable(True)
        ident_scroll.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarAlwaysOff)
        ident_scroll.setWidget(self.identifiability_label)
        for page in (table_one, table_two, scroll, ident_scroll):
            self.tabs.addWidget(page)
        self.tabs.setMinimumHeight(420)
        layout.addWidget(self.tabs)
        self._session_changed()

    def _view_changed(self, index):
        if self.view_combo.currentIndex() != index:
            self.view_combo.setCurrentIndex(index)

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

    def _model_changed(self, *_):
        terms = self.model_combo.currentData() or ""
        self.pitch_edit.setEnabled("drive" in terms)
        self.gravity_edit.setEnabled("compliance" in terms)

    def model_options(self):
        """``calibrate_model``'s model, screw_pitch_mm and gravity from the fields;
        InputError naming the field that cannot be used."""
        model = self.model_combo.currentData()
        options = {"model": model}
        if model == "geometric":
            return options
        if self.method() != "full":
            raise InputError("the drive and compliance terms need the full method "
                             "(Method: full)")
        if "drive" in model:
            text = self.pitch_edit.text().strip().replace(",", ".")
            try:
                pitch = float(text)
            except ValueError:
                pitch = float("nan")
            if not math.isfinite(pitch) or pitch <= 0:
                raise InputError(f"Pitch {text!r}: give the screw pitch in mm (a positive "
                                 f"number) for the drive term")
            options["screw_pitch_mm"] = pitch
        if "compliance" in model:
            text = self.gravity_edit.text().strip()
            try:
                gravity = [float(v) for v in text.split(",")]
            except ValueError:
                gravity = []
            if len(gravity) != 3 or not all(map(math.isfinite, gravity)) or not any(gravity):
                raise InputError(f"Gravity {text!r}: give gravity's direction in the base "
                                 f"frame as GX,GY,GZ (the paper's set-up: 0,-1,0)")
            options["gravity"] = gravity
        return options

    def run(self):
        """Start the calibration in a worker thread (returns at once)."""
        if self.is_running():
            return
        try:
            nominal, measurements, motors = session_data.calibration_inputs(self.session)
            model_options = self.model_options()
        except InputError as error:
            self._status(f"Cannot calibrate: {error}", ERROR_STYLE)
            return
        self.outcome = None
        self.tabs.setEnabled(False)
        self.view_widget.setEnabled(False)
        self._show_warnings([])
        self.progress.setValue(0)
        self._handled = False
        self.job = CalibrationJob(nominal, measurements, motors, self.method(), model_options)
        self.run_button.setEnabled(False)
        self.cancel_button.setEnabled(True)
        for field in (self.method_combo, self.model_combo, self.pitch_edit, self.gravity_edit):
            field.setEnabled(False)
        self._status("Calibrating...", "")
        self.worker.submit("calibrate", self.job)

    def cancel(self):
        if self.is_running():
            self.job.cancel_requested = True
            self._status("Cancelling...", WARN_STYLE)

    def is_running(self):
        """The calibration runs, or its last report has not reached the panel yet."""
        return self.job is not None and (self.worker.pending() or not self._handled)

    def _idle(self):
        self._handled = True
        self.run_button.setEnabled(True)
        self.cancel_button.setEnabled(False)
        self.method_combo.setEnabled(True)
        self.model_combo.setEnabled(True)
        self._model_changed()

    def _on_report(self, kind, payload):
        """The worker's reports (GUI thread): the job's own; busy/idle need nothing."""
        if kind == "progress":
            self._on_progress(*payload)
        elif kind == "succeeded":
            self._on_success(payload)
        elif kind in ("failed", "error"):
            self._on_failure(payload)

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
        self.show_results(nominal=self.job.inputs[0], identified=result.params,
                          std=result.std, before=outcome["before"], after=outcome["after"],
                          pose_numbers=outcome["errors"]["pose_numbers"],
                          pose_label="calibration pose",
                          identifiability=result.identifiability,
                          statistics=result.statistics)
        text = (f"Done ({result.method}): {len(result.poses)} poses. "
                "OK keeps the result in the document.")
        self._show_warnings(outcome["warnings"])
        if outcome["warnings"]:
            count = len(outcome["warnings"])
            self._status(f"{text} {count} warning{'s' if count > 1 else ''}:", WARN_STYLE)
        else:
            self._status(text, OK_STYLE)

    def _show_warnings(self, texts):
        self.warnings_label.setText("\n".join(f"• {t}" for t in texts))
        self.warnings_label.setVisible(bool(texts))

    # -- results -----------------------------------------------------------------
    def show_results(self, nominal, identified, std, before, after, pose_numbers, pose_label,
                     identifiability=None, statistics=None):
        """Fill Table I, Table II, the figures (errors in um and arc-minutes) and the
        identifiability view (``CalibrationResult.identifiability``); ``statistics``
        (``CalibrationResult.statistics``) gives the predicted error at new poses."""
        self.shown = {"nominal": nominal, "identified": identified, "std": std,
                      "before": before, "after": after, "pose_numbers": list(pose_numbers),
                      "pose_label": pose_label,
                      "pattern": ((statistics or {}).get("adequacy") or {}).get("pattern")}
        self._fill_table_one()
        self._fill_table_two()
        self._fill_plots()
        self.identifiability_label.setText(identifiability_text(identifiability or {}))
        self.predicted_label.setText(predicted_text((statistics or {}).get("predicted_pose_error")))
        self.predicted_label.setVisible(bool(self.predicted_label.text()))
        self.tabs.setEnabled(True)
        self.view_widget.setEnabled(True)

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
        header = table.horizontalHeader()
        header.setSectionResizeMode(QtGui.QHeaderView.ResizeToContents)
        # the last column takes the width left: no sideways scrolling when the columns fit
        header.setSectionResizeMode(len(cells[0]) - 1, QtGui.QHeaderView.Stretch)

    def _fill_table_one(self):
        if not self.shown:
            return
        choice = self.link_combo.currentText()
        links = None if choice == "all" else [int(choice)]
        shown = self.shown
        cells = table_one_cells(
            table_one_rows(shown["nominal"], shown["identified"], shown["std"], links=links))
        # short headers (the panel is narrow), the full words in their tooltips
        full = list(cells[0])
        cells[0] = [{"parameter": "", "identified": "ident."}.get(h, h) for h in full]
        self._fill(self.table_one, cells)
        for c, text in enumerate(full):
            self.table_one.horizontalHeaderItem(c).setToolTip(
                f"{text} (mm; u unit-free)" if c >= 2 else text)
        # the link's number is in every symbol (P4x ...): its column only takes width
        self.table_one.setColumnHidden(0, True)

    def _fill_table_two(self):
        length_name, length_factor = preferences.length_unit()
        angle_name, angle_factor = preferences.angle_unit()
        in_sample = self.shown["pose_label"] == "calibration pose"
        cells = [["RMS", "pre", "post (fit)" if in_sample else "post"]]
        for name, unit, before, after in table_two_rows(self.shown["before"],
                                                        self.shown["after"]):
            # report units are um and arc-minutes; shown in the preferred units
            scale = length_factor / 1000.0 if unit == "um" else angle_factor / 60.0
            shown = length_name if unit == "um" else angle_name
            cells.append([f"{name} ({shown})", f"{before * scale:.4f}", f"{after * scale:.4f}"])
        self._fill(self.table_two, cells, numeric_from=1)
        tips = ("pose variable (unit)", "pre-calibration: with the nominal parameters",
                "post-calibration: with the identified parameters"
                + (", at the poses they were fitted to (in-sample)" if in_sample else ""))
        for c, tip in enumerate(tips):
            self.table_two.horizontalHeaderItem(c).setToolTip(tip)
        self.errors_note.setText(IN_SAMPLE_NOTE if in_sample else VERIFICATION_NOTE)
        self.errors_note.setStyleSheet(IN_SAMPLE_STYLE if in_sample else "")

    def _fill_plots(self):
        # Late on purpose, as in figure_png: matplotlib loads with the first results.
        from ThreePlanesWorkbench.report.plots import FIGURES, PATTERN_FIGURE, make_pattern_figure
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
            label = FigureLabel(pixmap)
            label.setToolTip(spec[1])
            self.plots_layout.addWidget(label)
            self.figure_labels.append(label)
        if shown.get("pattern"):
            # The model adequacy's residual pattern (engine/adequacy.py): drives, drift.
            pixmap = QtGui.QPixmap()
            pixmap.loadFromData(figure_bytes(make_pattern_figure(shown["pattern"], dpi=80)))
            label = FigureLabel(pixmap)
            label.setToolTip(PATTERN_FIGURE[1])
            self.plots_layout.addWidget(label)
            self.figure_labels.append(label)

    # -- task dialog API -----------------------------------------------------
    def getStandardButtons(self):  # FreeCAD API
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Close)

    def accept(self):
        if self.is_running():
            self._status("Still calibrating: wait or cancel the run first.", WARN_STYLE)
            return False
        if not self.outcome:
            self._status("Run a calibration first (or Close).", WARN_STYLE)
            return False
        lacking = more_poses_text(self.outcome["result"].identifiability)
        if lacking and not self.keep_underdetermined(lacking):
            self._status("Not kept: the result is under-determined. " + lacking, WARN_STYLE)
            return False
        try:
            self.created = make.make_result(self.session, self.outcome["result"],
                                            nominal=self.job.inputs[0],
                                            pose_errors=self.outcome["errors"],
                                            warnings=[str(w) for w in
                                                      self.outcome["warnings"]])
        except InputError as error:
            self._status(f"Not saved: {error}", ERROR_STYLE)
            return False
        FreeCADGui.Control.closeDialog()
        return True

    def keep_underdetermined(self, lacking):
        """Ask before keeping a Result the poses do not determine; True to keep it."""
        box = QtGui.QMessageBox(QtGui.QMessageBox.Warning, "Keep an under-determined result?",
                                "These poses do not determine every parameter: along the "
                                "combinations they leave open, the identified values are not "
                                f"measured.\n\n{lacking}", QtGui.QMessageBox.NoButton,
                                self.form)
        keep = box.addButton("Keep it", QtGui.QMessageBox.AcceptRole)
        box.setDefaultButton(box.addButton("Do not keep", QtGui.QMessageBox.RejectRole))
        box.exec_()
        return box.clickedButton() is keep

    def reject(self):
        if self.is_running():
            self.job.cancel_requested = True
            self.worker.finish(10000)
        FreeCADGui.Control.closeDialog()
        return True


class ResultPanel(CalibratePanel):
    """A kept Result, shown again (double-click it in the tree): its tables and figures."""

    def __init__(self, result):
        self.doc = result.Document
        self.session = None
        self.worker = None
        self.job = None
        self.outcome = None
        self.shown = None
        self.created = None
        self.result = result
        self._build_form([])
        self.form.setWindowTitle(f"Calibration result: {result.Label}")
        for widget in (self.setup_widget, self.run_button, self.cancel_button, self.progress):
            widget.hide()
        data = make.result_report_data(result)
        kept = json.loads(result.ParametersJson)
        self.show_results(nominal=data.nominal, identified=data.identified, std=data.std,
                          before=data.errors_before, after=data.errors_after,
                          pose_numbers=data.pose_numbers, pose_label=data.pose_label,
                          identifiability=kept.get("identifiability"),
                          statistics=kept.get("statistics"))
        self._show_warnings(list(getattr(result, "Warnings", [])))
        errors_of = ("the calibration poses (in-sample fit)"
                     if data.pose_label == "calibration pose" else "verification poses")
        self._status(f"{result.Label}: method {result.Method}, calibrated on "
                     f"{len(result.PosesUsed)} poses; Table II: errors of {errors_of}.",
                     OK_STYLE)

    def getStandardButtons(self):  # FreeCAD API
        return int(QtGui.QDialogButtonBox.Close)

    def reject(self):
        FreeCADGui.Control.closeDialog()
        return True
