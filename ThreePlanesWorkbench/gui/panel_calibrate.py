"""Task panel: calibrate, without freezing the GUI, then a summary and Show results.

The calibration (``usecases.measured_calibration``) runs as a job of the panel's worker
(:class:`~.worker.TaskWorker`, off the GUI thread); its progress callback
feeds the progress bar and raises :class:`Cancelled` when the user presses
Cancel. When it is done the panel says in a few lines how the fit went (the
worst RMS before and after, whether the poses determine every parameter, the
error predicted at new poses) and Show results opens the results view
(``gui/results_tabs.py``: Tables I and II, the figures and the identifiability
report in a document tab of their own); OK keeps the result in the document (one
undoable transaction, through the document layer).

Before/after errors here are those of the calibration poses
(``usecases.calibration_pose_errors``): for every measured pose, measured bTp(k)
minus the pose that the nominal (before) or the identified (after) parameters
predict for its motor displacements; an in-sample fit, not an independent
verification, and the panel says so. The diagnostics the calibration returns
with its result (and only those) are listed under the status line.

The form is ``resources/ui/calibrate.ui``; it fits FreeCAD's default Combo View
(264 px).
"""

import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import calibration_sessions, make_result
from ThreePlanesWorkbench.engine.calibrate.calibration import METHODS
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
from ThreePlanesWorkbench.gui.worker import TaskWorker
from ThreePlanesWorkbench.report.tables import worst_rms_text
from ThreePlanesWorkbench.usecases.calibration_summary import predicted_at_new_poses_text
from ThreePlanesWorkbench.usecases.model_options import calibration_model_options
from ThreePlanesWorkbench.usecases.identifiability_words import more_poses_text
from ThreePlanesWorkbench.usecases.measured_calibration import calibrate_measured

#: Each calibration method's (text shown, tooltip), for the keys of calibration.METHODS:
#: short texts, the panel is narrow
METHOD_TEXTS = {"full": ("full (all points)", "Ours: all probe points at once (most accurate)"),
                "seed": ("seed (paper, eqn 9)", "The paper's: per link, eqn 9 on the measured poses")}
#: The models beyond the 60 geometric parameters (engine/calibrate/model_calibration.py): key given
#: to calibrate_model, combo text, tooltip.
MODELS = (("geometric", "geometric (60)", "The paper's 60 geometric parameters"),
          ("drive", "+ drives", "Per motor: scale, lead error at the screw pitch, backlash"),
          ("compliance", "+ compliance", "Links shortened under the platform's weight"),
          ("drive,compliance", "+ drives, compliance", "Both terms"))
IN_SAMPLE_STYLE = "color: #a05000;"  # the warning colour, not bold: a note to read, not an alarm


class Cancelled(Exception):
    """Raised from the progress callback to stop a calibration."""


