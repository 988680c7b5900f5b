"""grbl-1.1-style G-code controller (grblHAL, FluidNC and the like with six axes).

Protocol used (shared/docs/cmm-and-motion-notes.md):

- every line is answered ``ok`` or ``error:N``; the controller may push
  ``ALARM:N``, ``[MSG:...]`` and, after a reset, its ``Grbl ...`` banner;
- ``?`` (no newline) returns ``<State|MPos:x,y,z,a,b,c|FS:feed,speed>``;
- ``!`` feed hold, ``~`` resume, Ctrl-X (0x18) soft reset; the stop after a
  fault is ``!`` and, once the hold is complete, Ctrl-X (see :meth:`GrblController.stop`);
- a move is one line ``G90 G1 X.. Y.. Z.. A.. B.. C.. F..`` (absolute, mm,
  feed in mm/min), then ``?`` is polled until ``Idle`` at the target.

Axis letters are ``XYZABC`` by default (``XYZUVW`` on other firmwares), in
the order the controller reports ``MPos``.
"""

import time

import numpy as np

from ThreePlanesWorkbench.motion.driver import (LINKS, Controller, ControllerAlarm,
                                                ControllerErrorReply, ControllerStateError,
                                                ControllerTimeout, GarbledReply, MotionFault)

#: grbl 1.1 error codes a six-axis move can meet.
ERROR_TEXT = {
    1: "G-code words consist of a letter and a value; letter was not found",
    2: "missing the expected G-code word value or numeric value format is not valid",
    3: "grbl '$' system command was not recognized or supported",
    9: "G-code commands are locked out during alarm or jog state",
    15: "jog target exceeds machine travel",
    20: "unsupported or invalid g-code command found in block",
    22: "feed rate has not yet been set or is undefined",
    33: "the motion command has an invalid target",
}
#: grbl 1.1 alarm codes.
ALARM_TEXT = {
    1: "hard limit triggered; machine position is likely lost, re-homing is recommended",
    2: "soft limit: the G-code motion target exceeds machine travel",
    3: "reset while in motion; machine position is likely lost",
    4: "probe fail: not in the expected initial state",
    5: "probe fail: did not contact the workpiece",
    6: "homing fail: reset during the homing cycle",
    7: "homing fail: safety door opened during homing",
    8: "homing fail: pull-off travel failed to clear the limit switch",
    9: "homing fail: could not find the limit switch",
}
#: Reported positions have three decimals: a position within this is "at the target" (mm).
POSITION_TOLERANCE = 2e-3
#: Idle polls away from the target tolerated before "stopped short" is a fault.
IDLE_SHORT_POLLS = 3


def parse_status(text):
    """``(state, positions list or None, fields dict)`` of a ``<...>`` status report."""
    body = text.strip()[1:-1]
    parts = body.split("|")
    state = parts[0].split(":")[0]
    fields = {}
    for part in parts[1:]:
        if ":" in part:
            key, value = part.split(":", 1)
            fields[key] = value
    raw = fields.get("MPos", fields.get("WPos"))
    positions = None
    if raw is not None:
        try:
            positions = [float(v) for v in raw.split(",")]
        except ValueError:
            positions = None
    return state, positions, fields


