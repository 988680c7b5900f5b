"""A six-axis controller simulator speaking grbl 1.1 or PI GCS, for tests and rehearsals.

:class:`ControllerSimulator` is the controller: bytes in (:meth:`receive`),
bytes out (:meth:`poll`). It simulates motion time (straight joint-space
segments at the commanded feed, scaled by ``time_factor`` so that tests run
fast), position reports, soft limits, feed hold, reset, homing and injected
faults. Two transports make it reachable like real hardware:

- :class:`PtyServer`: a real pseudo-terminal (``pty.openpty()``) served by a
  thread; ``server.path`` (``/dev/pts/N``) is a device any program can open.
  ``python3 -m ThreePlanesWorkbench robot simulator`` serves one from the shell.
- the pyserial URL scheme ``tpsim://[NAME][?options]`` (see
  :mod:`ThreePlanesWorkbench.motion.urlhandler.protocol_tpsim`): an
  in-process port. With a NAME, every open of that URL reaches the same
  simulator (:func:`named`), so a test can inspect it, and a program can
  re-open it after a simulated dropped connection or silence (the re-open
  restarts the controller: :meth:`ControllerSimulator.reconnect`).

URL / constructor options: ``dialect=grbl|gcs``, ``faults=SPEC``,
``time_factor=F`` (simulated seconds per real second is 1/F), ``limits=LO:HI``
(soft limits, mm, every axis), ``axes=XYZABC`` (grbl letters),
``max_feed=MM_PER_MIN``, ``homing=1`` (grbl: lists ``$22=1``, a controller that homes,
whose machine zero is not the robot's h = 0).

Faults, ``SPEC`` = comma-separated ``KIND@N`` (N = the 1-based index of the
move command, G1/G0 line or MOV, that triggers it):

- ``error@N[:CODE]``: the move is refused (grbl ``error:33``, GCS error 5);
- ``alarm@N``: half-way through the move the controller stops and raises an
  alarm (grbl ``ALARM:1`` hard limit, GCS motion error -1024);
- ``drop@N``: half-way through the move the connection drops; the controller,
  losing its host, stops (like a grbl board reset by the USB link);
- ``silence@N``: from that move on the controller answers nothing, but it
  still obeys real-time stops (``!``, Ctrl-X, ``HLT``);
- ``garble@N``: the answer to that move is line noise (the move runs).
"""

import os
import pty
import re
import select
import threading
import time
import tty

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS

FAULT_KINDS = ("error", "alarm", "drop", "silence", "garble")
GRBL_BANNER = b"\r\nGrbl 1.1h ['$' for help]\r\n"
GCS_IDENTITY = "ThreePlanes,simulated GCS controller,0,1.0"
#: Fraction of a move at which a mid-move fault (alarm, drop) strikes.
FAULT_FRACTION = 0.5
GARBAGE = b"\xf0k\x8a\x13\xfe\r\n"
_WORD = re.compile(r"([A-Z$])\s*([-+]?(?:\d+\.?\d*|\.\d+))")


def parse_faults(spec):
    """``"alarm@3,error@5:20"`` -> ``{3: ("alarm", None), 5: ("error", 20)}``."""
    faults = {}
    for part in (spec or "").split(","):
        part = part.strip()
        if not part:
            continue
        m = re.fullmatch(r"([a-z]+)@(\d+)(?::(-?\d+))?", part)
        if not m or m.group(1) not in FAULT_KINDS:
            raise ValueError(f"fault {part!r} is not KIND@N[:CODE] with KIND one of "
                             f"{', '.join(FAULT_KINDS)}")
        faults[int(m.group(2))] = (m.group(1), None if m.group(3) is None else int(m.group(3)))
    return faults


