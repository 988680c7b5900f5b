"""Verify a calibration (the paper's IV.B): which Result, the desired poses, the two runs.

The robot is driven to the desired poses twice in Drive the robot (its Model
choice: the nominal, then the Result), the CMM measuring each run with a home
measurement (pose 0). This panel takes the desired poses file and the probe
points of both runs, and the use case (``document.make_verification``)
computes Table II before/after and keeps it as a Verification object.
"""

import FreeCADGui
from PySide import QtGui

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document.calibration_sessions import threeplanes_objects
from ThreePlanesWorkbench.document.make_verification import make_verification
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.long_paths import show_path_end
from ThreePlanesWorkbench.gui.stale_result import confirm_stale, plain_label
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE

POINTS_FILTER = "CMM probe points (*.csv *.dmi *.dmis *.txt *.qif *.xml);;All files (*)"


class _PathsRow:
    """A line edit of paths (separated by ';') with a "..." button choosing files."""

    def __init__(self, edit, button, title, many=True, file_filter=POINTS_FILTER):
        self.title, self.many, self.filter = title, many, file_filter
        self.edit, self.button = edit, button
        self.button.clicked.connect(self.choose)

    def choose(self):
        if self.many:
            paths, _ = QtGui.QFileDialog.getOpenFileNames(self.edit, self.title, "", self.filter)
        else:
            path, _ = QtGui.QFileDialog.getOpenFileName(self.edit, self.title, "", self.filter)
            paths = [path] if path else []
        if paths:
            self.set_paths(paths)

    def set_paths(self, paths):
        self.edit.setText("; ".join(paths))
        show_path_end(self.edit)

    def paths(self):
        return [p.strip() for p in self.edit.text().split(";") if p.strip()]


#: The rows of paths: the key (``<key>Label``, ``<key>Edit``, ``<key>Button`` in
#: ``verify.ui``), the file dialog's title, whether it takes several files, its filter.
ROWS = (("desired", "the desired poses", False, "Poses (*.csv);;All files (*)"),
        ("before", "the points of the run with the nominal", True, POINTS_FILTER),
        ("after", "the points of the run with the Result", True, POINTS_FILTER))


class VerifyPanel:
    """Task panel of ThreePlanes_Verify; ``outcome`` is the Verification once made.
    Its form is ``resources/ui/verify.ui``."""

    def __init__(self, doc, result=None):
        self.doc = doc
        self.outcome = None
        self.form = load_form("verify")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_Verify")))
        find = finder(self.form)
        self.result_combo = find(QtGui.QComboBox, "resultCombo")
        for obj in threeplanes_objects(doc, "Result"):
            self.result_combo.addItem(obj.Label, obj.Name)
        if result is not None:
            self.result_combo.setCurrentIndex(self.result_combo.findData(result.Name))
        self.rows = {}
        for key, title, many, file_filter in ROWS:
            self.rows[key] = _PathsRow(find(QtGui.QLineEdit, f"{key}Edit"),
                                       find(QtGui.QToolButton, f"{key}Button"), title,
                                       many=many, file_filter=file_filter)
            find(QtGui.QLabel, f"{key}Label").setToolTip(self.rows[key].edit.toolTip())
        self.status_label = find(QtGui.QLabel, "status")
        self.result_combo.currentIndexChanged.connect(self._result_chosen)
        self._result_chosen()

    def _result_chosen(self, *_):
        """A stale Result says so when chosen, before the runs are given."""
        name = self.result_combo.currentData()
        result = self.doc.getObject(name) if name else None
        if result is not None and getattr(result, "StaleBecause", ""):
            self.status_label.setText(f"{plain_label(result)} is stale: {result.StaleBecause}. "
                                      f"OK will ask before verifying it.")
            self.status_label.setStyleSheet(WARN_STYLE)
        else:
            self.status_label.setText("")

    def set_paths(self, desired, before, after):
        """Fill the three rows (a script's or a test's way of choosing files)."""
        self.rows["desired"].set_paths([desired])
        self.rows["before"].set_paths(list(before))
        self.rows["after"].set_paths(list(after))

    def status_text(self):
        return self.status_label.text()

    def _show(self, text, error=False):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(ERROR_STYLE if error else OK_STYLE)

    def accept(self):
        """Verify and keep the Verification; on bad input the panel stays open saying why."""
        name = self.result_combo.currentData()
        result = self.doc.getObject(name) if name else None
        desired = self.rows["desired"].paths()
        try:
            if result is None:
                raise InputError("no Result to verify: calibrate first")
            if not desired:
                raise InputError("no desired poses: choose the poses file both runs were "
                                 "driven to")
            if not confirm_stale(result, "Verify"):
                self._show(f"Not verified: {plain_label(result)} is stale "
                           f"({result.StaleBecause}); calibrate again, or OK and "
                           f"Verify anyway", error=True)
                return False
            self.outcome = make_verification(result, desired[0], self.rows["before"].paths(),
                                             self.rows["after"].paths())
        except (InputError, OSError) as exc:
            self._show(f"Not verified: {exc}", error=True)
            return False
        FreeCADGui.Control.closeDialog()
        return True

    def reject(self):
        FreeCADGui.Control.closeDialog()
        return True

    def getStandardButtons(self):  # FreeCAD API
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

