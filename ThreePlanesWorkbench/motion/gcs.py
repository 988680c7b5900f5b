"""PI GCS controller (General Command Set), behind the same interface as grbl.

Protocol used (shared/docs/cmm-and-motion-notes.md): lines end with LF; set
commands (``MOV``, ``VEL``, ``HLT``, ``FRF``) get no reply, so ``ERR?`` follows
each one (``0`` = no error; reading the error clears it); queries answer one
line per axis, ``1=10.0000``, every line but the last ending with a space
before the LF.

A move sets each axis velocity so that all six arrive together at the
vector feed (as a G1 line does), ``VEL 1 v1 ... 6 v6`` (mm/s), then
``MOV 1 h1 ... 6 h6``; it is finished when ``ONT?`` reports every axis on
target, and ``POS?`` then reads the positions back. ``ERR?`` is polled with
``ONT?`` so that a motion error (-1024, the GCS analogue of an alarm) stops
the wait at once. The stop is ``HLT`` (halt smoothly).
"""

import time

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.motion.controller import Controller
from ThreePlanesWorkbench.motion.faults import (ControllerAlarm, ControllerErrorReply,
                                                ControllerStateError, ControllerTimeout,
                                                GarbledReply)

#: PI GCS error codes a move can meet.
ERROR_TEXT = {
    1: "parameter syntax error",
    2: "unknown command",
    5: "unallowable move attempted on unreferenced axis, or move while servo off",
    7: "position out of limits",
    10: "controller was stopped by command",
    15: "invalid axis identifier",
    -1024: "motion error: position error too large, servo switched off",
}
#: ERR? codes that mean the motion itself failed (an alarm, not a refused command).
MOTION_ERRORS = (-1024,)
POSITION_TOLERANCE = 1e-3  # mm; POS? has four decimals
#: Lowest axis velocity sent (mm/s): an axis that does not move still needs a valid VEL.
MIN_VELOCITY = 1e-3