class ControllerSimulator:
    """The simulated controller (thread-safe; every public method takes the lock).

    Attributes for tests: :attr:`received` (every line and real-time byte
    received, in order), :attr:`moves` (move commands accepted), :attr:`dropped`,
    :attr:`silent`, :meth:`is_moving`, :meth:`position` (axis order).
    """

    def __init__(self, dialect="grbl", faults="", time_factor=1.0, limits=(-40.0, 40.0),
                 axes=None, max_feed=6000.0, homing=False, clock=time.monotonic):
        if dialect not in ("grbl", "gcs"):
            raise ValueError(f"unknown dialect {dialect!r} (grbl or gcs)")
        self.dialect = dialect
        self.faults = parse_faults(faults) if isinstance(faults, str) else dict(faults)
        self.time_factor = float(time_factor)
        self.limits = np.broadcast_to(np.asarray(limits, dtype=float), (LINKS, 2)).copy()
        default_axes = "XYZABC" if dialect == "grbl" else "123456"
        self.axes = list(axes or default_axes)
        self.max_feed = float(max_feed)
        self.homing = bool(homing)
        self.clock = clock
        self._lock = threading.RLock()
        self.received = []
        self.moves = 0
        self.dropped = False
        self.silent = False
        self._out = bytearray()
        self._line = bytearray()
        self._p0 = np.zeros(LINKS)
        self._p1 = np.zeros(LINKS)
        self._t0 = 0.0
        self._duration = 0.0
        self._state = "Idle"       # grbl state names; GCS maps them
        self._pending = None       # (kind, time) of a mid-move fault
        self._reply_on_arrival = None  # grbl $H answers ok when homing ends
        self._feed = None
        self._absolute = True
        self._gcs_error = 0
        self._gcs_velocity = np.full(LINKS, 10.0)
        self._garble_next = False
        self._motion_mode = 0          # grbl starts in G0
        self._hold_target = None
        self._hold_remaining = 0.0
        # grbl lines that came during a hold: unread until ~ resumes or Ctrl-X drops them
        self._held_lines = []

    # -- motion model -----------------------------------------------------------------
    def _now_position(self, now):
        if self._duration <= 0:
            return self._p1.copy()
        frac = min(1.0, max(0.0, (now - self._t0) / self._duration))
        return self._p0 + (self._p1 - self._p0) * frac

    def _freeze(self, position):
        self._p0 = self._p1 = np.array(position, dtype=float)
        self._duration = 0.0

    def _start_move(self, target, duration):
        now = self.clock()
        self._p0 = self._now_position(now)
        self._p1 = np.array(target, dtype=float)
        self._t0 = now
        self._duration = max(0.0, duration) * self.time_factor
        self._state = "Run" if self._duration > 0 else "Idle"

    def _advance(self):
        """Let simulated time pass: end moves, fire mid-move faults."""
        now = self.clock()
        if self._pending is not None:
            kind, when = self._pending
            if now >= when:
                self._pending = None
                self._freeze(self._p0 + (self._p1 - self._p0) * FAULT_FRACTION)
                if kind == "alarm":
                    self._state = "Alarm"
                    if self.dialect == "grbl":
                        self._emit(b"ALARM:1\r\n")
                    else:
                        self._gcs_error = -1024
                elif kind == "drop":
                    self._state = "Idle"
                    self.dropped = True
        if self._state in ("Run", "Home") and now >= self._t0 + self._duration:
            self._freeze(self._p1)
            if self._state == "Home" and self._reply_on_arrival:
                self._emit(self._reply_on_arrival)
                self._reply_on_arrival = None
            self._state = "Idle"

    def _emit(self, data):
        if not self.silent and not self.dropped:
            self._out += data

    def _check_fault(self):
        """Count a move command; return its injected fault (kind, code) or None."""
        self.moves += 1
        fault = self.faults.get(self.moves)
        if fault and fault[0] == "silence":
            self.silent = True
        return fault

    def _arm_mid_move(self, fault):
        if fault and fault[0] in ("alarm", "drop"):
            if self._duration <= 0:
                self._duration = 1e-9
            self._pending = (fault[0], self._t0 + FAULT_FRACTION * self._duration)

    # -- public ------------------------------------------------------------------------
    def position(self):
        """Current axis positions (6,), mm, in the controller's axis order."""
        with self._lock:
            self._advance()
            return self._now_position(self.clock())

    def is_moving(self):
        with self._lock:
            self._advance()
            return self._state in ("Run", "Home")

    @property
    def state(self):
        with self._lock:
            self._advance()
            return self._state

    def receive(self, data):
        """Bytes from the host."""
        with self._lock:
            if self.dropped:
                return
            self._advance()
            for b in data:
                ch = bytes([b])
                if self.dialect == "grbl" and ch in (b"?", b"!", b"~", b"\x18"):
                    self.received.append(ch.decode("latin-1"))
                    self._grbl_realtime(ch)
                elif self.dialect == "gcs" and ch == b"\x18":
                    self.received.append("#24")
                    self._gcs_halt()
                elif self.dialect == "grbl" and b < 0x20 and ch not in (b"\n", b"\r"):
                    # grbl 1.1 throws control bytes away from its lines (Ctrl-Y, grblHAL's
                    # stop, is one to it); kept in received for the tests to see
                    self.received.append(ch.decode("latin-1"))
                elif ch in (b"\n", b"\r"):
                    line = self._line.decode("latin-1").strip()
                    self._line.clear()
                    if line or self.dialect == "grbl" and ch == b"\n":
                        self.received.append(line)
                        if self.dialect == "grbl" and self._state == "Hold":
                            self._held_lines.append(line)
                        elif self.dialect == "grbl":
                            self._grbl_line(line)
                        else:
                            self._gcs_line(line)
                else:
                    self._line += ch

    def poll(self):
        """Bytes for the host (time-driven events included); empty when none."""
        with self._lock:
            self._advance()
            out = bytes(self._out)
            self._out.clear()
            return out

    def reconnect(self):
        """A new connection after a drop or a silent controller: the host restarted the
        controller (power cycle / reset), so motion and holds are cleared, position kept."""
        with self._lock:
            if self.dropped or self.silent:
                self.dropped = False
                self.silent = False
                self._pending = None
                self._freeze(self._now_position(self.clock()))
                self._state = "Idle"
                self._hold_target = None
                self._held_lines.clear()
                self._out.clear()
                self._line.clear()
                if self.dialect == "grbl":
                    self._emit(GRBL_BANNER)

    # -- grbl ------------------------------------------------------------------------------
    def _grbl_status(self):
        pos = self._now_position(self.clock())
        state = {"Hold": "Hold:0"}.get(self._state, self._state)
        feed = 0 if self._state != "Run" else int(self._feed or 0)
        mpos = ",".join(f"{v:.3f}" for v in pos)
        return f"<{state}|MPos:{mpos}|FS:{feed},0>\r\n".encode()

    def _grbl_settings(self):
        """``$$`` as grbl 1.1 lists the settings a session reads: machine positions in mm,
        homing enabled only when asked (``homing``), no homing lock, 1000 steps/mm (its positions are continuous), its feed cap and
        the span of its soft limits as travel."""
        travel = self.limits[:, 1] - self.limits[:, 0]
        lines = ["$10=1", "$13=0", "$20=0", f"$22={int(self.homing)}"]
        lines += [f"${100 + k}=1000.000" for k in range(LINKS)]
        lines += [f"${110 + k}={self.max_feed:.3f}" for k in range(LINKS)]
        lines += [f"${130 + k}={travel[k]:.3f}" for k in range(LINKS)]
        return ("\r\n".join(lines) + "\r\nok\r\n").encode()

    def _grbl_realtime(self, ch):
        """``?`` status, ``!`` feed hold, ``~`` cycle start, Ctrl-X soft reset, as grbl 1.1
        and grblHAL do (measured on grblHAL's firmware): a hold from Idle is a hold too
        (``Hold:0`` at once, nothing to resume); while held, lines are not read (no
        ``ok``) until ``~`` resumes and reads them or Ctrl-X drops them."""
        if ch == b"?":
            self._emit(self._grbl_status())
        elif ch == b"!":
            if self._state in ("Run", "Home"):
                now = self.clock()
                self._hold_target = self._p1.copy()
                self._hold_remaining = max(0.0, self._t0 + self._duration - now)
                self._pending = None
                self._freeze(self._now_position(now))
                self._state = "Hold"
            elif self._state == "Idle":
                self._hold_target = None
                self._state = "Hold"
        elif ch == b"~":
            if self._state == "Hold":
                target, self._hold_target = self._hold_target, None
                self._state = "Idle"
                if target is not None:
                    self._start_move(target,
                                     self._hold_remaining / max(self.time_factor, 1e-12))
                held, self._held_lines = self._held_lines, []
                for line in held:
                    self._grbl_line(line)
        elif ch == b"\x18":
            moving = self._state in ("Run", "Home")
            self._pending = None
            self._freeze(self._now_position(self.clock()))
            self._state = "Alarm" if moving else "Idle"
            self._hold_target = None
            self._held_lines.clear()
            self._line.clear()
            self._emit(GRBL_BANNER)
            if moving:
                self._emit(b"ALARM:3\r\n")

    def _grbl_line(self, line):
        upper = line.upper().replace(" ", "")
        if upper == "":
            self._emit(b"ok\r\n")
            return
        if upper.startswith("$"):
            if upper == "$X":
                if self._state == "Alarm":
                    self._state = "Idle"
                self._emit(b"[MSG:Caution: Unlocked]\r\nok\r\n")
            elif upper == "$H":
                distance = float(np.linalg.norm(self._now_position(self.clock())))
                self._start_move(np.zeros(LINKS), distance / (self.max_feed / 60.0))
                if self._state == "Run":
                    self._state = "Home"
                    self._reply_on_arrival = b"ok\r\n"
                else:
                    self._state = "Idle"
                    self._emit(b"ok\r\n")
            elif upper == "$I":
                self._emit(b"[VER:1.1h.20190825:ThreePlanes simulator]\r\nok\r\n")
            elif upper == "$$":
                self._emit(self._grbl_settings())
            else:
                self._emit(b"error:3\r\n")
            return
        words = _WORD.findall(upper)
        if "".join(a + b for a, b in words) != upper:
            self._emit(b"error:1\r\n")
            return
        if self._state == "Alarm":
            self._emit(b"error:9\r\n")
            return
        targets = {}
        motion = None
        for letter, value in words:
            number = float(value)
            if letter == "G":
                code = int(number) if number == int(number) else number
                if code in (0, 1):
                    motion = code
                elif code == 90:
                    self._absolute = True
                elif code == 91:
                    self._absolute = False
                elif code in (21, 53, 94):
                    pass  # mm, machine coordinates (its only ones), feed per minute
                else:
                    self._emit(b"error:20\r\n")
                    return
            elif letter == "F":
                self._feed = min(number, self.max_feed)
            elif letter in self.axes:
                targets[self.axes.index(letter)] = number
            elif letter == "N":
                pass
            else:
                self._emit(b"error:20\r\n")
                return
        if not targets:
            self._emit(b"ok\r\n")
            return
        if motion is None:
            motion = self._motion_mode
        self._motion_mode = motion
        if motion == 1 and not self._feed:
            self._emit(b"error:22\r\n")
            return
        fault = self._check_fault()
        if fault and fault[0] == "error":
            self._emit(f"error:{fault[1] if fault[1] is not None else 33}\r\n".encode())
            return
        # A line arriving during a move replaces it from where the axes are (the
        # drivers here always wait for Idle first).
        start = self._now_position(self.clock())
        target = start.copy()
        for k, v in targets.items():
            target[k] = v if self._absolute else start[k] + v
        if np.any(target < self.limits[:, 0] - 1e-9) or np.any(target > self.limits[:, 1] + 1e-9):
            self._state = "Alarm"
            self._emit(b"ALARM:2\r\n")
            return
        feed = self.max_feed if motion == 0 else self._feed
        self._start_move(target, float(np.linalg.norm(target - start)) / (feed / 60.0))
        self._arm_mid_move(fault)
        if fault and fault[0] == "garble":
            self._out += GARBAGE
        else:
            self._emit(b"ok\r\n")

    # -- PI GCS -----------------------------------------------------------------------------
    def _gcs_reply(self, lines):
        if self._garble_next:
            self._garble_next = False
            self._out += GARBAGE
            return
        text = " \n".join(lines) + "\n"
        self._emit(text.encode())

    def _gcs_halt(self):
        if self._state in ("Run", "Home"):
            self._pending = None
            self._freeze(self._now_position(self.clock()))
            self._state = "Idle"
            self._gcs_error = 10

    def _gcs_pairs(self, args):
        if len(args) % 2:
            raise ValueError("odd argument count")
        pairs = {}
        for axis, value in zip(args[0::2], args[1::2]):
            if axis not in self.axes:
                raise KeyError(axis)
            pairs[self.axes.index(axis)] = float(value)
        return pairs

    def _gcs_line(self, line):
        parts = line.split()
        command, args = parts[0].upper(), parts[1:]
        if command == "*IDN?":
            self._gcs_reply([GCS_IDENTITY])
        elif command == "ERR?":
            code, self._gcs_error = self._gcs_error, 0
            self._gcs_reply([str(code)])
        elif command == "POS?":
            pos = self._now_position(self.clock())
            self._gcs_reply([f"{a}={v:.4f}" for a, v in zip(self.axes, pos)])
        elif command == "ONT?":
            on = "0" if self._state in ("Run", "Home") else "1"
            self._gcs_reply([f"{a}={on}" for a in self.axes])
        elif command in ("HLT", "STP"):
            self._gcs_halt()
        elif command == "SVO":
            pass
        elif command in ("VEL", "MOV", "MVR"):
            try:
                pairs = self._gcs_pairs(args)
            except KeyError:
                self._gcs_error = 15
                return
            except ValueError:
                self._gcs_error = 1
                return
            if command == "VEL":
                for k, v in pairs.items():
                    if v <= 0:
                        self._gcs_error = 1
                        return
                    self._gcs_velocity[k] = v
                return
            if self._state == "Alarm":
                self._gcs_error = 5
                return
            fault = self._check_fault()
            if fault and fault[0] == "error":
                self._gcs_error = fault[1] if fault[1] is not None else 5
                return
            start = self._now_position(self.clock())
            target = start.copy()
            for k, v in pairs.items():
                target[k] = v if command == "MOV" else start[k] + v
            if np.any(target < self.limits[:, 0] - 1e-9) or \
                    np.any(target > self.limits[:, 1] + 1e-9):
                self._gcs_error = 7
                return
            duration = float(np.max(np.abs(target - start) / self._gcs_velocity))
            self._start_move(target, duration)
            self._arm_mid_move(fault)
            if fault and fault[0] == "garble":
                self._garble_next = True
        elif command == "FRF":
            if self._state == "Alarm":
                self._state = "Idle"
            start = self._now_position(self.clock())
            self._start_move(np.zeros(LINKS), float(np.max(np.abs(start))) / 10.0)
        else:
            self._gcs_error = 2


