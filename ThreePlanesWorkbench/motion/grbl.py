"""grbl-1.1-style G-code controller: grblHAL, grbl, FluidNC and the like with six axes.

Protocol used (shared/docs/cmm-and-motion-notes.md, measured on grblHAL's own
firmware, ``tests/engine/test_grblhal_firmware.py``):

- every line is answered ``ok`` or ``error:N``; the controller may push
  ``ALARM:N``, ``[MSG:...]`` and, after a reset, its banner (``Grbl 1.1h [...]``,
  ``GrblHAL 1.1f [...]``, FluidNC's ``Grbl 3.7 [FluidNC v3.7 ...]``);
- ``?`` (no newline) returns ``<State|MPos:x,y,z,a,b,c|...>`` (``WPos`` instead
  with ``$10`` bit 0 clear, inches with ``$13=1``, ``H:1`` when homed on grblHAL);
- ``!`` feed hold, ``~`` resume, Ctrl-X soft reset, Ctrl-Y (grblHAL) stop:
  flush the planner without a reset;
- a move is one line ``G90 G53 G1 X.. Y.. Z.. A.. B.. C.. F..``: absolute, in
  machine coordinates (G53: no G54-G59/G92 offset can shift it), mm (``G21`` at
  connection), feed in mm/min; then ``?`` is polled until ``Idle`` at the target.

Connecting identifies the firmware (``$I``) and reads its settings (``$$``):
steps/mm (``$100``-``$105``) give the arrival tolerance, ``$13`` the report
units, ``$10`` machine or work positions, ``$22`` homing, ``$20`` and
``$130``-``$135`` the soft-limit travel, ``$110``-``$115`` the axis rates,
``$376`` rotary axes. What would make positions wrong is refused with one line
saying what to change (:class:`ControllerSetupError`); the rest is handled
(inch reports converted, work positions corrected by the work offset) or
warned of (:attr:`GrblController.warnings`). What its replies say (banners,
``$I``, status reports, error and alarm codes) is read by :mod:`.grbl_replies`.

Link i's displacement h_i (mm) is the machine position of its axis minus
``origin[i]``, the machine position of the robot's home pose (h = 0): 0 unless
the controller homes to a switch at the end of travel, where the user gives it.

Axis letters are ``XYZABC`` by default (``XYZUVW`` on other firmwares), in
the order the controller reports its positions.
"""

import re
import time

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS, MM_PER_INCH
from ThreePlanesWorkbench.motion.controller import Controller
from ThreePlanesWorkbench.motion.faults import (ControllerAlarm, ControllerErrorReply,
                                                ControllerSetupError, ControllerStateError,
                                                ControllerTimeout, GarbledReply, MotionFault)
from ThreePlanesWorkbench.motion.grbl_replies import (Firmware, alarm_fault, error_text,
                                                      identify, is_banner, parse_status,
                                                      position_decimals, reply_code)

#: Arrival tolerance when the controller lists no steps/mm (mm): half a step at 250/mm.
POSITION_TOLERANCE = 2e-3
#: Idle polls away from the target tolerated before "stopped short" is a fault.
IDLE_SHORT_POLLS = 3
#: Decimals of the coordinates a move line carries (0.1 um: below any step).
COMMAND_DECIMALS = 4
#: Seconds between status polls while the homing cycle runs.
HOMING_POLL_S = 1.0
#: Seconds between looks, while a command waits for its ``ok``, for a feed hold sent since.
HOLD_CHECK_S = 0.05
#: How the refusals name what the user does about them: the command line's options.
#: A GUI gives its own words (its fields, its buttons) in ``GrblController.remedies``.
CLI_REMEDIES = {
    "origin": "with --origin X,Y,Z,A,B,C (or --origin here with the robot at its home pose)",
    "correct origin": "correct --origin",
    "home": "run robot home --cycle",
    "clear alarm": "clear the alarm ($X, option --clear-alarm)",
}