class CalibrationJob:
    """The calibration and its poses' errors (``usecases.measured_calibration``), as a job
    of the panel's worker.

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
            self.outcome = calibrate_measured(nominal, measurements, motors, method=method,
                                              progress=self._progress,
                                              diagnostics=Diagnostics(), **self.model_options)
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


class CalibratePanel:
    """The panel; ``form`` is its widget, ``outcome`` the finished calibration."""

    def __init__(self, doc, session=None):
        self.doc = doc
        found = calibration_sessions.sessions(doc)
        self.session = session or (found[0] if found else None)
        self.worker = TaskWorker(self._on_report)
        self.job = None
        self.outcome = None
        self.shown = None
        self.created = None
        self._build_form(found)

    # -- widgets -------------------------------------------------------------
    def _build_form(self, found):
        """The form of ``resources/ui/calibrate.ui``; the sessions, methods and models
        listed, the icons, the room the status keeps and the connections are set here."""
        self.form = load_form("calibrate")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_Calibrate")))
        find = finder(self.form)
        self.setup_widget = find(QtGui.QWidget, "setupWidget")
        self.session_combo = find(QtGui.QComboBox, "sessionCombo")
        for s in found:
            self.session_combo.addItem(s.Label, s.Name)
        if self.session is not None:
            self.session_combo.setCurrentIndex(max(0, self.session_combo.findData(self.session.Name)))
        self.session_combo.currentIndexChanged.connect(self._session_changed)
        self.method_combo = find(QtGui.QComboBox, "methodCombo")
        for i, key in enumerate(METHODS):
            text, tip = METHOD_TEXTS[key]
            self.method_combo.addItem(text, key)
            self.method_combo.setItemData(i, tip, QtCore.Qt.ToolTipRole)
        self.method_combo.setToolTip("\n".join("{}: {}".format(*METHOD_TEXTS[k]) for k in METHODS))
        if self.session is not None and getattr(self.session, "Method", "full") == "seed":
            self.method_combo.setCurrentIndex(1)
        self.model_combo = find(QtGui.QComboBox, "modelCombo")
        for i, (key, text, tip) in enumerate(MODELS):
            self.model_combo.addItem(text, key)
            self.model_combo.setItemData(i, tip, QtCore.Qt.ToolTipRole)
        self.model_combo.currentIndexChanged.connect(self._model_changed)
        self.pitch_edit = find(QtGui.QLineEdit, "pitchEdit")
        self.gravity_edit = find(QtGui.QLineEdit, "gravityEdit")
        self._model_changed()
        self.run_button = find(QtGui.QPushButton, "runButton")
        self.run_button.setIcon(QtGui.QIcon(icon("ThreePlanes_Calibrate")))
        self.run_button.clicked.connect(self.run)
        self.cancel_button = find(QtGui.QPushButton, "cancelButton")
        self.cancel_button.clicked.connect(self.cancel)
        self.progress = find(QtGui.QProgressBar, "progress")
        self.status_label = find(QtGui.QLabel, "status")
        self.status_label.setMinimumHeight(3 * self.form.fontMetrics().lineSpacing())
        self.warnings_label = find(QtGui.QLabel, "warnings")
        self.warnings_label.setStyleSheet(WARN_STYLE)
        self.warnings_label.hide()
        # What the fit gave, in a few lines; the tables, figures and the identifiability
        # report are in the results view (a document tab), not squeezed in here.
        self.summary_label = find(QtGui.QLabel, "summary")
        self.summary_label.setStyleSheet(IN_SAMPLE_STYLE)
        self.identifiability_label = find(QtGui.QLabel, "identifiability")
        self.predicted_label = find(QtGui.QLabel, "predicted")
        for label in (self.summary_label, self.identifiability_label, self.predicted_label):
            label.hide()
        self.show_button = find(QtGui.QPushButton, "showButton")
        self.show_button.setIcon(QtGui.QIcon(icon("ThreePlanes_ShowResults")))
        self.show_button.clicked.connect(self.show_results_view)
        self.results_view = None
        self._session_changed()

    def _session_changed(self, _index=None):
        name = self.session_combo.currentData()
        self.session = self.doc.getObject(name) if name else None
        if self.session is None:
            self.run_button.setEnabled(False)
            self._status("The document has no calibration session: import measurements first.",
                         ERROR_STYLE)
            return
        count = len(calibration_sessions.measurements_of(self.session))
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
        return calibration_model_options(self.model_combo.currentData(), self.method(),
                                         self.pitch_edit.text(), self.gravity_edit.text())

    def run(self):
        """Start the calibration in a worker thread (returns at once)."""
        if self.is_running():
            return
        try:
            nominal, measurements, motors = calibration_sessions.calibration_inputs(self.session)
            model_options = self.model_options()
        except InputError as error:
            self._status(f"Cannot calibrate: {error}", ERROR_STYLE)
            return
        self.outcome = None
        self.show_button.setEnabled(False)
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
        self.show_summary(outcome["errors"]["before"], outcome["errors"]["after"],
                          result.identifiability, result.statistics)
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
    def show_summary(self, before, after, identifiability, statistics):
        """The fit in a few lines: the worst RMS before and after (in-sample), whether the
        poses determine every parameter, the error predicted at new poses."""
        self.summary_label.setText(worst_rms_text(
            before, after, "calibration poses (in-sample fit, not a verification)",
            preferences.length_unit(), preferences.angle_unit_in_words()))
        lacking = more_poses_text(identifiability)
        self.identifiability_label.setText(
            (lacking or "The poses determine every parameter.") if identifiability else "")
        self.identifiability_label.setStyleSheet(WARN_STYLE if lacking else "")
        self.predicted_label.setText(predicted_at_new_poses_text(
            (statistics or {}).get("predicted_pose_error"), preferences.length_unit(),
            preferences.angle_unit()))
        for label in (self.summary_label, self.identifiability_label, self.predicted_label):
            label.setVisible(bool(label.text()))
        self.show_button.setEnabled(True)

    def show_results_view(self):
        """Open the results view of the calibration just run (not kept yet)."""
        # Late on purpose: the view brings matplotlib (a second to load), needed only here.
        from ThreePlanesWorkbench.gui.results_tabs import show_results
        from ThreePlanesWorkbench.usecases.results_content import calibration_content
        if not self.outcome:
            return None
        title = f"{self.session.Label if self.session else 'calibration'}, not kept yet " \
                f"({self.outcome['result'].method})"
        content = calibration_content(title, self.job.inputs[0], self.outcome["result"],
                                      self.outcome["errors"], preferences.length_unit(),
                                      preferences.angle_unit_in_words(),
                                      self.outcome["warnings"])
        self.results_view = show_results(content, document=self.doc.Name)
        return self.results_view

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
            self.created = make_result.make_result(self.session, self.outcome["result"],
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