class GrblController(Controller):
    """A grbl 1.1 controller on a :class:`~.driver.SerialLink`."""

    dialect = "grbl"
    default_axes = tuple("XYZABC")

    # -- lines (also used by dry runs) --------------------------------------------
    def connect_lines(self):
        return ["?", "G21 G90"]

    def command_lines(self, h, feed):
        h = np.asarray(h, dtype=float).reshape(LINKS)
        words = " ".join(f"{axis}{round(float(value), 4) + 0.0:.4f}"
                         for axis, value in zip(self.link_axes, h))
        return [f"G90 G1 {words} F{feed:.1f}"]

    def home_lines(self):
        return ["$H"]

    def clear_alarm_line(self):
        return "$X"

    # -- protocol ----------------------------------------------------------------------
    def _other_line(self, line, context):
        """React to a pushed or unexpected line; return normally only for harmless ones."""
        if line.startswith("ALARM:"):
            code = _code(line[6:])
            raise ControllerAlarm(code, ALARM_TEXT.get(code, "unknown alarm") + context)
        if line.startswith("error:"):
            code = _code(line[6:])
            raise ControllerErrorReply(code, ERROR_TEXT.get(code, "unknown error"))
        if line.startswith("[") and line.endswith("]"):
            return  # [MSG:...], [VER:...]: informational, already logged
        if line.startswith("Grbl "):
            raise ControllerStateError(f"{self.link.name}: the controller was reset "
                                       f"(banner {line!r}){context}")
        if line == "ok" or (line.startswith("<") and line.endswith(">")):
            return
        raise GarbledReply(f"{self.link.name}: unexpected reply {line!r}{context}")

    def _command(self, text, timeout=None):
        """Send one line and wait for its ``ok``."""
        self.link.send_line(text)
        deadline = time.monotonic() + (timeout or self.reply_timeout)
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ControllerTimeout(f"{self.link.name}: no 'ok' to {text!r} within "
                                        f"{timeout or self.reply_timeout:g} s")
            try:
                line = self.link.readline(remaining)
            except ControllerTimeout:
                raise ControllerTimeout(f"{self.link.name}: no 'ok' to {text!r} within "
                                        f"{timeout or self.reply_timeout:g} s") from None
            if line == "ok":
                return
            if line.startswith("error:"):
                code = _code(line[6:])
                raise ControllerErrorReply(code, ERROR_TEXT.get(code, "unknown error"), text)
            self._other_line(line, f" (while waiting for 'ok' to {text!r})")

    def status(self):
        """Poll ``?``: ``(state, h (6,) or None)``."""
        self.link.write(b"?", note="?")
        deadline = time.monotonic() + self.reply_timeout
        while True:
            remaining = deadline - time.monotonic()
            try:
                if remaining <= 0:
                    raise ControllerTimeout("")
                line = self.link.readline(remaining)
            except ControllerTimeout:
                raise ControllerTimeout(f"{self.link.name}: no status report to '?' within "
                                        f"{self.reply_timeout:g} s") from None
            if line.startswith("<") and line.endswith(">"):
                state, positions, _ = parse_status(line)
                if positions is None or len(positions) < len(self.axis_names) or \
                        not np.all(np.isfinite(positions)):
                    raise GarbledReply(f"{self.link.name}: status report without "
                                       f"{len(self.axis_names)} finite positions: {line!r}")
                return state, self.axes_to_links(positions[:len(self.axis_names)])
            self._other_line(line, " (while polling the status)")

    # -- interface -------------------------------------------------------------------
    def connect(self):
        self.link.discard_input()
        state, _ = self.status()
        if state == "Alarm":
            raise ControllerStateError(f"{self.link.name}: the controller is in alarm "
                                       f"(locked); check the robot, then clear the alarm "
                                       f"($X, option --clear-alarm)")
        self._command("G21 G90")

    def send_move(self, h, feed):
        for line in self.command_lines(h, feed):
            self._command(line)

    def wait_idle(self, target, timeout):
        deadline = time.monotonic() + timeout
        target = np.asarray(target, dtype=float)
        short = 0
        while True:
            state, h = self.status()
            if self.on_position is not None:
                self.on_position(h)
            if state == "Idle":
                if np.max(np.abs(h - target)) <= POSITION_TOLERANCE:
                    return h
                short += 1
                if short >= IDLE_SHORT_POLLS:
                    raise ControllerStateError(
                        f"{self.link.name}: the controller is idle but not at the target "
                        f"(largest gap {np.max(np.abs(h - target)):.4f} mm)")
            elif state == "Alarm":
                raise ControllerAlarm("?", "the controller reports the Alarm state")
            elif state in ("Hold", "Door", "Sleep"):
                raise ControllerStateError(f"{self.link.name}: the controller went to "
                                           f"{state} during the move")
            if time.monotonic() > deadline:
                raise ControllerTimeout(f"{self.link.name}: the move did not end within "
                                        f"{timeout:.1f} s (state {state})")
            time.sleep(self.poll_interval)

    def position(self):
        return self.status()[1]

    def stop(self):
        """Feed hold (``!``); once the hold is complete, soft reset (Ctrl-X) to flush the
        rest of the move from the planner, so that no ``~`` can ever resume it.

        A reset while the axes still move would lose the position (ALARM:3), so
        Ctrl-X goes out only after a status report says ``Hold:0`` (stopped); if
        the controller does not answer, only the hold is sent.
        """
        self.link.write(b"!", note="! (feed hold)")
        if self._hold_complete():
            self.link.write(b"\x18", note="^X (soft reset: flush the held move)")
            self._skip_until_banner()
        return True

    def _hold_complete(self):
        deadline = time.monotonic() + self.reply_timeout
        while time.monotonic() < deadline:
            self.link.write(b"?", note="?")
            try:
                line = self.link.readline(max(0.0, deadline - time.monotonic()))
                while not (line.startswith("<") and line.endswith(">")):
                    line = self.link.readline(max(0.0, deadline - time.monotonic()))
            except (ControllerTimeout, GarbledReply):
                continue
            except MotionFault:
                return False
            state = line[1:].split("|")[0]
            if state == "Hold:0":
                return True
            if state in ("Idle", "Alarm"):
                return False  # nothing queued to flush (Alarm already flushed it)
            time.sleep(self.poll_interval)
        return False

    def _skip_until_banner(self):
        deadline = time.monotonic() + self.reply_timeout
        try:
            while not self.link.readline(max(0.0, deadline - time.monotonic())).startswith("Grbl "):
                pass
        except MotionFault:
            pass

    def reset(self):
        """Soft reset (Ctrl-X): aborts everything; the controller may then need homing."""
        self.link.write(b"\x18", note="^X (soft reset)")
        return True

    def home_cycle(self, timeout):
        self._command("$H", timeout=timeout)

    def clear_alarm(self):
        self._command("$X")


def _code(text):
    try:
        return int(text.strip())
    except ValueError:
        return text.strip()
