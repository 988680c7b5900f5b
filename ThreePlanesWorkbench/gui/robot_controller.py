"""The Drive the robot panel's link to the controller: connect, state, jog, home, STOP.

Connecting is ``usecases.connection``'s (``connect_controller``), stopping
``usecases.drive``'s (``stop_now``, ``DriveSession.stop``), as for the command
line. Every exchange runs as a job of the panel's :class:`~.worker.TaskWorker`
(one thread, so the serial link has one reader), except STOP, which bypasses the
queue: for grbl it writes the real-time feed hold ``!`` at once (the job's wait
then sees the hold and finishes the stop; a hold that came between moves is
finished by the next command); other dialects get their stop command. After a
fault or a stop the controller is asked where the robot really is. Every move
is checked against the strokes (``MotionLimits``) before it is sent.
"""

import time

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, WARN_STYLE
from ThreePlanesWorkbench.motion import dialects
from ThreePlanesWorkbench.motion.faults import ConnectionLost, MotionFault
from ThreePlanesWorkbench.motion.serial_link import list_ports
from ThreePlanesWorkbench.motion.grbl import GrblController
from ThreePlanesWorkbench.motion.session import PositionLost
from ThreePlanesWorkbench.usecases.connection import (ControllerOptions, connect_controller,
                                                      parse_origin)
from ThreePlanesWorkbench.usecases.drive import home_cycle, move_to, stop_now

SIMULATOR_URL = "tpsim://threeplanes-gui?time_factor=0.05"
SIMULATOR_LABEL = "Simulator (digital twin)"
#: How the journal and the traffic log name a stop of the panel's button.
STOP_REASON = "STOP button"
#: The refusals of a grbl controller in the panel's words (its field and buttons), not
#: the command line's options (``GrblController.remedies``).
GUI_REMEDIES = {
    "origin": "in the Origin field (X,Y,Z,A,B,C mm, or here with the robot at its home "
              "pose): Disconnect, fill it in, Connect",
    "correct origin": "correct the Origin field (Disconnect, correct, Connect)",
    "home": "press Home",
    "clear alarm": "press Home",
}
#: Seconds between two updates of the h readouts during a move (the controller is
#: polled faster; a readout per poll would flood the GUI thread with repaints).
POSITION_REFRESH_S = 0.1


