"""Task panel: import CMM probe points (CSV, DMIS, QIF; one file, several, or a folder).

The panel reads the files with the formats layer, lists the CMM's feature
labels, lets the user map them to alpha, beta and gamma, and previews per
pose and plane the number of points and the flatness (fitted by the engine).
Errors are shown in the panel, never as a traceback. The files are read as a
job of the panel's worker (:class:`~.worker.TaskWorker`, off the GUI thread):
the status line tells the bytes read as the readers report them, the panel
stays responsive, and a read that fails, is replaced by another or is
cancelled with the panel leaves nothing behind (the document is changed only
by OK). OK adds the poses to the
document in one undoable transaction (through the document layer), with the
motor displacements file when one is given.

Files that do not declare their units are read in the units chosen (mm or
inch; the default from the preferences), a file that declares other units is
refused. The form is ``resources/ui/import_points.ui``; it fits FreeCAD's default
Combo View (264 px): buttons under their fields, short labels with tooltips, path
fields scrolled to the file name.
"""

import os
import threading
import time

import numpy as np

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.core.diagnostics import NOTE, WARNING, Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.core.points import PLANE_NAMES
from ThreePlanesWorkbench.document import calibration_sessions, kinds, make_measurements
from ThreePlanesWorkbench.document.objects import PLANE_PROPERTY_PREFIX
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.form_lifetime import when_deleted
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.long_paths import breakable, show_path_end
from ThreePlanesWorkbench.gui.nominal_choice import NominalChoice
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
from ThreePlanesWorkbench.gui.worker import TaskWorker
from ThreePlanesWorkbench.usecases import pose_import_words
from ThreePlanesWorkbench.usecases.import_preview import check_import, naming_problem

NOT_MAPPED = "(none)"
#: the plane column shows the paper's letters (narrow); the tooltip gives the name
PLANE_LETTERS = {"alpha": "\u03b1", "beta": "\u03b2", "gamma": "\u03b3"}
#: preview columns: (header, tooltip). Pose and plane share the first column ("3 \u03b2") and
#: the CMM label is its tooltip (the mapping combos show it too): the table fits 264 px.
PREVIEW_COLUMNS = (("pose", "Pose number and plane: \u03b1 alpha, \u03b2 beta, \u03b3 gamma "
                            "(the CMM label in the cell's tooltip)"),
                   ("pts", "Probe points of the plane ('-': a CMM-fitted plane, no points)"),
                   ("flat", "Least-squares flatness of the points"),
                   ("rms", "RMS distance of the points to their fitted plane"))
FILE_FILTER = "CMM files (*.csv *.txt *.dmi *.dmo *.dms *.qif *.xml);;All files (*)"


class Cancelled(Exception):
    """Raised from a read's progress callback to stop it (not an input error)."""


class ReadJob:
    """Read the points (and the motors file, "" for none) as a job of the panel's worker.

    Reports ``progress`` ((what, bytes read, total bytes or None)) as the readers
    call back, then ``read`` ((Measurements, motors or None, Diagnostics)) or
    ``failed`` (the message shown: the error with its file and line); each
    payload is ``(job, data)`` so that the panel drops a replaced job's reports.
    Setting ``cancelled`` stops the read at its next progress callback, with no
    report at all.
    """

    def __init__(self, paths, units, motors_path):
        self.inputs = (list(paths), units, motors_path)
        self.cancelled = threading.Event()

    def __call__(self, report):
        paths, units, motors_path = self.inputs

        def progress(what):
            def call(done, total):
                if self.cancelled.is_set():
                    raise Cancelled()
                report("progress", (self, (what, done, total)))
            return call
        try:
            diagnostics = Diagnostics()
            raw = read_points(paths, units=units, diagnostics=diagnostics,
                              progress=progress("points"))
            motors = (read_motors(motors_path, progress=progress("motors")) if motors_path
                      else None)
        except Cancelled:
            return
        except InputError as error:
            report("failed", (self, f"Cannot read: {error}"))
            return
        except Exception as error:  # a job that dies silently leaves the panel reading
            report("failed", (self, f"Cannot read (internal error {type(error).__name__}: "
                                    f"{error}); please report it."))
            return
        if not self.cancelled.is_set():
            report("read", (self, (raw, motors, diagnostics)))


