"""The dialect-neutral controller interface, its faults, the serial link and the traffic log.

A :class:`Controller` drives the six motors of the robot to absolute
displacements ``h`` (mm from home, link 1 first). Link ``i`` is driven by the
controller axis ``link_axes[i]``; by default link i is on the i-th axis of
``axis_names`` (grbl: ``XYZABC`` or ``XYZUVW``; PI GCS: ``1``..``6``).

Every wait has a timeout. Every problem the controller reports, or fails to
report, raises a :class:`MotionFault`; :meth:`Controller.move_and_wait` then
stops the robot (feed hold / halt) before re-raising, whenever the link is
still alive, and records on the fault whether the stop was sent
(``fault.stop_sent``). Nothing is ever left moving blind.

Every line sent and received goes through a :class:`TrafficLog` with a UTC
timestamp (``>`` sent, ``<`` received, ``#`` a note).

Dialects: :mod:`.grbl` (the default, grbl-1.1-style G-code) and :mod:`.gcs`
(PI GCS) subclass :class:`Controller`; :func:`.dialects.open_controller`
builds one on a pyserial port or URL (``tpsim://`` is registered by the
package's ``__init__``).
"""

import datetime
import sys
import termios
import threading
import time

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError, quoted
from ThreePlanesWorkbench.core.units import LINKS
import serial
from serial.tools import list_ports as lp


# -- faults ----------------------------------------------------------------------------------
class MotionFault(Exception):
    """Something went wrong with the controller or its link; the move did not complete.

    ``stop_sent`` tells whether a stop (feed hold / halt) was sent afterwards.
    """

    kind = "fault"

    def __init__(self, message):
        super().__init__(message)
        self.message = message
        self.stop_sent = False

    def __str__(self):
        if self.stop_sent:
            return f"{self.message}; robot stopped (stop sent to the controller)"
        return self.message


class ControllerErrorReply(MotionFault):
    """The controller refused a command (grbl ``error:N``, GCS ``ERR?`` != 0)."""

    kind = "error"

    def __init__(self, code, text, command=None):
        where = f" to {command!r}" if command else ""
        super().__init__(f"controller replied error {code}{where}: {text}")
        self.code = code


class ControllerAlarm(MotionFault):
    """The controller raised an alarm (grbl ``ALARM:N``, GCS motion error)."""

    kind = "alarm"

    def __init__(self, code, text):
        super().__init__(f"controller alarm {code}: {text}")
        self.code = code


class ControllerTimeout(MotionFault):
    """No (complete) answer within the timeout."""

    kind = "timeout"


class ConnectionLost(MotionFault):
    """The serial link is gone (cable pulled, device closed, controller reset)."""

    kind = "connection"


class GarbledReply(MotionFault):
    """A reply that is not valid for the dialect (noise, wrong baud rate, other device)."""

    kind = "garbled"


class ControllerStateError(MotionFault):
    """The controller is in a state that forbids the request (alarm lock, hold, not at target)."""

    kind = "state"


# -- traffic log -------------------------------------------------------------------------
class TrafficLog:
    """Timestamped log of every line sent (``>``) and received (``<``), and notes (``#``).

    ``target`` is a path (appended to), a text stream, or None (kept in memory only,
    see :attr:`lines`). Each line is flushed at once so that a crash keeps the log.
    """

    def __init__(self, target=None, label=""):
        self.lines = []
        self.label = label
        self._lock = threading.Lock()
        self._own = False
        if isinstance(target, str):
            try:
                self._stream = open(target, "a", encoding="utf-8")
            except OSError as exc:
                raise InputError(f"cannot write the traffic log: {exc.strerror or exc}",
                                 file=target) from None
            self._own = True
        else:
            self._stream = target

    def _write(self, mark, text):
        stamp = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="microseconds")
        line = f"{stamp} {self.label}{mark} {text}"
        with self._lock:
            self.lines.append(line)
            if self._stream is not None:
                self._stream.write(line + "\n")
                self._stream.flush()

    def sent(self, data):
        self._write(">", _printable(data))

    def received(self, data):
        self._write("<", _printable(data))

    def note(self, text):
        self._write("#", text)

    def close(self):
        if self._own and self._stream is not None:
            self._stream.close()
            self._stream = None


def _printable(data):
    if isinstance(data, bytes):
        data = data.decode("latin-1")
    return data.encode("unicode_escape").decode("ascii")


# -- serial link -------------------------------------------------------------------------
def open_serial(port, baudrate=115200, timeout=0.05):
    """Open a device path or any pyserial URL (``socket://``, ``rfc2217://``, ``loop://``,
    ``tpsim://``); raise :class:`ConnectionLost` with the reason when it fails."""
    try:
        return serial.serial_for_url(port, baudrate=baudrate, timeout=timeout,
                                     write_timeout=2.0)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise ConnectionLost(f"{port}: cannot open the port: {exc}") from None


