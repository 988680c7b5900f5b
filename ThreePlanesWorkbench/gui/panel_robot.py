"""Task panel: drive the robot, and run the measurement session pose by pose.

The panel is the sum of its jobs, one module each:

- :mod:`.robot_form`: the widgets, laid out for the default 264 px Combo View;
- :mod:`.robot_controller`: connect, state, jog, home, STOP, faults;
- :mod:`.robot_plan`: Plan poses (the engine's planner);
- :mod:`.robot_session`: the session's journal and run, pause, resume, CMM files;
- ``usecases.connection`` and ``usecases.drive``: connecting, stopping and the
  session's loop (shared with the command line);
- :mod:`.robot_cmm`: the CMM box (files, or a live CMM over I++ DME) and its state;
- :mod:`.robot_recorded`: the recorded poses into the document;
- ``usecases.session_files``: where the journal and the plan go.

This module holds the state they share, the buttons' enabled states, the
reports of the one background worker (:class:`~.worker.TaskWorker`) and the
task dialog API. The motor displacements and the controller's state shown are
those read back after each pose and after any stop or fault.
"""

import FreeCAD
import FreeCADGui
import numpy as np
from PySide import QtGui

from ThreePlanesWorkbench.document import calibration_sessions
from ThreePlanesWorkbench.gui import preferences, robot_form
from ThreePlanesWorkbench.gui.robot_controller import ControllerJobs
from ThreePlanesWorkbench.gui.robot_plan import PlanJobs
from ThreePlanesWorkbench.gui.robot_recorded import RecordedPoses
from ThreePlanesWorkbench.gui.robot_session import SessionJobs
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
from ThreePlanesWorkbench.gui.worker import TaskWorker
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.usecases import session_files

__all__ = ["DriveRobotPanel"]

#: The journal used with each open document in this FreeCAD run (by document Uid): the
#: next panel on the same document starts from it, so that it can be resumed.
_journal_of_document = {}


class DriveRobotPanel(ControllerJobs, PlanJobs, SessionJobs, RecordedPoses):
    """The panel; ``form`` is its widget. ``controller``/``session`` are the motion objects."""

    def __init__(self, doc):
        self.doc = doc
        self.controller = None
        self.session = None          # usecases.drive.DriveSession
        self.journal = None
        self.twin = None
        self.port = None
        self.position = None
        self.state = "disconnected"
        self.waiting_pose = None     # pose number whose probe points the panel waits for
        self.stop_pressed = False    # STOP pressed since the last motion was started
        self.imported = []
        self.closed = False
        found = calibration_sessions.sessions(doc)
        self.doc_session = found[0] if found else None
        self.worker = TaskWorker(self._on_report, on_error=self.on_worker_error)
        robot_form.build_form(self)
        self.refresh_ports()
        self._update_buttons()

    def nominal(self):
        """Parameters for the inverse kinematics: the document session's nominal (its Robot's
        current one for a session made from a Robot), else the one chosen in the panel (a
        Robot bound to the CAD model, the default robot or a JSON file)."""
        return self.nominal_choice.nominal()

    def limits(self):
        return MotionLimits.for_params(self.nominal(), max_feed=max(preferences.get("Feed"), 1.0))

    def default_journal(self):
        """The journal proposed for the document (:func:`session_files.default_journal_path`)."""
        return session_files.default_journal_path(
            _journal_of_document.get(self.doc.Uid), self.doc.FileName, self.doc.Name,
            FreeCAD.getUserAppDataDir())

    def remember_journal(self, path):
        """The next panel on this document in this FreeCAD run starts from ``path``."""
        _journal_of_document[self.doc.Uid] = path

    def _status(self, text, style=""):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(style)

    def _update_buttons(self):
        connected = self.controller is not None
        busy = self.worker.busy
        self.connect_button.setEnabled(not connected and not busy)
        self.origin_edit.setEnabled(not connected and not busy)  # read at Connect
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
        self.cmm.set_enabled(not busy and (self.session is None or paused))
        self.points_button.setEnabled(self.waiting_pose is not None and not busy)
        self.import_button.setEnabled(not busy and self.journal is not None
                                      and bool(self.journal.recorded()))
        self.stop_button.setEnabled(True)  # always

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

    # -- reports from the worker (GUI thread) --------------------------------------------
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
        elif kind == "cmm":
            self.cmm.show_state(payload)
        elif kind == "error":
            self._status(payload, ERROR_STYLE)
        elif kind == "connected":
            self._status(payload, OK_STYLE)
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
        elif kind == "position_doubt":
            self.confirm_position(payload)
        elif kind == "warning":
            self._status(f"Warning: {payload}", WARN_STYLE)
        elif kind == "planned":
            path, message, bounded, settings = payload
            for key, value in settings.items():
                preferences.put(key, value)
            self.poses_edit.setText(path)
            self.progress.setValue(1000)
            self._status(message, OK_STYLE if bounded else WARN_STYLE)
        self._update_buttons()

    def is_busy(self):
        return self.worker.pending()

    # -- task dialog API ----------------------------------------------------------------
    def getStandardButtons(self):  # FreeCAD API
        return int(QtGui.QDialogButtonBox.Close)

    def reject(self):
        if self.session is not None:
            self.session.pause()
        if self.controller is not None:
            controller = self.controller
            self.worker.submit("close", lambda report: controller.close())
        self.worker.submit("close the CMM", lambda report: self.cmm.close())  # EndSession
        self.worker.finish()
        self.closed = True
        if self.journal is not None:
            self.journal.unlock()
        FreeCADGui.Control.closeDialog()
        return True
