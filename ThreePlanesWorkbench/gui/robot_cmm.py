"""The Drive the robot panel's CMM box: where each pose's probe points come from.

"Files" (the default): the digital twin measures when the robot is the
simulator, else the panel asks for the CMM's points file of each pose.
"I++ DME": a live CMM (``usecases.cmm_source.open_ipp_source``, as the command
line's ``--cmm ipp://``) at host and port, with the tool (empty: the active one), the clearance of
the probe's path around the corner, the home measurement saying where to
touch, and whether an unhomed CMM may be homed. The CMM is prepared on the
panel's worker thread when the session starts (homed, tool, radius: shown
in the box's state line); a machine that is not homed, and homing not
allowed, is refused there, before anything moves. On Resume, a CMM that
holds an error is cleared (``ClearAllErrors``) only once the operator has
said so in a question.
"""

import os

from PySide import QtGui

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.motion.serial_link import TrafficLog
from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.ipp import DEFAULT_PORT
from ThreePlanesWorkbench.motion.probe_path import DEFAULT_CLEARANCE_MM
from ThreePlanesWorkbench.usecases.cmm_source import open_ipp_source

SOURCES = (("files", "Files / twin"), ("ipp", "I++ DME (live)"))
#: The labels of the I++ DME rows (``<name>Label`` in ``robot_cmm.ui``).
LIVE_ROWS = ("host", "port", "tool", "clearance", "touch", "state")


class CmmBox:
    """The box (``box``, ``resources/ui/robot_cmm.ui``), its fields, and the live source
    once prepared (``source``)."""

    def __init__(self, panel):
        self.panel = panel
        self.source = None
        #: The error that stopped the last prepare (the session was paused by it).
        self.last_error = None
        self._clear_confirmed = False
        self.box = load_form("robot_cmm")
        find = finder(self.box)
        self.source_combo = find(QtGui.QComboBox, "sourceCombo")
        for key, text in SOURCES:
            self.source_combo.addItem(text, key)
        self.host_edit = find(QtGui.QLineEdit, "hostEdit")
        self.port_spin = find(QtGui.QSpinBox, "portSpin")
        self.port_spin.setValue(DEFAULT_PORT)
        self.tool_edit = find(QtGui.QLineEdit, "toolEdit")
        self.clearance_spin = find(QtGui.QDoubleSpinBox, "clearanceSpin")
        self.clearance_spin.setValue(DEFAULT_CLEARANCE_MM)
        self.touch_edit = find(QtGui.QLineEdit, "touchEdit")
        self.touch_button = find(QtGui.QToolButton, "touchButton")
        self.touch_button.clicked.connect(self._choose_touch_points)
        self.home_check = find(QtGui.QCheckBox, "homeCheck")
        self.state_label = find(QtGui.QLabel, "cmm_state")
        #: What shows for a live CMM only: the I++ DME rows, their labels, the home check.
        self.live_rows = [find(QtGui.QLabel, f"{name}Label") for name in LIVE_ROWS]
        self.live_rows += [self.host_edit, self.port_spin, self.tool_edit, self.clearance_spin,
                           self.touch_edit, self.touch_button, self.home_check,
                           self.state_label]
        self.source_combo.currentIndexChanged.connect(lambda _i: self._show_rows())
        self._show_rows()

    def _show_rows(self):
        for widget in self.live_rows:
            widget.setVisible(self.live())

    def _choose_touch_points(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(
            self.box, "Home measurement (where to touch)", "",
            "CMM files (*.csv *.dmi *.dmo *.qif);;All (*)")
        if path:
            self.touch_edit.setText(path)

    def live(self):
        return self.source_combo.currentData() == "ipp"

    def set_enabled(self, enabled):
        """The fields change only between sessions (the running one keeps its CMM)."""
        for widget in (self.source_combo, self.host_edit, self.port_spin, self.tool_edit,
                       self.clearance_spin, self.touch_edit, self.touch_button,
                       self.home_check):
            widget.setEnabled(enabled)

    def settings(self):
        """The fields (read in the GUI thread); InputError when one is missing."""
        host = self.host_edit.text().strip()
        touch = self.touch_edit.text().strip()
        if not host:
            raise InputError("no CMM host: type the I++ DME server's name or address")
        if not touch:
            raise InputError("no touch points: choose the home measurement saying where to "
                             "touch each plane")
        return {"host": host, "port": self.port_spin.value(),
                "tool": self.tool_edit.text().strip() or None,
                "clearance": self.clearance_spin.value(), "touch": os.path.abspath(touch),
                "home": self.home_check.isChecked()}

    def prepare(self, settings, plan_targets, log_path, report):
        """Connect and prepare the live CMM (worker thread); the source, or CmmError."""
        if self.source is not None:
            return self.source
        made = []

        def connecting(client):
            made.append(client)
            report("cmm", f"connecting to {client.name}")
        log = TrafficLog(log_path, label="cmm ")
        try:
            self.source = open_ipp_source(
                settings["host"], settings["port"], settings["touch"], plan_targets,
                clearance=settings["clearance"], home=settings["home"], tool=settings["tool"],
                log=log, confirm_clear=self._take_confirmation, on_client=connecting,
                diagnostics=Diagnostics(report=lambda d: report("warning", str(d))))
        except CmmError as error:
            self.last_error = error
            client, = made
            report("cmm", client.state_text() if client.held_error else
                                 f"refused: {error.message}")
            log.close()
            raise
        except InputError:  # the touch points or the clearance (IppSource closed its client)
            log.close()
            raise
        self.last_error = None
        report("cmm", self.state())
        return self.source

    def state(self):
        return "not connected" if self.source is None else self.source.client.state_text()

    def _take_confirmation(self, _text):
        """``confirm_clear`` of the client (worker thread): the operator's answer, once."""
        confirmed, self._clear_confirmed = self._clear_confirmed, False
        return confirmed

    def offer_clear(self, last_fault):
        """Before Resume (GUI thread): when the CMM holds an error, ask whether to clear it.
        False when the operator cancels the resume."""
        client = self.source.client if self.source is not None else None
        held = client is not None and client.held_error is not None
        if not held and "holds an error" not in str(last_fault or ""):
            return True
        what = str(client.held_error) if held else str(last_fault)
        choice = self.panel.ask(
            "The CMM holds an error",
            f"The CMM reported: {what}.\n\nIt refuses every command until its errors are "
            f"cleared. Check the machine and the part (the probe, the stylus, the pose), "
            f"then clear the error (ClearAllErrors) and measure the pose again from its "
            f"first point.",
            [("clear", "Clear and resume")])
        if choice != "clear":
            return False
        self._clear_confirmed = True
        return True

    def close(self):
        """EndSession and disconnect (worker thread)."""
        if self.source is not None:
            self.source.close()
            self.source = None

    def show_state(self, text):
        self.state_label.setText(text)


__all__ = ["CmmBox", "SOURCES"]