class SerialLink:
    """Line-oriented access to a pyserial port with deadlines and logging.

    ``readline(timeout)`` returns one line without its terminator (CR/LF);
    serial exceptions become :class:`ConnectionLost`; bytes that are not
    printable ASCII become :class:`GarbledReply`.
    """

    def __init__(self, port_object, log=None, name=None):
        self.port = port_object
        self.log = log or TrafficLog()
        self.name = name or getattr(port_object, "port", "?")
        self._buffer = bytearray()
        self.alive = True

    def write(self, data, note=None):
        if isinstance(data, str):
            data = data.encode("ascii")
        self.log.sent(data if note is None else note)
        try:
            self.port.write(data)
            self.port.flush()
        except (serial.SerialException, OSError, termios.error) as exc:
            # pyserial's flush on a pseudo-terminal whose other end has gone raises
            # termios.error (EIO), which is no OSError.
            self.alive = False
            raise ConnectionLost(f"{self.name}: connection lost while sending: {exc}") from None

    def send_line(self, text, terminator="\n"):
        self.write(text + terminator, note=text)

    def readline(self, timeout, keep_space=False):
        """One line (str, no terminator) within ``timeout`` s, else :class:`ControllerTimeout`.

        Empty lines are skipped. Surrounding blanks are stripped unless
        ``keep_space`` (PI GCS marks a continued multi-line answer with a
        trailing space).
        """
        deadline = time.monotonic() + timeout
        while True:
            ends = [k for k in (self._buffer.find(b"\n"), self._buffer.find(b"\r")) if k >= 0]
            if ends:
                k = min(ends)
                raw = bytes(self._buffer[:k])
                del self._buffer[:k + 1]
                if not raw.strip():
                    continue
                self.log.received(raw)
                text = self._decode(raw)
                return text if keep_space else text.strip()
            if time.monotonic() > deadline:
                pending = bytes(self._buffer)
                raise ControllerTimeout(f"{self.name}: no reply within {timeout:g} s"
                                        + (f" (partial: {pending!r})" if pending else ""))
            self._fill()

    def _fill(self):
        try:
            chunk = self.port.read(max(1, self.port.in_waiting or 1))
        except (serial.SerialException, OSError) as exc:
            self.alive = False
            raise ConnectionLost(f"{self.name}: connection lost: {exc}") from None
        self._buffer += chunk

    def _decode(self, raw):
        if any(b < 0x20 and b != 0x09 or b > 0x7E for b in raw):
            raise GarbledReply(f"{self.name}: garbled reply from the controller: {raw!r}")
        return raw.decode("ascii")

    def discard_input(self):
        self._buffer.clear()
        try:
            self.port.reset_input_buffer()
        except (serial.SerialException, OSError):
            self.alive = False

    def close(self):
        try:
            self.port.close()
        except (serial.SerialException, OSError):
            pass