class GcsController(Controller):
    """A PI GCS controller with six axes (identifiers ``1``..``6`` by default)."""

    dialect = "gcs"
    default_axes = ("1", "2", "3", "4", "5", "6")

    def __init__(self, link, *args, **kwargs):
        super().__init__(link, *args, **kwargs)
        self._last_target = np.zeros(LINKS)

    # -- lines (also used by dry runs) --------------------------------------------
    def connect_lines(self):
        return ["*IDN?", "ERR?"]

    def _pairs(self, values, fmt):
        return " ".join(f"{axis} {fmt.format(round(float(v), 4) + 0.0)}"
                        for axis, v in zip(self.link_axes, values))

    def command_lines(self, h, feed, h_from=None):
        h = np.asarray(h, dtype=float).reshape(LINKS)
        start = self._last_target if h_from is None else np.asarray(h_from, dtype=float)
        delta = np.abs(h - start)
        length = float(np.linalg.norm(delta))
        speed = feed / 60.0
        velocity = (speed * delta / length) if length > 0 else np.full(LINKS, speed)
        velocity = np.maximum(velocity, MIN_VELOCITY)
        return [f"VEL {self._pairs(velocity, '{:.4f}')}", "ERR?",
                f"MOV {self._pairs(h, '{:.4f}')}", "ERR?"]

    def home_lines(self):
        return [f"FRF {' '.join(self.link_axes)}", "ERR?"]

    def clear_alarm_line(self):
        return "ERR?"

    # -- protocol ----------------------------------------------------------------------
    def _readline(self, what, deadline):
        remaining = deadline - time.monotonic()
        try:
            if remaining <= 0:
                raise ControllerTimeout("")
            return self.link.readline(remaining, keep_space=True)
        except ControllerTimeout:
            raise ControllerTimeout(f"{self.link.name}: no answer to {what!r} within "
                                    f"{self.reply_timeout:g} s") from None

    def query(self, command):
        """Send a query; return its answer lines (continuations joined)."""
        self.link.send_line(command)
        deadline = time.monotonic() + self.reply_timeout
        lines = []
        while True:
            line = self._readline(command, deadline)
            lines.append(line.strip())
            if not line.endswith(" "):
                return lines

    def error_code(self):
        """``ERR?`` as an int (0 = no error)."""
        answer = self.query("ERR?")
        try:
            return int(answer[0])
        except ValueError:
            raise GarbledReply(f"{self.link.name}: answer to 'ERR?' is not a number: "
                               f"{answer[0]!r}") from None

    def _set(self, command):
        """A set command followed by ``ERR?``; raise on a non-zero code."""
        self.link.send_line(command)
        code = self.error_code()
        if code in MOTION_ERRORS:
            raise ControllerAlarm(code, ERROR_TEXT.get(code, "motion error"))
        if code != 0:
            raise ControllerErrorReply(code, ERROR_TEXT.get(code, "unknown error"), command)

    def axis_values(self, command, convert=float):
        """``{axis: value}`` of a per-axis query (``POS?``, ``ONT?``)."""
        values = {}
        for line in self.query(command):
            if "=" not in line:
                raise GarbledReply(f"{self.link.name}: unexpected answer to {command!r}: "
                                   f"{line!r}")
            axis, value = line.split("=", 1)
            try:
                values[axis.strip()] = convert(value.strip())
            except ValueError:
                raise GarbledReply(f"{self.link.name}: unexpected answer to {command!r}: "
                                   f"{line!r}") from None
        missing = [a for a in self.link_axes if a not in values]
        if missing:
            raise GarbledReply(f"{self.link.name}: {command!r} did not report axes "
                               f"{', '.join(missing)}")
        return values

    # -- interface -------------------------------------------------------------------
    def connect(self, allow_alarm=False):
        self.link.discard_input()
        self.identity = self.query("*IDN?")[0]
        code = self.error_code()
        if code in MOTION_ERRORS:
            raise ControllerAlarm(code, ERROR_TEXT.get(code, "motion error")
                                  + " (pending at connection; check the robot)")
        self._last_target = self.position()

    def send_move(self, h, feed):
        lines = self.command_lines(h, feed)
        self._set(lines[0])
        self._set(lines[2])
        self._last_target = np.asarray(h, dtype=float).copy()

    def wait_idle(self, target, timeout):
        deadline = time.monotonic() + timeout
        while True:
            code = self.error_code()
            if code != 0:
                if code in MOTION_ERRORS:
                    raise ControllerAlarm(code, ERROR_TEXT.get(code, "motion error"))
                raise ControllerErrorReply(code, ERROR_TEXT.get(code, "unknown error"))
            on_target = self.axis_values("ONT?", lambda v: int(v) == 1)
            if self.on_position is not None:
                # GCS's on-target answer has no position: one POS? more per poll.
                self.on_position(self.position())
            if all(on_target[a] for a in self.link_axes):
                h = self.position()
                gap = float(np.max(np.abs(h - target)))
                if gap > POSITION_TOLERANCE:
                    raise ControllerStateError(f"{self.link.name}: all axes report on target "
                                               f"but one is {gap:.4f} mm from the command")
                return h
            if time.monotonic() > deadline:
                raise ControllerTimeout(f"{self.link.name}: the move did not end within "
                                        f"{timeout:.1f} s")
            time.sleep(self.poll_interval)

    def position(self):
        values = self.axis_values("POS?")
        h = np.array([values[a] for a in self.link_axes])
        if not np.all(np.isfinite(h)):
            raise GarbledReply(f"{self.link.name}: 'POS?' reported a non-finite position: "
                               f"{h.tolist()}")
        return h

    def stop(self):
        self.link.send_line("HLT")
        return True

    def home_cycle(self, timeout, progress=None):
        self._set(self.home_lines()[0])
        h = self.wait_idle(np.zeros(LINKS), timeout)
        self._last_target = np.zeros(LINKS)
        if progress is not None:  # GCS tells no state while referencing: only its end
            progress("referenced", h)

    def clear_alarm(self):
        code = self.error_code()
        self.log.note(f"cleared error {code}")