# -- named simulators for the URL scheme --------------------------------------------------
_NAMED = {}
_NAMED_LOCK = threading.Lock()


def named(name, **options):
    """The simulator registered as ``name``, created with ``options`` on first use."""
    with _NAMED_LOCK:
        if name not in _NAMED:
            _NAMED[name] = ControllerSimulator(**options)
        return _NAMED[name]


def forget(name):
    """Drop the named simulator (the next open of its URL creates a fresh one)."""
    with _NAMED_LOCK:
        _NAMED.pop(name, None)


# -- pseudo-terminal transport -------------------------------------------------------------
class PtyServer:
    """Serve a :class:`ControllerSimulator` on a real pseudo-terminal.

    ``with PtyServer(sim) as server: open(server.path)``. A simulated dropped
    connection closes the master side: the client's next read or write fails
    as with a pulled USB cable.
    """

    def __init__(self, simulator, interval=0.002):
        self.simulator = simulator
        self.interval = interval
        self._master, self._slave = pty.openpty()
        tty.setraw(self._slave)
        self.path = os.ttyname(self._slave)
        self._running = False
        self._thread = None

    def start(self):
        self._running = True
        self._thread = threading.Thread(target=self._serve, name="tp-pty-sim", daemon=True)
        self._thread.start()
        return self

    def _serve(self):
        master = self._master
        try:
            while self._running:
                ready, _, _ = select.select([master], [], [], self.interval)
                if ready:
                    try:
                        data = os.read(master, 4096)
                    except OSError:
                        data = b""
                    if data:
                        self.simulator.receive(data)
                out = self.simulator.poll()
                if out:
                    os.write(master, out)
                if self.simulator.dropped:
                    break
        finally:
            self._close_master()

    def _close_master(self):
        if self._master is not None:
            try:
                os.close(self._master)
            except OSError:
                pass
            self._master = None

    def stop(self):
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._close_master()
        if self._slave is not None:
            os.close(self._slave)
            self._slave = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
