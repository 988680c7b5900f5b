"""pyserial port ``tpsim://[NAME][?option=value&...]``: the controller simulator in-process.

Options are those of :class:`~ThreePlanesWorkbench.motion.simulator.ControllerSimulator`:
``dialect``, ``faults``, ``time_factor``, ``limits=LO:HI``, ``axes``, ``max_feed``.
With a NAME the simulator is shared by every open of that name
(:func:`~ThreePlanesWorkbench.motion.simulator.named`); its options apply when
it is first created. A simulated dropped connection makes reads and writes
raise ``SerialException`` like a vanished device; re-opening the URL then
reconnects (the controller restarted, position kept).
"""

import time
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from ThreePlanesWorkbench.motion import simulator as _sim

#: How long read() sleeps between looks at the simulator (s).
READ_POLL = 0.001


def simulator_options(url):
    """``(name, options dict)`` from a ``tpsim://`` URL; ValueError when malformed."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() != "tpsim":
        raise ValueError(f"not a tpsim:// URL: {url!r}")
    name = (parts.netloc + parts.path).strip("/") or None
    options = {}
    for key, values in urllib.parse.parse_qs(parts.query, keep_blank_values=True).items():
        value = values[-1]
        if key == "dialect":
            options["dialect"] = value
        elif key == "faults":
            _sim.parse_faults(value)
            options["faults"] = value
        elif key == "time_factor":
            options["time_factor"] = float(value)
        elif key == "limits":
            lo, hi = (float(v) for v in value.split(":"))
            options["limits"] = (lo, hi)
        elif key == "axes":
            options["axes"] = value
        elif key == "max_feed":
            options["max_feed"] = float(value)
        elif key == "homing":
            options["homing"] = value not in ("", "0")
        else:
            raise ValueError(f"unknown tpsim option {key!r}")
    return name, options


class Serial(SerialBase):
    """A pyserial port whose other end is a
    :class:`~ThreePlanesWorkbench.motion.simulator.ControllerSimulator`."""

    def open(self):
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        if self.is_open:
            raise SerialException("Port is already open.")
        try:
            name, options = simulator_options(self._port)
        except ValueError as exc:
            raise SerialException(f"bad tpsim URL {self._port!r}: {exc}") from None
        if name:
            self.simulator = _sim.named(name, **options)
            self.simulator.reconnect()
        else:
            self.simulator = _sim.ControllerSimulator(**options)
        self._input = bytearray()
        self.is_open = True

    def close(self):
        self.is_open = False

    def _reconfigure_port(self):
        pass

    def _check(self):
        if not self.is_open:
            raise PortNotOpenError()
        if self.simulator.dropped:
            raise SerialException("device disconnected (simulated dropped connection)")

    def _pull(self):
        self._input += self.simulator.poll()

    @property
    def in_waiting(self):
        self._check()
        self._pull()
        return len(self._input)

    def read(self, size=1):
        self._check()
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        while True:
            self._pull()
            if len(self._input) >= size or (deadline is not None and
                                            time.monotonic() >= deadline):
                break
            self._check()
            time.sleep(READ_POLL)
        data = bytes(self._input[:size])
        del self._input[:size]
        if not data:
            self._check()
        return data

    def write(self, data):
        self._check()
        data = bytes(data)
        self.simulator.receive(data)
        return len(data)

    def reset_input_buffer(self):
        self._check()
        self._pull()
        self._input.clear()

    def reset_output_buffer(self):
        self._check()

    def flush(self):
        self._check()