class ControllerJobs:
    """Part of :class:`~.panel_robot.DriveRobotPanel`: its controller, jogs and STOP."""

    def refresh_ports(self):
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

    def origin_choice(self):
        """The Origin field: None (empty), ``"here"`` or the (6,) machine positions (mm)
        of h = 0; InputError naming the field when it is neither."""
        return parse_origin(self.origin_edit.text().strip() or None, "Origin")

    def _open(self, port, dialect, origin=None, diagnostics=None):
        """The connected controller (``usecases.connection.connect_controller``); ``origin``
        (:meth:`origin_choice`) made its machine position of h = 0 (grbl). What its
        settings make odd goes to ``diagnostics``."""
        if origin is not None and dialects.choose_dialect(port, dialect) != "grbl":
            raise InputError("the Origin field is for grbl controllers (a PI controller "
                             "references its axes itself): leave it empty")
        axes = preferences.get("AxisLetters").strip() or None
        options = ControllerOptions(port, dialect=dialect, baudrate=preferences.get("BaudRate"),
                                    axis_names=list(axes) if axes and dialect == "grbl" else None,
                                    origin=origin, remedies=GUI_REMEDIES)
        # A controller in alarm is connected too: one that requires homing starts so,
        # and Home is what clears it (moves and sessions refuse it meanwhile). Its setup
        # is checked when a session starts, for the strokes of the robot chosen then.
        controller = connect_controller(options, allow_alarm=True, check_setup=False,
                                        diagnostics=Diagnostics() if diagnostics is None
                                        else diagnostics)
        controller.on_position = self._live_position()
        return controller

    def _live_position(self):
        """The controller's ``on_position``: the h readouts follow a move, at most every
        :data:`POSITION_REFRESH_S` (called on the worker thread; the signal is queued)."""
        last = [0.0]

        def show(h):
            now = time.monotonic()
            if now - last[0] >= POSITION_REFRESH_S:
                last[0] = now
                self.worker.report("position", np.asarray(h, dtype=float).tolist())
        return show

    def _report_state(self, report, note=""):
        """Ask the controller for its state (grbl ``?``) and position; report both."""
        if isinstance(self.controller, GrblController):
            state, h = self.controller.status()
        else:  # PI GCS has no one-word state: its position answers for it
            state, h = "on line", self.controller.position()
        report("state", f"{state}{note}")
        report("position", None if h is None else np.asarray(h).tolist())

    def read_state(self):
        self.worker.submit("read state", lambda report: self._report_state(report))

    def connect(self):
        port, dialect = self.port_url(), self.dialect_combo.currentText()
        try:
            origin = self.origin_choice()
        except InputError as error:
            self._status(f"Not connected: {error}", ERROR_STYLE)
            return
        # Read in the GUI thread; the simulator is the robot itself, never a Result's model.
        robot = self.nominal_choice.robot_nominal() if port.startswith("tpsim://") else None

        def job(report):
            diagnostics = Diagnostics()
            controller = self._open(port, dialect, origin, diagnostics)
            self.controller, self.port = controller, port
            if robot is not None:
                self.twin = make_twin(seed=0, nominal=robot)
            self._report_state(report, f" (connected to {port}, {dialect})")
            # The status line now says so: what it said before Connect ("Not connected:
            # nothing to stop", a refusal) is over.
            # (the port is on the state line: a URL is one word too long for this one)
            report("connected", f"Connected to the {dialect} controller; its state and "
                                f"position are shown below.")
            for diagnostic in diagnostics:  # grbl's settings, one line each
                report("warning", diagnostic.message)
        self.stop_pressed = False
        self.worker.submit("connect", job)

    def disconnect(self):
        def job(report):
            if self.controller is not None:
                self.controller.close()
            self.controller = None
            report("state", "disconnected")
            report("position", None)
        self.worker.submit("disconnect", job)

    def jog(self, direction):
        self.stop_pressed = False
        link = self.axis_combo.currentIndex()
        step = direction * self.step_spin.value()

        def job(report):
            limits = self.limits()
            start = self.controller.position()
            target = start.copy()
            target[link] += step
            limits.check(target, f"jog of link {link + 1}")  # refused before it is told
            report("state", f"moving link {link + 1} by {step:+.3f} mm")
            move_to(self.controller, target, limits.feed(preferences.get("Feed")), start=start)
            self._report_state(report)
        self.worker.submit("jog", job)

    def home(self):
        self.stop_pressed = False

        def job(report):
            report("state", "homing")
            home_cycle(self.controller)
            self._report_state(report, " (homed)")
        self.worker.submit("home", job)

    def stop(self):
        """STOP: halt the robot now, whatever runs (GUI thread; never waits for the queue).

        A session's run ends Stopped at the pose in progress (not recorded), a jog or a
        homing ends there; then the controller is asked where the axes rest. Pause,
        unlike STOP, finishes the pose in progress first (:meth:`pause`)."""
        controller = self.controller
        if controller is None:
            self._status("Not connected: nothing to stop.", WARN_STYLE)
            return
        self.stop_pressed = True
        session = self.session
        try:
            if session is not None and session.running:
                session.stop(STOP_REASON)  # the feed hold at once; the run sees it
            else:
                if session is not None and self.is_busy():
                    # a run about to start stops after its first pose; a request left
                    # by a STOP between runs would stop the next run after one pose
                    session.pause()
                if self.worker.busy:  # a jog or a homing polls the controller
                    stop_now(controller, STOP_REASON, busy=True)
                else:
                    def job(report):
                        stop_now(controller, STOP_REASON, busy=False)
                        self._report_state(report, " (stopped)")
                    self.worker.submit("stop", job)
        except Exception as error:  # the link may be gone; say so, never raise
            self._status(f"Stop could not be sent: {error}", ERROR_STYLE)
            return
        self._status("STOP sent: the robot halts now; where it stopped is read back from "
                     "the controller.", WARN_STYLE)

    def _report_after_fault(self, report):
        """After a fault or STOP (worker thread): the controller's state and position now,
        not those of the last report (the robot may have stopped mid-move); the CMM's
        state when one is live."""
        if self.cmm.source is not None:
            report("cmm", self.cmm.state())
        controller = self.controller
        if controller is None:
            return
        if controller.link is not None and not controller.link.alive:
            report("state", "link lost: position unknown until Resume "
                                          "reconnects")
            report("position", None)
            return
        try:
            self._report_state(report, " (after the stop)")
        except MotionFault as error:
            report("state", f"no answer ({error}): position unknown")
            report("position", None)


    def on_worker_error(self, report, name, error):
        """The worker's ``on_error`` (worker thread): a fault or a STOP leaves the robot
        where it stopped, so the controller is asked where that is. True when handled."""
        if isinstance(error, PositionLost):  # nothing moved: the user is asked to confirm
            report("position_doubt", str(error))
            return True
        if not isinstance(error, MotionFault):
            return False
        if self.stop_pressed and not isinstance(error, ConnectionLost):
            # the fault is the stop's own (grbl: Hold during the move); a lost link is not
            report("paused", f"Stopped by STOP during the {name}: motion halted, position "
                             f"read back.")
        else:
            report("error", f"{name}: {error}")
        try:
            self._report_after_fault(report)
        except Exception as inner:  # reporting must not kill the worker
            report("state", f"unknown ({type(inner).__name__}: {inner})")
        return True