# -- the interface -------------------------------------------------------------------------
class Controller:
    """Dialect-neutral motion controller of the six tracks.

    Subclasses implement :meth:`connect`, :meth:`send_move`, :meth:`wait_idle`,
    :meth:`position`, :meth:`stop`, :meth:`home_cycle`, :meth:`clear_alarm`
    and :meth:`command_lines` (the exact lines of a move, used by dry runs).

    Parameters
    ----------
    link : SerialLink or None
        None only for dry runs (:class:`DryRunController`).
    axis_names : sequence of str
        The controller's axes in the order it reports positions.
    link_axes : sequence of str, optional
        Axis of link 1..6 (default: ``axis_names`` in order).
    reply_timeout : float
        Seconds to wait for any reply.
    poll_interval : float
        Seconds between status polls while moving.

    ``on_position``, when set to a callable, receives the displacements h (6,)
    mm read back at every poll of :meth:`wait_idle`: where the robot is during a
    move (a GUI's readouts). It runs on the thread that waits, and must not raise.
    """

    dialect = None
    default_axes = None
    on_position = None
    #: Axis rates (6,) mm/min the controller caps each link at, when it says (grbl $110-).
    max_rates = None

    def __init__(self, link, axis_names=None, link_axes=None, reply_timeout=2.0,
                 poll_interval=0.05):
        self.link = link
        self.axis_names = list(axis_names or self.default_axes)
        if len(self.axis_names) < LINKS or len(set(self.axis_names)) != len(self.axis_names):
            raise ValueError(f"need {LINKS} distinct axis names, got "
                             f"{quoted(''.join(map(str, self.axis_names)))}")
        self.link_axes = list(link_axes or self.axis_names[:LINKS])
        unknown = [a for a in self.link_axes if a not in self.axis_names]
        if len(self.link_axes) != LINKS or len(set(self.link_axes)) != LINKS or unknown:
            raise ValueError(f"link axes must be {LINKS} distinct names among "
                             f"{''.join(self.axis_names)}, got "
                             f"{quoted(''.join(map(str, self.link_axes)))}")
        self.reply_timeout = float(reply_timeout)
        self.poll_interval = float(poll_interval)
        # index into the controller's reported axes of each link
        self._link_index = [self.axis_names.index(a) for a in self.link_axes]

    @property
    def log(self):
        return self.link.log

    # The controller's axis vector <-> link displacements h (6,).
    def axes_to_links(self, axis_values):
        values = np.asarray(axis_values, dtype=float)
        return values[self._link_index]

    # -- to implement ------------------------------------------------------------------
    def connect(self, allow_alarm=False):
        """Handshake; raise :class:`ControllerStateError` when the controller is locked
        (unless ``allow_alarm``: to home or unlock it)."""
        raise NotImplementedError

    def check_setup(self, stroke=None, moving=True):
        """Refuse, before any move, a controller set up so that moves would be wrong
        (grbl: :meth:`~.grbl.GrblController.check_setup`); ``stroke`` (6, 2) mm."""

    def command_lines(self, h, feed):
        """The lines a move to ``h`` (mm) at ``feed`` (mm/min) sends, in order."""
        raise NotImplementedError

    def send_move(self, h, feed):
        """Send an absolute move of all six links; return once the controller accepted it."""
        raise NotImplementedError

    def wait_idle(self, target, timeout):
        """Wait until the motion ended at ``target``; return the read-back h (6,)."""
        raise NotImplementedError

    def position(self):
        """Current motor displacements h (6,), mm."""
        raise NotImplementedError

    def stop(self):
        """Stop any motion at once (feed hold / halt). Return True when it was sent."""
        raise NotImplementedError

    def home_cycle(self, timeout, progress=None):
        """Run the controller's own referencing cycle (grbl ``$H``, GCS ``FRF``);
        ``progress(state, h)`` is told how it goes (as often as the dialect can)."""
        raise NotImplementedError

    def clear_alarm(self):
        """Unlock after an alarm (grbl ``$X``, GCS ``ERR?`` read-out)."""
        raise NotImplementedError

    # -- common ------------------------------------------------------------------------
    def move_and_wait(self, h, feed, timeout):
        """Move to ``h`` and wait until idle there; return the read-back h (6,).

        On any :class:`MotionFault` the robot is stopped (when the link is alive)
        and the fault re-raised with ``stop_sent`` set accordingly.
        """
        h = np.asarray(h, dtype=float).reshape(LINKS)
        try:
            self.send_move(h, feed)
            return self.wait_idle(h, timeout)
        except MotionFault as fault:
            fault.stop_sent = self.safe_stop(str(fault.message))
            raise
        except KeyboardInterrupt as interrupt:
            # Ctrl-C, SIGTERM or SIGHUP (core.errors.Interrupted) or a GUI thread interrupt
            # while the axes may move: stop them first, and say so to whoever catches it.
            interrupt.stop_sent = self.safe_stop(str(interrupt) or "interrupted by the user")
            raise

    def safe_stop(self, reason):
        """Try to stop; never raise. Return True when a stop went out on a live link."""
        if self.link is None:
            return False
        if not self.link.alive:
            self.link.log.note(f"cannot stop, the link is down ({reason})")
            return False
        self.link.log.note(f"stopping after: {reason}")
        try:
            return bool(self.stop())
        except MotionFault:
            return False

    def close(self):
        if self.link is not None:
            self.link.close()


def move_timeout(h_from, h_to, feed, margin=5.0, factor=2.0, max_rates=None):
    """A generous deadline (s) for a move: ``factor`` x the nominal time at ``feed`` + margin.

    The nominal time is the Euclidean length of the joint-space move at ``feed``
    (mm/min), which is how grbl interpolates all axes of one G1 line, or longer
    when an axis would exceed its maximum rate ``max_rates`` (6,) mm/min (the
    controller then slows the whole move down).
    """
    delta = np.abs(np.asarray(h_to, float) - np.asarray(h_from, float))
    nominal = float(np.linalg.norm(delta)) / (feed / 60.0)
    if max_rates is not None:
        nominal = max(nominal, float(np.max(delta / (np.asarray(max_rates, float) / 60.0))))
    return factor * nominal + margin


class DryRunController(Controller):
    """Sends nothing: prints the lines a real controller of ``dialect`` would receive."""

    def __init__(self, dialect_class, out=None, **kwargs):
        self._real = dialect_class(None, **kwargs)
        self.dialect = self._real.dialect
        super().__init__(None, axis_names=self._real.axis_names,
                         link_axes=self._real.link_axes)
        self.out = out or sys.stdout
        self._h = np.zeros(LINKS)

    def _say(self, text):
        print(f"would send: {text}", file=self.out)

    def connect(self, allow_alarm=False):
        for line in self._real.connect_lines():
            self._say(line)

    def command_lines(self, h, feed):
        return self._real.command_lines(h, feed)

    def send_move(self, h, feed):
        for line in self.command_lines(h, feed):
            self._say(line)

    def wait_idle(self, target, timeout):
        self._say(f"(poll until idle, at most {timeout:.1f} s)")
        self._h = np.asarray(target, dtype=float).copy()
        return self._h.copy()

    def position(self):
        return self._h.copy()

    def stop(self):
        return False

    def home_cycle(self, timeout, progress=None):
        for line in self._real.home_lines():
            self._say(line)
        self._h = np.zeros(LINKS)

    def clear_alarm(self):
        self._say(self._real.clear_alarm_line())

    def close(self):
        pass


def list_ports():
    """``[(device, description, hwid)]`` of the serial ports pyserial finds."""
    return [(p.device, p.description, p.hwid) for p in sorted(lp.comports())]