class ImportPointsPanel:
    """The panel; ``form`` is its widget. ``measurements`` holds the mapped points once valid."""

    def __init__(self, doc):
        self.doc = doc
        self.raw = None            # Measurements as read (CMM labels)
        self.measurements = None   # mapped to alpha/beta/gamma, checked
        self.motors = None         # (poses, h) or None
        self.read_diagnostics = Diagnostics()  # what the readers found (warnings and notes)
        self.created = []
        self.read_job = None       # the ReadJob running, until its last report is shown
        self.read_progress = []    # its progress reports as shown: (what, bytes, total)
        self.worker = TaskWorker(self._on_report)
        self._build_form()
        # Closed without OK or Cancel (closeDialog): the read's reports must not reach
        # the deleted widgets.
        self._form_watch = when_deleted(self.form, self.cancel_read)
        folder = preferences.get("ImportFolder")
        self.last_folder = folder if folder and os.path.isdir(folder) else os.getcwd()
        self._status("Choose a points file or a session folder.", "")

    # -- widgets -------------------------------------------------------------
    def _build_form(self):
        """The form of ``resources/ui/import_points.ui``; the items that come from the
        preferences and the document, the preview's column sizing, the room the status
        texts keep and the connections are set here."""
        self.form = load_form("import_points")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_ImportPoints")))
        find = finder(self.form)
        self.points_edit = find(QtGui.QLineEdit, "pointsEdit")
        self.points_edit.editingFinished.connect(self.reload)
        self.file_button = find(QtGui.QPushButton, "fileButton")
        self.file_button.clicked.connect(self._choose_files)
        self.folder_button = find(QtGui.QPushButton, "folderButton")
        self.folder_button.clicked.connect(self._choose_folder)
        self.motors_edit = find(QtGui.QLineEdit, "motorsEdit")
        self.motors_edit.editingFinished.connect(self.reload)
        self.motors_button = find(QtGui.QPushButton, "motorsButton")
        self.motors_button.clicked.connect(self._choose_motors)
        self.units_combo = find(QtGui.QComboBox, "unitsCombo")
        for i, (key, text, tip) in enumerate(preferences.IMPORT_UNITS):
            self.units_combo.addItem(text, key)
            self.units_combo.setItemData(i, tip, QtCore.Qt.ToolTipRole)
        self.units_combo.setCurrentIndex(preferences.import_units_index())
        self.units_combo.currentIndexChanged.connect(lambda _i: self.reload())

        self.session_combo = find(QtGui.QComboBox, "sessionCombo")
        for session in calibration_sessions.sessions(self.doc):
            self.session_combo.addItem(session.Label, session.Name)
        self.session_combo.addItem("New session", "")
        self.session_combo.currentIndexChanged.connect(self._session_changed)
        self.nominal_choice = NominalChoice(self.doc, combo=find(QtGui.QComboBox, "nominalChoice"),
                                            button=find(QtGui.QToolButton, "nominalButton"))
        find(QtGui.QLabel, "nominalLabel").setToolTip(self.nominal_choice.combo.toolTip())
        self.replace_check = find(QtGui.QCheckBox, "replaceCheck")
        self._session_changed()

        self.map_combos = {}
        for name in PLANE_NAMES:
            combo = find(QtGui.QComboBox, f"map_{name}")
            combo.currentIndexChanged.connect(lambda _i: self.update_preview())
            self.map_combos[name] = combo

        lines = self.form.fontMetrics().lineSpacing()
        self.status_label = find(QtGui.QLabel, "status")
        self.status_label.setMinimumHeight(4 * lines)
        self.notes_label = find(QtGui.QLabel, "notes")
        self.notes_label.hide()
        self.summary_label = find(QtGui.QLabel, "summary")
        self.table = find(QtGui.QTableWidget, "preview")
        self._set_headers()
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QtGui.QHeaderView.ResizeToContents)
        # the last column takes what is left (StretchLastSection keeps a width computed
        # before the vertical scroll bar appeared, and the table then scrolls sideways)
        header.setSectionResizeMode(len(PREVIEW_COLUMNS) - 1, QtGui.QHeaderView.Stretch)

    def _session_changed(self, _index=None):
        new = not self.session_combo.currentData()
        self.nominal_choice.set_enabled(new)
        self.replace_check.setEnabled(not new)

    def _set_headers(self):
        unit, _ = preferences.length_unit()
        # the unit is in the summary line and the tooltips: the columns fit 264 px
        self.table.setHorizontalHeaderLabels([c for c, _tip in PREVIEW_COLUMNS])
        for c, (_name, tip) in enumerate(PREVIEW_COLUMNS):
            self.table.horizontalHeaderItem(c).setToolTip(
                tip + (f" ({unit})" if c >= 2 else ""))

    def units(self):
        """The units option given to the readers: None (as the files say, else mm), mm, inch."""
        return self.units_combo.currentData() or None

    def _choose_files(self):
        paths, _ = QtGui.QFileDialog.getOpenFileNames(self.form, "Probe points", self.last_folder,
                                                      FILE_FILTER)
        if paths:
            self.last_folder = os.path.dirname(paths[0])
            self.set_points(paths)

    def _choose_folder(self):
        path = QtGui.QFileDialog.getExistingDirectory(self.form, "Session folder", self.last_folder)
        if path:
            self.last_folder = path
            self.set_points([path])

    def _choose_motors(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, "Motor displacements",
                                                    self.last_folder, "CSV (*.csv);;All files (*)")
        if path:
            self.set_motors(path)

    # -- reading -------------------------------------------------------------
    # set_points, set_motors and set_units are the panel's script API: each returns once
    # the files are read (the fields' own edits read on the worker and return at once).
    def set_points(self, paths):
        """Read these points files or folders; returns when they are read."""
        self.points_edit.setText(";".join(paths))
        self.reload()
        self.wait_read()

    def set_motors(self, path):
        """Read this motor displacements file with the points; returns when read."""
        self.motors_edit.setText(path)
        self.reload()
        self.wait_read()

    def set_units(self, key):
        """Choose the units option by key: "" (as the files say), "mm" or "inch"; the
        files are read again (returns when they are)."""
        self.units_combo.setCurrentIndex(self.units_combo.findData(key))
        self.wait_read()

    def paths(self):
        return [p.strip() for p in self.points_edit.text().split(";") if p.strip()]

    def reload(self):
        """Read the files again, on the panel's worker (returns at once): the status line
        tells the bytes read; when done the label combos are filled and the preview
        refreshed. A read still running is cancelled first (its results are dropped)."""
        self.cancel_read()
        self.raw = None
        self.motors = None
        self.measurements = None
        for edit in (self.points_edit, self.motors_edit):
            show_path_end(edit)
        self._notes([])
        if not self.paths():
            self._fill_combos([])
            self.update_preview()
            return
        self._show_table([])  # the label combos keep their choice for the files read again
        self.read_progress = []
        self.read_job = ReadJob(self.paths(), self.units(), self.motors_edit.text().strip())
        self._status("Reading...", "")
        self.worker.submit("read", self.read_job)

    def reading(self):
        """A read runs, or its last report has not reached the panel yet."""
        return self.read_job is not None

    def cancel_read(self):
        """Stop the read in progress (at its next progress report); nothing of it is kept."""
        if self.read_job is not None:
            self.read_job.cancelled.set()
            self.read_job = None

    def wait_read(self, timeout=60.0):
        """For scripts and tests: process events until the read started is done (its
        results shown); False when it still runs after ``timeout`` seconds."""
        end = time.monotonic() + timeout
        while self.reading() and time.monotonic() < end:
            QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 20)
            time.sleep(0.002)
        return not self.reading()

    def _on_report(self, kind, payload):
        """The worker's reports (GUI thread). A job's own come as ``(job, data)``: those of
        a read cancelled or replaced are dropped."""
        if kind not in ("progress", "read", "failed"):
            return  # busy/idle; a ReadJob's own errors come as "failed"
        job, data = payload
        if job is not self.read_job:
            return
        if kind == "progress":
            self._on_progress(*data)
        elif kind == "read":
            self.read_job = None
            self._on_read(*data)
        elif kind == "failed":
            self.read_job = None
            self._read_failed(data)

    def _on_progress(self, what, done, total):
        """One report of the readers' ``progress(bytes read, total or None)``."""
        self.read_progress.append((what, done, total))
        megabytes = f"{done / 1e6:.1f}"
        self._status(f"Reading {what}: {megabytes} of {total / 1e6:.1f} MB "
                     f"({100 * done / total:.0f} %)..." if total else
                     f"Reading {what}: {megabytes} MB...", "")

    def _read_failed(self, message):
        self._fill_combos([])
        self._show_table([])
        self._status(message, ERROR_STYLE)

    def _on_read(self, raw, motors, diagnostics):
        self.raw, self.motors, self.read_diagnostics = raw, motors, diagnostics
        self._notes(self.read_diagnostics.of_kind(NOTE))
        labels = sorted({p.label for p in self.raw.planes}, key=str.lower)
        self._fill_combos(labels)
        self.update_preview()

    def _fill_combos(self, labels):
        default = {}
        try:
            default = {name: label for label, name in (parse_plane_map(
                preferences.get("PlaneMap")) or {}).items()}
        except InputError:
            pass  # a bad default in the preferences maps nothing
        for name, combo in self.map_combos.items():
            # a label chosen before stays chosen (e.g. the units changed and the files re-read)
            chosen = combo.currentText() if combo.currentIndex() > 0 else None
            combo.blockSignals(True)
            combo.clear()
            combo.addItem(NOT_MAPPED)
            combo.addItems(labels)
            lower = [label.lower() for label in labels]
            wanted = (chosen or default.get(name, name)).lower()
            if wanted in lower:
                combo.setCurrentIndex(1 + lower.index(wanted))
            combo.blockSignals(False)

    def plane_map(self):
        """``{cmm_label: plane}`` of the combos (labels not chosen are left out)."""
        chosen = {name: combo.currentText() for name, combo in self.map_combos.items()
                  if combo.currentIndex() > 0}
        return {label: name for name, label in chosen.items()}

    def set_mapping(self, **labels):
        """Choose the CMM label of planes by name, e.g. ``set_mapping(alpha="PLN_A")``."""
        for name, label in labels.items():
            combo = self.map_combos[name]
            index = combo.findText(label)
            if index < 0:
                raise KeyError(f"{label!r} is not a label of the files")
            combo.setCurrentIndex(index)
        self.update_preview()

    # -- preview -------------------------------------------------------------
    def update_preview(self):
        """Map, check and fit; show one row per pose and plane. True when importable."""
        self.measurements = None
        if self.raw is None:
            self._show_table([])
            if self.paths():
                return False
            self._status("Choose a points file or a session folder.", "")
            return False
        picked = [c.currentText() for c in self.map_combos.values() if c.currentIndex() > 0]
        if len(picked) != len(set(picked)):
            self._show_table([])
            self._status("Each plane needs its own CMM label.", ERROR_STYLE)
            return False
        mapping = self.plane_map()
        chosen = list(mapping.values())
        missing = [n for n in PLANE_NAMES if n not in chosen]
        if missing:
            self._show_table([])
            self._status(f"Choose the CMM label of {', '.join(missing)}.", WARN_STYLE)
            return False
        diagnostics = Diagnostics()
        try:  # the pairing with the motors the import will do, checked now
            mapped, fits = check_import(self.raw, mapping, self.motors,
                                        self.motors_edit.text().strip() or None, diagnostics)
        except InputError as error:
            self._show_table([])
            self._status(f"Cannot import: {error}", ERROR_STYLE)
            return False
        wrong = self.wrong_naming(fits)
        if wrong:
            self._show_table([])
            self._status(wrong, ERROR_STYLE)
            return False
        rows = []
        by_pose = mapped.by_pose()
        reverse = {name: label for label, name in mapping.items()}
        _, factor = preferences.length_unit()
        for pose, planes in fits.items():
            for name in PLANE_NAMES:
                fit = fits[pose][name]
                count = len(by_pose[pose][name].xyz)
                rows.append([f"{pose} {PLANE_LETTERS[name]}", str(count) if count else "-",
                             _number(fit.flatness * factor), _number(fit.rms * factor)])
        self._show_table(rows, [f"pose {pose}, plane {name}: CMM label {reverse[name]}"
                                for pose in fits for name in PLANE_NAMES])
        diagnostics[:0] = self.read_diagnostics
        self.measurements = mapped
        unit, _ = preferences.length_unit()
        self.summary_label.setText(
            f"{len(by_pose)} poses, {sum(len(p.xyz) for p in mapped.planes)} points"
            + ("" if self.motors is None else f", motor displacements of {len(self.motors[0])} poses")
            + f"; flatness and rms in {unit}")
        warnings = diagnostics.messages(WARNING)
        if warnings:
            self._status("Warning: " + "; ".join(warnings), WARN_STYLE)
        else:
            self._status("Ready to import.", OK_STYLE)
        self._notes(diagnostics.of_kind(NOTE))
        return True

    def picked_planes(self):
        """The Planes object whose faces the poses are measured on: the chosen session's,
        else the document's first (None when no faces were picked)."""
        name = self.session_combo.currentData()
        session = self.doc.getObject(name) if name else None
        planes = getattr(session, "Planes", None) if session is not None else None
        found = kinds.find(self.doc, "ThreePlanes::Planes")
        return planes or (found[0] if found else None)

    def wrong_naming(self, fits):
        """Why the label mapping looks wrong against the picked CAD faces ("" when it fits
        or no faces are picked): at home the measured normals are the faces' turned by
        one rotation (``engine.measure.plane_labels``)."""
        planes = self.picked_planes()
        if planes is None:
            return ""
        cad = {n: np.array(getattr(planes, f"{PLANE_PROPERTY_PREFIX[n]}Normal"), dtype=float)
               for n in PLANE_NAMES}
        labels = {name: label for label, name in self.plane_map().items()}
        return naming_problem(fits, cad, self.motors, labels, planes.Label)

    def _show_table(self, rows, labels=()):
        """One row per pose and plane; ``labels`` the plane cells' tooltips (CMM labels)."""
        self._set_headers()
        self.table.setRowCount(len(rows))
        for r, row in enumerate(rows):
            for c, text in enumerate(row):
                item = QtGui.QTableWidgetItem(text)
                if c >= 1:
                    item.setTextAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
                if c == 0 and labels:
                    item.setToolTip(labels[r])
                self.table.setItem(r, c, item)
        if not rows:
            self.summary_label.setText("")

    def _status(self, text, style):
        # paths in messages may break after a separator: a narrow panel wraps them
        self.status_label.setText(breakable(text))
        self.status_label.setToolTip(text)
        self.status_label.setStyleSheet(style)

    def _notes(self, notes):
        """What the readers left out on purpose (``Diagnostic`` notes: a folder's files of
        no known type, the project's tables), under the status line in the default text
        colour: information, no data lost. A note names its folder by its name (the
        Points field shows the path); the tooltip has the whole."""
        shown = "; ".join(f"{os.path.basename(d.file.rstrip(os.sep)) or d.file}: {d.message}"
                          if d.file and d.line is None else str(d) for d in notes)
        self.notes_label.setText(breakable(f"Note: {shown}" if notes else ""))
        self.notes_label.setToolTip("Note: " + "; ".join(map(str, notes)) if notes else "")
        self.notes_label.setVisible(bool(notes))

    def notes_text(self):
        """The notes line as written ("" when there is none)."""
        return self.notes_label.toolTip()

    def status_text(self):
        """The status line as written (without the line-break hints)."""
        return self.status_label.toolTip()

    # -- task dialog API -----------------------------------------------------
    def getStandardButtons(self):  # FreeCAD API
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self):
        if self.reading():
            self._status("Still reading the files: wait for them (or Cancel).", WARN_STYLE)
            return False
        if self.measurements is None and not self.update_preview():
            QtGui.QApplication.beep()
            return False
        try:
            self.created = self.import_into_document()
        except InputError as error:
            self._status(f"Not imported: {error}", ERROR_STYLE)
            return False
        FreeCADGui.Control.closeDialog()
        return True

    def import_into_document(self):
        """Create the session if asked and add the poses: ONE transaction, aborted on error."""
        name = self.session_combo.currentData()
        nominal = None if name else self.nominal_choice.session_arguments()
        session = self.doc.getObject(name) if name else None
        mapping = ",".join(f"{plane}={label}" for label, plane in self.plane_map().items())
        diagnostics = Diagnostics()
        session, created = make_measurements.add_to_session(
            self.doc, session, nominal, self.measurements,
            self.motors if self.motors is not None else {},
            replace=self.replace_check.isChecked() if name else True,
            motors_source=self.motors_edit.text().strip() or None, diagnostics=diagnostics,
            plane_map=mapping, title=pose_import_words.import_title(
                session.Label if name else None, len(self.measurements.poses())))
        for warning in diagnostics.messages():  # the panel closes: the report view keeps them
            FreeCAD.Console.PrintWarning(f"ThreePlanes import: {warning}\n")
        # A session has tens of poses and draws all their frames itself: the poses' own
        # overlays (points and frame) start hidden; Space in the tree shows one.
        for measurement in created:
            measurement.Visibility = False
        self.session = session
        return created

    def reject(self):
        self.cancel_read()
        self.worker.finish(10000)  # a cancelled read stops at its next 1 MiB
        FreeCADGui.Control.closeDialog()
        return True


def _number(value):
    return "" if value != value else f"{value:.3f}"  # NaN: a CMM-fitted feature, no points