class GrblController(Controller):
    """A grbl-family controller on a :class:`~.serial_link.SerialLink`.

    ``origin`` (6,) mm: the machine position of each link's h = 0 (None: not
    given; 0 is then assumed where the controller does not home, and refused by
    :meth:`check_setup` where it does). After :meth:`connect`: :attr:`firmware`,
    :attr:`settings` (``{number: text}``), :attr:`tolerance` (6,) mm,
    :attr:`max_rates` (6,) mm/min or None, :attr:`warnings` (one line each).
    """

    dialect = "grbl"
    default_axes = tuple("XYZABC")

    def __init__(self, link, *args, origin=None, **kwargs):
        super().__init__(link, *args, **kwargs)
        self.origin_given = origin is not None
        self.origin = np.zeros(LINKS) if origin is None else \
            np.asarray(origin, dtype=float).reshape(LINKS)
        self.firmware = Firmware("grbl-compatible")
        self.settings = {}
        self.tolerance = np.full(LINKS, POSITION_TOLERANCE)
        self.max_rates = None
        self.warnings = []
        self.state = None
        self.homed = None          # grblHAL's H: field (True/False), None when not reported
        # A feed hold went out alone (feed_hold): grbl holds even from Idle and reads no
        # line until the hold is flushed, so the next command completes the stop first.
        self.hold_pending = False
        self._holds_sent = 0       # feed holds written by feed_hold (a waiting command sees one)
        self._inch_axes = np.zeros(len(self.axis_names), bool)  # reported in inches
        self._work_offset = None   # WCO (mm) when positions come as WPos
        self.remedies = dict(CLI_REMEDIES)

    def identity(self):
        """What a journal keeps of this controller, to check at resume (:meth:`check_same`)."""
        steps = self._axis_settings(100)
        return {"firmware": str(self.firmware),
                "steps_per_mm": None if steps is None else steps.tolist()}

    def check_same(self, identity):
        """Refuse a controller whose steps/mm differ from ``identity``'s (a journal's): the
        session's origin and every recorded position are in the old units."""
        steps, before = self._axis_settings(100), (identity or {}).get("steps_per_mm")
        if steps is None or before is None or np.allclose(steps, before):
            return
        i = int(np.argmax(np.abs(steps - np.asarray(before))))
        number = 100 + self.axis_names.index(self.link_axes[i])
        raise ControllerSetupError(
            f"{self.link.name}: link {i + 1}: ${number} is {steps[i]:g} steps/mm, the session "
            f"started with {before[i]:g}: restore ${number}={before[i]:g} to resume it")

    def set_origin(self, origin=None):
        """Make ``origin`` (6,) mm, or where the links are now (None: the robot stands at
        its home pose), the machine position of h = 0."""
        if origin is None:
            self.status()
            origin = self._machine_links
        self.origin = np.asarray(origin, dtype=float).reshape(LINKS).copy()
        self.origin_given = True
        self.link.log.note(f"origin (machine position of h = 0): "
                           f"{', '.join(f'{a}{v:g}' for a, v in zip(self.link_axes, self.origin))}")

    # -- lines (also used by dry runs) --------------------------------------------
    def connect_lines(self):
        return ["?", "$I", "$$", "G21 G90"]

    def machine_target(self, h):
        """Machine coordinates (mm) of the link axes for displacements ``h`` (6,)."""
        return self.origin + np.asarray(h, dtype=float).reshape(LINKS)

    def command_lines(self, h, feed):
        target = self.machine_target(h)
        words = " ".join(f"{axis}{round(float(value), COMMAND_DECIMALS) + 0.0:.4f}"
                         for axis, value in zip(self.link_axes, target))
        return [f"G90 G53 G1 {words} F{feed:.1f}"]

    def home_lines(self):
        return ["$H"]

    def clear_alarm_line(self):
        return "$X"

    # -- settings --------------------------------------------------------------------
    def _setting(self, number, cast=float):
        text = self.settings.get(number)
        if text is None:
            return None
        try:
            return cast(float(text)) if cast is int else cast(text)
        except ValueError:
            return None

    def _axis_settings(self, base):
        """Per-link values of ``$base+axis`` (steps/mm 100, rate 110, travel 130), or None."""
        values = [self._setting(base + self.axis_names.index(a)) for a in self.link_axes]
        return None if any(v is None for v in values) else np.array(values)

    @property
    def homing_enabled(self):
        flags = self._setting(22, int)
        return bool(flags and flags & 1)

    @property
    def homing_required(self):
        """``$22`` bits 0 and 2: homing enabled and required at startup (init lock)."""
        flags = self._setting(22, int)
        return bool(flags and flags & 1 and flags & 4)

    def _rotary_links(self):
        mask = self._setting(376, int) or 0
        if self.firmware.family != "grblHAL" or not mask:
            return []
        # $376 bit 0 is the fourth axis (A), bit 1 the fifth...
        return [i for i, a in enumerate(self.link_axes)
                if self.axis_names.index(a) >= 3 and mask & (1 << (self.axis_names.index(a) - 3))]

    def _apply_settings(self, report_decimals):
        """Tolerance, units, rates and warnings from :attr:`settings` (after ``$$``);
        ``report_decimals`` per axis, as the status report writes them."""
        steps = self._axis_settings(100)
        rotary = self._rotary_links()
        inches = self._setting(13, int) == 1
        self._inch_axes = np.zeros(len(self.axis_names), bool)
        if inches:
            rotary_axes = {self.link_axes[i] for i in rotary}
            self._inch_axes = np.array([k < 3 or a not in rotary_axes
                                        for k, a in enumerate(self.axis_names)])
        if steps is not None and np.all(steps > 0):
            # A position is a whole number of steps: the target rounds to the nearest
            # step, the report to its decimals (in inches: 0.0001 in = 2.54 um),
            # the command line to 4 decimals.
            unit = np.where(self._inch_axes[self._link_index], MM_PER_INCH, 1.0)
            decimals = np.resize(report_decimals, len(self.axis_names))[self._link_index]
            self.tolerance = (0.5 / steps + 0.5 * 10.0 ** -decimals.astype(float) * unit
                              + 0.5 * 10.0 ** -COMMAND_DECIMALS + 1e-9)
        rates = self._axis_settings(110)
        self.max_rates = rates if rates is not None and np.all(rates > 0) else None
        if rotary:
            letters = ", ".join(self.link_axes[i] for i in rotary)
            self.warnings.append(
                f"$376={self.settings[376]}: the controller treats axes {letters} (links "
                f"{', '.join(str(i + 1) for i in rotary)}) as rotary (degrees); the tracks are "
                f"linear: set $376=0")

    def check_setup(self, stroke=None, moving=True):
        """Refuse (:class:`ControllerSetupError`, one line saying what to change) what
        would make moves wrong: a homing controller without an origin, or not homed;
        a travel shorter than a stroke; a stroke outside the soft-limit envelope.

        ``stroke`` (6, 2) mm of h. ``moving`` False (homing) skips the origin checks.
        """
        name = self.link.name if self.link is not None else "controller"
        if not moving:
            return
        if self.homing_enabled and not self.origin_given:
            raise ControllerSetupError(
                f"{name}: the controller homes ($22={self.settings[22]}): its machine zero is "
                f"where homing ends, not the robot's home pose; give the machine position of "
                f"h = 0 {self.remedies['origin']}")
        if self.state == "Alarm":
            if self.homing_required:
                raise ControllerSetupError(
                    f"{name}: the controller must be homed first (homing required, "
                    f"$22={self.settings[22]}): {self.remedies['home']}")
            raise ControllerSetupError(f"{name}: the controller is in alarm (locked); check "
                                       f"the robot, then {self.remedies['clear alarm']}")
        if self.homing_enabled and self.homed is False:
            raise ControllerSetupError(f"{name}: the controller is not homed ($22="
                                       f"{self.settings[22]}): {self.remedies['home']}")
        if stroke is None:
            return
        stroke = np.asarray(stroke, dtype=float).reshape(LINKS, 2)
        travel = self._axis_settings(130)
        if travel is None:
            return
        span = stroke[:, 1] - stroke[:, 0]
        short = np.flatnonzero(span > travel + 1e-9)
        if short.size:
            i = short[0]
            number = 130 + self.axis_names.index(self.link_axes[i])
            raise ControllerSetupError(
                f"{name}: link {i + 1}: the controller's travel ${number}={self.settings[number]}"
                f" mm is shorter than the stroke [{stroke[i, 0]:g}, {stroke[i, 1]:g}] mm; set "
                f"${number} to the track's travel (at least {span[i]:g})")
        if self._setting(20, int) == 1 and self.homing_enabled:
            for i, axis in enumerate(self.link_axes):
                k = self.axis_names.index(axis)
                (lo, hi), pulloff = self._soft_limits(k, travel[i])
                window = self.origin[i] + stroke[i]
                if window[0] < lo - 1e-9 or window[1] > hi + 1e-9:
                    shrunk = (f"; the pull-off $27={self.settings[27]} is kept clear of the "
                              f"switches since hard limits are on ($21=1)") if pulloff else ""
                    raise ControllerSetupError(
                        f"{name}: link {i + 1}: the stroke [{stroke[i, 0]:g}, {stroke[i, 1]:g}] "
                        f"mm about the origin {axis}{self.origin[i]:g} reaches machine "
                        f"{axis}{window[0]:g}..{window[1]:g}, outside the soft limits "
                        f"{lo:g}..{hi:g} ($20=1, ${130 + k}{shrunk}); "
                        f"{self.remedies['correct origin']} or the travel")

    def _soft_limits(self, k, travel):
        """The soft-limit envelope (lo, hi) mm in machine coordinates of the homed axis
        ``k`` with ``travel`` mm, and the pull-off (mm) it is shrunk by, as grblHAL's
        ``limits_set_work_envelope`` sets them: [-travel, 0], or [0, travel] when homing
        sets the origin ($22 bit 3) and the axis homes towards negative ($23); shrunk by
        the pull-off $27 at the switch end(s) when hard limits are on ($21 bit 0) and
        the axis is in a homing cycle ($44-$49; grbl 1.1 lists none and has no shrink).
        """
        cycles = 0
        for number in range(44, 50):
            cycles |= self._setting(number, int) or 0
        hard = bool((self._setting(21, int) or 0) & 1)
        pulloff = (self._setting(27) or 0.0) if hard and cycles & (1 << k) else 0.0
        if (self._setting(22, int) or 0) & 8:  # force origin: 0 where homing ended
            if (self._setting(23, int) or 0) & (1 << k):
                return (0.0, travel - pulloff), pulloff
            return (-travel + pulloff, 0.0), pulloff
        return (-travel + pulloff, -pulloff), pulloff

    # -- protocol ----------------------------------------------------------------------
    def _other_line(self, line, context):
        """React to a pushed or unexpected line; return normally only for harmless ones."""
        if line.startswith("ALARM:"):
            raise alarm_fault(line, self.firmware.family, context)
        if line.startswith("error:"):
            code = reply_code(line[6:])
            raise ControllerErrorReply(code, error_text(code, self.firmware.family))
        if line.startswith("[") and line.endswith("]"):
            return  # [MSG:...], [VER:...]: informational, already logged
        if is_banner(line):
            reset = ControllerStateError(f"{self.link.name}: the controller was reset "
                                         f"(banner {line!r}); its position may be lost{context}")
            reset.position_lost = True
            raise reset
        if line == "ok" or (line.startswith("<") and line.endswith(">")):
            return
        raise GarbledReply(f"{self.link.name}: unexpected reply {line!r}{context}")

    def _command(self, text, timeout=None, collect=None):
        """Send one line and wait for its ``ok``; lines before it go to ``collect`` (a list)
        when given. A hold left by :meth:`feed_hold` is flushed first (:meth:`stop`).

        A feed hold written by :meth:`feed_hold` once this command has begun (a STOP from
        another thread) may reach the controller before it reads the line (real-time
        bytes overtake the line in its input buffer), and held it answers nothing: the
        wait then ends at once as the stop it is (:meth:`_held`), not as a missing
        ``ok``. A wait that times out with no feed hold sent stays a timeout: no status
        poll delays the stop of a controller gone silent."""
        holds = self._holds_sent
        self._complete_hold()
        self.link.send_line(text)
        limit = timeout or self.reply_timeout
        deadline = time.monotonic() + limit
        while True:
            if self._holds_sent != holds:
                raise self._held(text, "a feed hold was sent meanwhile")
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ControllerTimeout(f"{self.link.name}: no 'ok' to {text!r} within "
                                        f"{limit:g} s")
            try:
                line = self.link.readline(min(remaining, HOLD_CHECK_S))
            except ControllerTimeout:
                continue
            if line == "ok":
                return
            if line.startswith("error:"):
                code = reply_code(line[6:])
                raise ControllerErrorReply(code, error_text(code, self.firmware.family), text)
            if collect is not None and not line.startswith(("ALARM:", "<")) \
                    and not is_banner(line):
                collect.append(line)
                continue
            self._other_line(line, f" (while waiting for 'ok' to {text!r})")

    def _held(self, text, why):
        """The fault of a command the controller held before answering (the caller's
        stop, ``move_and_wait``'s, completes it): a state, as a hold during a move."""
        return ControllerStateError(f"{self.link.name}: the controller went to Hold before "
                                    f"answering {text!r} ({why}); held, it reads no line")

    def _status_line(self, banner_ok=False):
        """Send ``?`` and return its report; one re-poll when the first is not answered."""
        for attempt in (1, 2):
            self.link.write(b"?", note="?")
            deadline = time.monotonic() + self.reply_timeout
            try:
                while True:
                    remaining = deadline - time.monotonic()
                    if remaining <= 0:
                        raise ControllerTimeout("")
                    line = self.link.readline(remaining)
                    if line.startswith("<") and line.endswith(">"):
                        return line
                    if banner_ok and (is_banner(line) or line.startswith(("ALARM:", "error:"))):
                        # A controller starting up as the port opens (grblHAL pushes
                        # error:7 on a fresh EEPROM); '?' itself is never answered so.
                        continue
                    self._other_line(line, " (while polling the status)")
            except ControllerTimeout:
                if attempt == 2:
                    raise ControllerTimeout(
                        f"{self.link.name}: no status report to '?' within "
                        f"{self.reply_timeout:g} s, twice") from None
                self.link.log.note("no status report; polling once more")

    def status(self, banner_ok=False):
        """Poll ``?``: ``(state, h (6,))``; sets :attr:`state` and :attr:`homed`."""
        return self._report(self._status_line(banner_ok))

    def _report(self, line):
        """``(state, h (6,))`` of a status report line, in mm from the origin."""
        state, positions, fields = parse_status(line)
        if positions is None or len(positions) < len(self.axis_names) or \
                not np.all(np.isfinite(positions)):
            raise GarbledReply(f"{self.link.name}: status report without "
                               f"{len(self.axis_names)} finite positions: {line!r}")
        values = np.asarray(positions[:len(self.axis_names)], dtype=float)
        values = np.where(self._inch_axes, values * MM_PER_INCH, values)
        if "WCO" in fields:
            try:
                wco = np.array([float(v) for v in fields["WCO"].split(",")][:len(values)])
                self._work_offset = np.where(self._inch_axes, wco * MM_PER_INCH, wco)
            except ValueError:
                pass
        if "MPos" not in fields and self._work_offset is not None:
            values = values + self._work_offset  # WPos = MPos - WCO
        if "H" in fields:
            self.homed = fields["H"].split(",")[0].strip() == "1"
        self.state = state
        self._machine_links = self.axes_to_links(values)
        return state, self._machine_links - self.origin

    # -- interface -------------------------------------------------------------------
    def connect(self, allow_alarm=False):
        """Identify the firmware, read its settings and check them; then ``G21 G90``.

        A controller in Alarm is refused unless ``allow_alarm`` (homing, clearing).
        """
        self.link.discard_input()
        self.warnings = []
        line = self._status_line(banner_ok=True)
        state, positions, fields = parse_status(line)
        self.state = state
        self.hold_pending = False
        if state == "Hold":
            self._flush_found_hold(line.strip()[1:-1].split("|")[0])
        info = []
        try:
            self._command("$I", collect=info)
        except ControllerErrorReply:
            info = []  # not every grbl-like firmware answers $I
        self.firmware = identify(info)
        if self.firmware.axes and self.firmware.axes != "".join(self.axis_names):
            raise ControllerSetupError(
                f"{self.link.name}: the controller reports axes {self.firmware.axes} ($I) but "
                f"{''.join(self.axis_names)} were expected: give --axes {self.firmware.axes}"
                + (" (six are needed)" if len(self.firmware.axes) < LINKS else ""))
        listing = []
        try:
            self._command("$$", timeout=max(self.reply_timeout, 5.0), collect=listing)
        except ControllerErrorReply:
            listing = []
        self.settings = {}
        for entry in listing:
            match = re.match(r"^\$(\d+)=(\S*)", entry)
            if match:
                self.settings[int(match.group(1))] = match.group(2)
        raw = fields.get("MPos", fields.get("WPos", "0.000"))
        self._apply_settings(position_decimals(raw))
        if not self.settings:
            self.warnings.append(f"{self.firmware} lists no settings ($$): steps/mm unknown, "
                                 f"arrival tolerance {POSITION_TOLERANCE:g} mm")
        if "MPos" not in fields:
            self._work_offset = self._read_work_offset()
        for text in self.warnings:
            self.link.log.note(f"warning: {text}")
        self.link.log.note(f"connected: {self.firmware}, arrival tolerance "
                           f"{', '.join(f'{t:.4f}' for t in self.tolerance)} mm")
        self.status()
        if self.state == "Alarm" and not allow_alarm:
            if self.homing_required:
                raise ControllerSetupError(
                    f"{self.link.name}: the controller must be homed first (homing required, "
                    f"$22={self.settings[22]}): {self.remedies['home']}")
            raise ControllerStateError(f"{self.link.name}: the controller is in alarm "
                                       f"(locked); check the robot, then "
                                       f"{self.remedies['clear alarm']}")
        if self.state != "Alarm":
            self._command("G21 G90")

    def _read_work_offset(self):
        """The work offset (mm, per axis) between WPos and MPos: the active G54-G59.3
        system plus G92 and the tool length offset (``$#``, ``$G``)."""
        offsets, modes = [], []
        self._command("$#", collect=offsets)
        self._command("$G", collect=modes)
        table = {}
        for entry in offsets:
            match = re.match(r"^\[(G5[4-9](?:\.\d)?|G92|TLO):([^\]:]*)", entry)
            if match:
                values = np.array([float(v) for v in match.group(2).split(",")])
                if values.size == 1:  # grbl's TLO: one value, on the tool length axis (Z)
                    values = np.where(np.arange(len(self.axis_names)) == 2, values[0], 0.0)
                table[match.group(1)] = np.resize(values, len(self.axis_names))
        active = "G54"
        for entry in modes:
            match = re.search(r"\b(G5[4-9](?:\.\d)?)\b", entry)
            if match:
                active = match.group(1)
        zero = np.zeros(len(self.axis_names))
        offset = table.get(active, zero) + table.get("G92", zero) + table.get("TLO", zero)
        offset = np.where(self._inch_axes, offset * MM_PER_INCH, offset)
        self.link.log.note(f"positions are reported as WPos: work offset {active}+G92+TLO = "
                           f"{', '.join(f'{v:g}' for v in offset)} mm")
        return offset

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
                gap = np.abs(h - target)
                if np.all(gap <= self.tolerance):
                    return h
                short += 1
                if short >= IDLE_SHORT_POLLS:
                    worst = int(np.argmax(gap - self.tolerance))
                    raise ControllerStateError(
                        f"{self.link.name}: the controller is idle but not at the target "
                        f"(link {worst + 1}: {gap[worst]:.4f} mm off, tolerance "
                        f"{self.tolerance[worst]:.4f} mm)")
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

    def feed_hold(self, note="feed hold"):
        """Write the real-time feed hold ``!`` alone, from any thread (it needs no reply):
        the thread polling a move sees the hold and completes the stop. grbl and grblHAL
        hold from Idle too (``Hold:0``) and then read no line until the hold is flushed, so
        the next command, on whichever thread sends it, completes the stop first."""
        # In this order, whatever a command on another thread does in between: it either
        # finds the hold pending and completes it after this ``!``, or sees the count
        # change while it waits (``_command``).
        self.link.write(b"!", note=f"! ({note})")
        self.hold_pending = True
        self._holds_sent += 1

    def _complete_hold(self):
        if self.hold_pending:
            self.link.log.note("completing the stop of a feed hold sent alone")
            self.stop()

    def _flush_found_hold(self, state):
        """Flush a hold found at connection (``state`` ``Hold:0`` or ``Hold:1``), before
        ``$I``: a feed hold this connection did not send (a STOP whose program ended
        before completing it, the controller's own hold button). Held, the controller
        reads no line, so ``$I`` cannot tell the firmware first; its answer to Ctrl-Y
        does. grblHAL's stop (Ctrl-Y) flushes the hold without a reset, so a homed
        machine stays homed, and the first status report after it says Idle (measured
        on grblHAL's firmware: ``[MSG:Stop]``, Idle, ``H:1`` kept; Ctrl-X there loses
        the homing, ``H:0``). grbl 1.1 has no Ctrl-Y (a control byte, thrown away from
        its input): still holding, it gets the soft reset (Ctrl-X), which keeps the
        position of axes at rest. Never ``~``: it would resume whatever move is held,
        which nobody here knows. Refused (:class:`ControllerStateError`, saying what to
        do) when the hold does not complete or survives both."""
        name = self.link.name
        self.link.log.note(f"found holding ({state}) at connection, a feed hold this "
                           f"connection did not send: held, it reads no line, so the hold "
                           f"is flushed before $I (^Y, else ^X; never ~)")
        complete = state if state == "Hold:0" else self._hold_state()
        if complete is not None and complete.split(":")[0] in ("Idle", "Alarm"):
            return  # left the hold meanwhile (another program's ~ or reset)
        if complete != "Hold:0":
            raise ControllerStateError(
                f"{name}: the controller is holding ({state}) and its hold did not complete "
                f"(Hold:0) within {self.reply_timeout:g} s: wait until the axes stand, "
                f"then connect again")
        self.link.write(b"\x19", note="^Y (grblHAL's stop: flush the hold, no reset)")
        for _ in range(2):  # grblHAL: Idle at once; twice, should a late report come first
            after = parse_status(self._status_line())[0]
            if after != "Hold":
                self.link.log.note(f"the found hold is flushed by ^Y (grblHAL): {after}")
                return
        self.link.write(b"\x18", note="^X (soft reset: ^Y left it holding, so not grblHAL)")
        self._skip_until_banner()
        # A firmware that keeps control bytes in its line (FluidNC's channel keeps any
        # byte that is not real-time) has the ^Y end here, answered, not before $I.
        try:
            self._command("")
        except ControllerErrorReply:
            pass
        after = parse_status(self._status_line(banner_ok=True))[0]
        if after == "Hold":
            raise ControllerStateError(
                f"{name}: the controller stays holding (Hold) after ^Y and ^X: held, it "
                f"takes no command; reset it at the controller (or power it off and on), "
                f"then connect again")
        self.link.log.note(f"the found hold is flushed by ^X (soft reset): {after}")

    def stop(self):
        """Feed hold (``!``), wait until the hold is complete (``Hold:0``), then flush the
        rest of the move so that no ``~`` can ever resume it.

        grblHAL flushes with its stop command (Ctrl-Y): no reset, so a homed machine
        stays homed and out of Alarm. Other firmwares get a soft reset (Ctrl-X), which
        keeps the position of an axis at rest. A reset while the axes still move would
        lose the position (ALARM:3), so nothing more than the hold goes out unless a
        status report says ``Hold:0``.
        """
        self.hold_pending = False  # the hold this sends is flushed here
        self.link.write(b"!", note="! (feed hold)")
        if self._hold_state() != "Hold:0":
            return True
        if self.firmware.family == "grblHAL":
            self.link.write(b"\x19", note="^Y (stop: flush the held move, no reset)")
            self._wait_stopped()
        else:
            self.link.write(b"\x18", note="^X (soft reset: flush the held move)")
            self._skip_until_banner()
        return True

    def _hold_state(self):
        """Poll ``?`` until the hold is complete: ``"Hold:0"``; ``"Idle"`` or ``"Alarm"``
        (nothing queued to flush; Alarm already flushed it); None when the deadline
        passes or the link fails."""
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
                return None
            state = line[1:].split("|")[0]
            if state == "Hold:0" or state.split(":")[0] in ("Idle", "Alarm"):
                return state
            time.sleep(self.poll_interval)
        return None

    def _wait_stopped(self):
        """After Ctrl-Y: until a status report says Idle (or the deadline passes)."""
        deadline = time.monotonic() + self.reply_timeout
        while time.monotonic() < deadline:
            self.link.write(b"?", note="?")
            try:
                line = self.link.readline(max(0.0, deadline - time.monotonic()))
            except MotionFault:
                return
            if line.startswith("<Idle"):
                return
            time.sleep(self.poll_interval)

    def _skip_until_banner(self):
        deadline = time.monotonic() + self.reply_timeout
        try:
            while not is_banner(self.link.readline(max(0.0, deadline - time.monotonic()))):
                pass
        except MotionFault:
            pass

    def reset(self):
        """Soft reset (Ctrl-X): aborts everything; the controller may then need homing."""
        self.link.write(b"\x18", note="^X (soft reset)")
        return True

    def home_cycle(self, timeout, progress=None):
        """Run ``$H``: polls the state every :data:`HOMING_POLL_S` s (``progress(state, h)``
        and :attr:`on_position` see it); an alarm is raised named (ALARM:9: no switch
        found), and so is a refusal (error 5: homing disabled in ``$22``)."""
        name = self.link.name
        self._complete_hold()
        self.link.send_line("$H")
        start = time.monotonic()
        next_poll = start + HOMING_POLL_S
        while True:
            now = time.monotonic()
            if now - start > timeout:
                raise ControllerTimeout(f"{name}: homing did not end within {timeout:g} s")
            try:
                line = self.link.readline(max(0.05, min(next_poll, start + timeout) - now))
            except ControllerTimeout:
                line = None
            if line == "ok":
                self.status()
                self.link.log.note("homing complete")
                return
            if line is not None and line.startswith("<") and line.endswith(">"):
                state, h = self._report(line)
                if progress is not None:
                    progress(state, h)
                if self.on_position is not None:
                    self.on_position(h)
            elif line is not None:
                if line.startswith("ALARM:"):
                    raise alarm_fault(line, self.firmware.family, " (homing failed)")
                if line.startswith("error:"):
                    code = reply_code(line[6:])
                    raise ControllerErrorReply(code, error_text(code, self.firmware.family), "$H")
                self._other_line(line, " (while homing)")
            if time.monotonic() >= next_poll:
                self.link.write(b"?", note="?")
                next_poll = time.monotonic() + HOMING_POLL_S

    def clear_alarm(self):
        """``$X``; refused, saying why, when the controller requires homing (grblHAL
        answers ``$X`` there with error 46)."""
        if self.homing_required and self.state == "Alarm":
            raise ControllerSetupError(
                f"{self.link.name}: the controller requires homing ($22={self.settings[22]}): "
                f"the alarm clears only by homing; {self.remedies['home']}")
        self._command("$X")
        self.status()
        if self.state != "Alarm":
            self._command("G21 G90")
