"""The serial link to a controller, with deadlines, and the timestamped traffic log.

:class:`SerialLink` reads and writes lines on a pyserial port (a device path
or any pyserial URL, :func:`open_serial`); :func:`list_ports` lists the ports
pyserial finds. Every line sent and received goes through a :class:`TrafficLog`
with a UTC timestamp (``>`` sent, ``<`` received, ``#`` a note); the I++ DME
client logs its TCP lines to one too.
"""

import datetime
import termios
import threading
import time

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion.faults import ConnectionLost, ControllerTimeout, GarbledReply
import serial
from serial.tools import list_ports as lp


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


def list_ports():
    """``[(device, description, hwid)]`` of the serial ports pyserial finds."""
    return [(p.device, p.description, p.hwid) for p in sorted(lp.comports())]
