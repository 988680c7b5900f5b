"""Task panel: import CMM probe points (CSV, DMIS, QIF; one file, several, or a folder).

The panel reads the files with the formats layer, lists the CMM's feature
labels, lets the user map them to alpha, beta and gamma, and previews per
pose and plane the number of points and the flatness (fitted by the engine).
Errors are shown in the panel, never as a traceback. OK adds the poses to the
document in one undoable transaction (through the document layer), with the
motor displacements file when one is given.
"""

import os
import warnings

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.formats.points import PLANE_NAMES, parse_plane_map
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.commands import icon
from ThreePlanesWorkbench.gui.panel_planes import ERROR_STYLE, OK_STYLE, WARN_STYLE

NOT_MAPPED = "(none)"
PREVIEW_COLUMNS = ("pose", "plane", "CMM label", "points", "flatness", "rms")
FILE_FILTER = "CMM files (*.csv *.txt *.dmi *.dmo *.dms *.qif *.xml);;All files (*)"


class ImportPointsPanel:
    """The panel; ``form`` is its widget. ``measurements`` holds the mapped points once valid."""

    def __init__(self, doc):
        self.doc = doc
        self.raw = None            # Measurements as read (CMM labels)
        self.measurements = None   # mapped to alpha/beta/gamma, checked
        self.motors = None         # (poses, h) or None
        self.created = []
        self._build_form()
        folder = preferences.get("ImportFolder")
        self.last_folder = folder if folder and os.path.isdir(folder) else os.getcwd()
        self._status("Choose a points file or a session folder.", "")

    # -- widgets -------------------------------------------------------------
    def _build_form(self):
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Import probe points")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_ImportPoints")))
        layout = QtGui.QVBoxLayout(self.form)
        files = QtGui.QGroupBox("Files")
        grid = QtGui.QGridLayout(files)
        self.points_edit = QtGui.QLineEdit()
        self.points_edit.setPlaceholderText("points CSV, DMIS or QIF files (;-separated) or a folder")
        self.points_edit.editingFinished.connect(self.reload)
        file_button = QtGui.QPushButton("File...")
        file_button.clicked.connect(self._choose_files)
        folder_button = QtGui.QPushButton("Folder...")
        folder_button.clicked.connect(self._choose_folder)
        self.motors_edit = QtGui.QLineEdit()
        self.motors_edit.setPlaceholderText("motor displacements CSV (pose,h1..h6), optional")
        self.motors_edit.editingFinished.connect(self.reload)
        motors_button = QtGui.QPushButton("File...")
        motors_button.clicked.connect(self._choose_motors)
        grid.addWidget(QtGui.QLabel("Points"), 0, 0)
        grid.addWidget(self.points_edit, 0, 1)
        buttons = QtGui.QHBoxLayout()
        buttons.addWidget(file_button)
        buttons.addWidget(folder_button)
        grid.addLayout(buttons, 0, 2)
        grid.addWidget(QtGui.QLabel("Motors"), 1, 0)
        grid.addWidget(self.motors_edit, 1, 1)
        grid.addWidget(motors_button, 1, 2)
        layout.addWidget(files)

        target = QtGui.QGroupBox("Into")
        target_form = QtGui.QFormLayout(target)
        self.session_combo = QtGui.QComboBox()
        from ThreePlanesWorkbench.gui import session_data
        for session in session_data.sessions(self.doc):
            self.session_combo.addItem(session.Label, session.Name)
        self.session_combo.addItem("New session", "")
        self.session_combo.currentIndexChanged.connect(self._session_changed)
        self.nominal_edit = QtGui.QLineEdit()
        self.nominal_edit.setPlaceholderText("empty: the embedded default robot")
        self.nominal_edit.setToolTip("Nominal robot parameters of the new session (SPEC JSON)")
        self.replace_check = QtGui.QCheckBox("Replace the session's measurements")
        self.replace_check.setChecked(True)
        target_form.addRow("Session", self.session_combo)
        target_form.addRow("Nominal JSON", self.nominal_edit)
        target_form.addRow(self.replace_check)
        layout.addWidget(target)
        self._session_changed()

        mapping = QtGui.QGroupBox("CMM labels of the three planes")
        form = QtGui.QFormLayout(mapping)
        self.map_combos = {}
        for name in PLANE_NAMES:
            combo = QtGui.QComboBox()
            combo.setObjectName(f"map_{name}")
            combo.setToolTip(f"The CMM feature whose points lie on plane {name}")
            combo.currentIndexChanged.connect(lambda _i: self.update_preview())
            form.addRow(name, combo)
            self.map_combos[name] = combo
        layout.addWidget(mapping)

        preview = QtGui.QGroupBox("Preview")
        preview_layout = QtGui.QVBoxLayout(preview)
        self.summary_label = QtGui.QLabel()
        self.table = QtGui.QTableWidget(0, len(PREVIEW_COLUMNS))
        self.table.setHorizontalHeaderLabels(self._headers())
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QtGui.QAbstractItemView.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(QtGui.QHeaderView.ResizeToContents)
        self.table.setMinimumHeight(220)
        preview_layout.addWidget(self.summary_label)
        preview_layout.addWidget(self.table)
        layout.addWidget(preview)
        self.status_label = QtGui.QLabel()
        self.status_label.setObjectName("status")
        self.status_label.setWordWrap(True)
        self.status_label.setMinimumHeight(4 * self.form.fontMetrics().lineSpacing())
        self.status_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        layout.addWidget(self.status_label)

    def _session_changed(self, _index=None):
        new = not self.session_combo.currentData()
        self.nominal_edit.setEnabled(new)
        self.replace_check.setEnabled(not new)

    def _headers(self):
        unit, _ = preferences.length_unit()
        return [c if c not in ("flatness", "rms") else f"{c} ({unit})" for c in PREVIEW_COLUMNS]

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
    def set_points(self, paths):
        self.points_edit.setText(";".join(paths))
        self.reload()

    def set_motors(self, path):
        self.motors_edit.setText(path)
        self.reload()

    def paths(self):
        return [p.strip() for p in self.points_edit.text().split(";") if p.strip()]

    def reload(self):
        """Read the files again; fill the label combos; refresh the preview."""
        from ThreePlanesWorkbench.formats.load import read_points
        from ThreePlanesWorkbench.formats.tables import read_motors
        self.raw = None
        self.motors = None
        self.measurements = None
        if not self.paths():
            self._fill_combos([])
            self.update_preview()
            return
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                self.raw = read_points(self.paths())
                if self.motors_edit.text().strip():
                    self.motors = read_motors(self.motors_edit.text().strip())
            self.read_warnings = [str(w.message) for w in caught]
        except InputError as error:
            self.raw = None
            self._fill_combos([])
            self._show_table([])
            self._status(f"Cannot read: {error}", ERROR_STYLE)
            return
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
            combo.blockSignals(True)
            combo.clear()
            combo.addItem(NOT_MAPPED)
            combo.addItems(labels)
            lower = [label.lower() for label in labels]
            wanted = default.get(name, name).lower()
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
        from ThreePlanesWorkbench.engine import frames
        from ThreePlanesWorkbench.engine.identification import pair_poses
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
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                mapped = self.raw.mapped(mapping).require_planes()
                fits = frames.measured_planes(mapped)
                frames.frames_from_fits(fits, mapped)
                if self.motors is not None:  # the pairing the import will do, checked now
                    pair_poses(mapped, self.motors, self.motors_edit.text().strip() or None)
            except InputError as error:
                self._show_table([])
                self._status(f"Cannot import: {error}", ERROR_STYLE)
                return False
        rows = []
        by_pose = mapped.by_pose()
        reverse = {name: label for label, name in mapping.items()}
        _, factor = preferences.length_unit()
        for pose, planes in fits.items():
            for name in PLANE_NAMES:
                fit = fits[pose][name]
                count = len(by_pose[pose][name].xyz)
                rows.append([str(pose), name, reverse[name], str(count) if count else "feature",
                             _number(fit.flatness * factor), _number(fit.rms * factor)])
        self._show_table(rows)
        notes = getattr(self, "read_warnings", []) + [str(w.message) for w in caught]
        self.measurements = mapped
        self.summary_label.setText(
            f"{len(by_pose)} poses, {sum(len(p.xyz) for p in mapped.planes)} points"
            + ("" if self.motors is None else f", motor displacements of {len(self.motors[0])} poses"))
        if notes:
            self._status("Warning: " + "; ".join(notes), WARN_STYLE)
        else:
            self._status("Ready to import.", OK_STYLE)
        return True

    def _show_table(self, rows):
        self.table.setHorizontalHeaderLabels(self._headers())
        self.table.setRowCount(len(rows))
        for r, row in enumerate(rows):
            for c, text in enumerate(row):
                item = QtGui.QTableWidgetItem(text)
                if c >= 3:
                    item.setTextAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
                self.table.setItem(r, c, item)
        if not rows:
            self.summary_label.setText("")

    def _status(self, text, style):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(style)

    # -- task dialog API -----------------------------------------------------
    def getStandardButtons(self):  # noqa: N802 - FreeCAD API
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self):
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
        from ThreePlanesWorkbench.document import make
        from ThreePlanesWorkbench.engine.nominal import default_nominal
        from ThreePlanesWorkbench.engine.params import RobotParameters
        name = self.session_combo.currentData()
        nominal_path = self.nominal_edit.text().strip()
        nominal = None
        if not name:
            nominal = RobotParameters.read(nominal_path) if nominal_path else default_nominal()
        mapping = ",".join(f"{plane}={label}" for label, plane in self.plane_map().items())
        motors = self.motors if self.motors is not None else {}
        planes = make.find(self.doc, "ThreePlanes::Planes")
        self.doc.openTransaction("Import probe points")
        try:
            if name:
                session = self.doc.getObject(name)
                replace = self.replace_check.isChecked()
            else:
                session = make.make_session(
                    self.doc, nominal, planes=planes[0] if planes else None,
                    nominal_source=nominal_path or "embedded default robot",
                    plane_map=mapping)
                replace = True
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                created = make.import_measurements(
                    session, self.measurements, motors, replace=replace,
                    motors_source=self.motors_edit.text().strip() or None)
        except BaseException:
            self.doc.abortTransaction()
            raise
        self.doc.commitTransaction()
        for warning in caught:  # the panel closes: the report view keeps them
            FreeCAD.Console.PrintWarning(f"ThreePlanes import: {warning.message}\n")
        # A session has tens of poses and draws all their frames itself: the poses' own
        # overlays (points and frame) start hidden; Space in the tree shows one.
        for measurement in created:
            measurement.Visibility = False
        self.session = session
        return created

    def reject(self):
        FreeCADGui.Control.closeDialog()
        return True


def _number(value):
    return "" if value != value else f"{value:.3f}"  # NaN: a CMM-fitted feature, no points
