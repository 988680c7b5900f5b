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
from ThreePlanesWorkbench.motion.driver import TrafficLog
from ThreePlanesWorkbench.motion.ipp import DEFAULT_PORT, CmmError
from ThreePlanesWorkbench.motion.probe_path import DEFAULT_CLEARANCE_MM
from ThreePlanesWorkbench.usecases.cmm_source import open_ipp_source

SOURCES = (("files", "Files / twin"), ("ipp", "I++ DME (live)"))


class CmmBox:
    """The box (``box``), its fields, and the live source once prepared (``source``)."""

    def __init__(self, panel):
        self.panel = panel
        self.source = None
        #: The error that stopped the last prepare (the session was paused by it).
        self.last_error = None
        self._clear_confirmed = False
        self.box = QtGui.QGroupBox("CMM")
        grid = QtGui.QGridLayout(self.box)
        self.source_combo = QtGui.QComboBox()
        for key, text in SOURCES:
            self.source_combo.addItem(text, key)
        self.source_combo.setToolTip("Where the probe points come from: files the CMM writes "
                                     "(or the digital twin with the simulator), or a live CMM "
                                     "driven over I++ DME")
        self.host_edit = QtGui.QLineEdit("localhost")
        self.host_edit.setToolTip("The I++ DME server: host name or address")
        self.port_spin = QtGui.QSpinBox()
        self.port_spin.setRange(1, 65535)
        self.port_spin.setValue(DEFAULT_PORT)
        self.port_spin.setToolTip("The I++ DME server's TCP port (1294 by default)")
        self.tool_edit = QtGui.QLineEdit()
        self.tool_edit.setPlaceholderText("active tool")
        self.tool_edit.setToolTip("ChangeTool to this tool first; empty: the active tool")
        self.clearance_spin = QtGui.QDoubleSpinBox()
        self.clearance_spin.setRange(1.0, 200.0)
        self.clearance_spin.setDecimals(1)
        self.clearance_spin.setValue(DEFAULT_CLEARANCE_MM)
        self.clearance_spin.setSuffix(" mm")
        self.clearance_spin.setToolTip(
            "The probe's clearance above the planes while it moves between points, planes "
            "and poses (both ends of every move this far above one same plane); it must "
            "cover the robot's pose errors. Check the rest of your end-effector.")
        self.touch_edit = QtGui.QLineEdit()
        self.touch_edit.setPlaceholderText("home points (i,j,k)")
        self.touch_edit.setToolTip("A home measurement with probe vectors (CSV, DMIS, QIF): "
                                   "where to touch each plane")
        self.touch_button = QtGui.QToolButton()
        self.touch_button.setText("...")
        self.touch_button.setToolTip("Choose the home measurement")
        self.touch_button.clicked.connect(self._choose_touch_points)
        self.home_check = QtGui.QCheckBox("Home the CMM if needed")
        self.home_check.setToolTip("Home() a CMM that is not homed (every axis drives to its "
                                   "reference: the way must be clear); unchecked, an unhomed "
                                   "CMM is refused")
        self.state_label = QtGui.QLabel("not connected")
        self.state_label.setObjectName("cmm_state")
        self.state_label.setWordWrap(True)
        self.state_label.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.state_label.setToolTip("The CMM's state: homed, tool and radius, or the error "
                                    "it holds")
        grid.addWidget(self.source_combo, 0, 0, 1, 3)
        self.live_rows = []

        def row(r, text, widget, extra=None):
            label = QtGui.QLabel(text)
            grid.addWidget(label, r, 0)
            grid.addWidget(widget, r, 1, 1, 1 if extra else 2)
            if extra:
                grid.addWidget(extra, r, 2)
            self.live_rows.extend(w for w in (label, widget, extra) if w)
        row(1, "Host", self.host_edit)
        row(2, "Port", self.port_spin)
        row(3, "Tool", self.tool_edit)
        row(4, "Clear.", self.clearance_spin)
        row(5, "Touch", self.touch_edit, self.touch_button)
        grid.addWidget(self.home_check, 6, 0, 1, 3)
        row(7, "State", self.state_label)
        self.live_rows.append(self.home_check)
        grid.setColumnStretch(1, 1)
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
