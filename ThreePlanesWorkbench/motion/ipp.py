"""The I++ DME 1.4 client of a live CMM over TCP: its session, machine state and probing.

Protocol (I++ DME 1.4.3; facts in shared/docs/cmm-and-motion-notes.md). Every
client line carries a tag, ``00180 PtMeas(X(75.0), Y(50.0), Z(40.0), IJK(-1,0,0))``;
the server answers with lines of the same tag: ``&`` (acknowledged), ``#``
data lines, ``!`` an error ``Error(severity, code, "cause", "text")`` and
``%`` (done). Lines with an ``E`` tag (``E0000 ...``) are events: key
presses, move reports, errors not tied to a command; they may come between
any two lines. An error of severity 2 or more leaves the server answering
every command with 0514 "Use ClearAllErrors to continue" until
``ClearAllErrors()``. The answers are read by :mod:`.ipp_response`.

:class:`IppClient` keeps a session: ``open()`` connects and sends
``StartSession()`` (a server holding an error is cleared only when the
caller's ``confirm_clear`` agrees), ``close()`` sends ``EndSession()``;
``prepare()`` checks ``IsHomed()`` (``Home()`` only when allowed), chooses or
queries the active tool (name and radius) and asks ``OnPtMeasReport(X(),
Y(), Z(), IJK(), ER())``; :meth:`IppClient.pt_meas` returns the probe
centre, the reported direction and the effective radius (a
:class:`~.probe_touch.Touch`). A refusal, an event error, a timeout or a
dropped connection raises :class:`~.faults.CmmError` (an
:class:`~ThreePlanesWorkbench.core.errors.InputError`, so a session pauses on it)
and, for the last two, closes the connection so that the next
:meth:`IppClient.open` starts afresh.
"""

import socket

import numpy as np

from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.ipp_response import (Named, ResponseSyntaxError, named_values,
                                                      parse_response)
from ThreePlanesWorkbench.motion.probe_touch import touch_of
from ThreePlanesWorkbench.motion.serial_link import TrafficLog

DEFAULT_PORT = 1294
#: Seconds to wait for Home(): a homing cycle takes minutes on a big machine.
HOME_TIMEOUT = 600.0
#: Seconds to wait for the server's ``%`` to ``AbortE()`` (a fast command: at once).
ABORT_TIMEOUT = 5.0
#: Error codes the client reacts to (I++ DME 1.4 error table).
USE_CLEAR_ALL_ERRORS = "0514"
EMERGENCY_STOP = "0500"
#: The refusals that say a server does not know a query (0501 "Unsupported command",
#: 0510 "Bad property"): nothing moved, nothing is wrong with the machine.
NOT_SUPPORTED = frozenset({"0501", "0510"})


def _fmt(v):
    """A coordinate on the wire: mm to the nanometre."""
    return f"{float(v):.6f}"


class IppClient:
    """A synchronous I++ DME client: one command at a time, every line logged.

    Parameters
    ----------
    host, port : str, int
    timeout : float
        Seconds to wait for each line of an answer (a PtMeas takes seconds).
    log : TrafficLog, optional
    confirm_clear : callable or None
        ``confirm_clear(text) -> bool``: asked before ``ClearAllErrors()`` when the
        server holds an error (``text`` says which); None refuses to clear.
    """

    def __init__(self, host, port=DEFAULT_PORT, timeout=60.0, log=None, confirm_clear=None):
        self.host, self.port = host, int(port)
        self.name = f"ipp://{host}:{self.port}"
        self.log = log or TrafficLog(label="cmm ")
        self.timeout = timeout
        self.confirm_clear = confirm_clear
        self.sock = None
        self.in_session = False
        #: The last error of severity >= 2 the server reported (it refuses until cleared).
        self.held_error = None
        self.tool_name = None
        self.tool_radius = None
        self.homed = None
        self.reports_er = False
        self._buffer = b""
        self._tag = 0
        self._event_tag = 0

    # -- connection ---------------------------------------------------------------------
    @property
    def connected(self):
        return self.sock is not None

    def _connect(self):
        try:
            self.sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
        except OSError as exc:
            self.sock = None
            raise CmmError(f"cannot connect to the CMM: {exc}", file=self.name,
                           kind="dropped") from None
        self.sock.settimeout(self.timeout)
        # small request/answer exchanges: send each command at once
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._buffer = b""
        self.in_session = False
        self.log.note(f"connected to {self.name}")

    def _drop(self):
        """Forget the connection (after a timeout or a loss, its state is unknown)."""
        if self.sock is not None:
            try:
                self.sock.close()
            except OSError:
                pass
        self.sock = None
        self.in_session = False

    def open(self):
        """Connect (if not connected) and start a session. A server that holds an error
        (0514 to StartSession) is cleared when ``confirm_clear`` agrees, else CmmError."""
        if self.sock is None:
            self._connect()
        if self.in_session:
            return
        try:
            self.command("StartSession()")
        except CmmError as exc:
            if exc.error is None or exc.error.code != USE_CLEAR_ALL_ERRORS:
                raise
            self.clear_errors()
            self.command("StartSession()")
        self.in_session = True

    def clear_errors(self):
        """``ClearAllErrors()`` once ``confirm_clear`` agrees; CmmError when it does not."""
        what = (f"the CMM holds an error ({self.held_error})" if self.held_error else
                "the CMM holds an error")
        if self.confirm_clear is None or not self.confirm_clear(
                f"{what}: check the machine and the part; clear it with ClearAllErrors() "
                f"and go on?"):
            raise CmmError(f"{what} and answers every command with 'Use ClearAllErrors to "
                           f"continue': check the machine, then resume and confirm clearing "
                           f"it (robot session resume --clear-errors)", file=self.name,
                           kind="state", error=self.held_error)
        self.log.note("the operator confirmed ClearAllErrors()")
        self.command("ClearAllErrors()")
        self.held_error = None

    def close(self):
        """``EndSession()`` when a session is open (errors ignored), then disconnect."""
        if self.sock is not None and self.in_session:
            try:
                self.command("EndSession()")
            except CmmError:
                pass
        self._drop()

    # -- lines ---------------------------------------------------------------------------
    def _readline(self, timeout):
        self.sock.settimeout(timeout)
        while b"\n" not in self._buffer:
            try:
                chunk = self.sock.recv(4096)
            except socket.timeout:
                self._drop()
                raise CmmError(f"no answer from the CMM within {timeout:g} s", file=self.name,
                               kind="timeout") from None
            except OSError as exc:
                self._drop()
                raise CmmError(f"connection to the CMM lost: {exc}", file=self.name,
                               kind="dropped") from None
            if not chunk:
                self._drop()
                raise CmmError("the CMM closed the connection", file=self.name, kind="dropped")
            self._buffer += chunk
        line, _, self._buffer = self._buffer.partition(b"\n")
        text = line.decode("ascii", "replace").strip()
        self.log.received(text)
        return text

    def _event(self, response):
        """Log an event; an event error of severity >= 2 (emergency stop) stops."""
        if response.kind != "!":
            self.log.note(f"event {response.tag}: {response.line[len(response.tag):].strip()}")
            return
        error = response.error
        self.log.note(f"event error {response.tag}: {error}")
        if error.severity >= 2:
            self.held_error = error
            raise CmmError(f"the CMM reported {error.text!r} ({error.code}, severity "
                           f"{error.severity}) by itself", file=self.name, kind="event",
                           error=error)

    def command(self, text, timeout=None):
        """Send one command; return the parsed data of its ``#`` lines (lists of values)."""
        if self.sock is None:
            raise CmmError("not connected to the CMM", file=self.name, kind="dropped")
        timeout = self.timeout if timeout is None else timeout
        self._tag = self._tag % 99999 + 1
        tag = f"{self._tag:05d}"
        line = f"{tag} {text}"
        self.log.sent(line)
        try:
            self.sock.sendall((line + "\r\n").encode("ascii"))
        except OSError as exc:
            self._drop()
            raise CmmError(f"connection to the CMM lost: {exc}", file=self.name,
                           kind="dropped") from None
        data = []
        while True:
            raw = self._readline(timeout)
            if not raw:
                continue
            try:
                response = parse_response(raw)
            except ResponseSyntaxError as exc:
                self._drop()
                raise CmmError(f"not an I++ DME answer: {exc}", file=self.name,
                               kind="dropped") from None
            if response.event:
                self._event(response)
                continue
            if response.tag != tag:
                continue  # a late line of an earlier command: logged, not ours
            if response.kind == "#":
                data.append(list(response.data))
            elif response.kind == "%":
                return data
            elif response.kind == "!":
                error = response.error
                if error.severity < 2:  # a warning: the command goes on
                    self.log.note(f"warning from the CMM: {error}")
                    continue
                if error.code != USE_CLEAR_ALL_ERRORS or self.held_error is None:
                    self.held_error = error  # 0514 repeats an error held: keep that one
                # a long command (PtMeas with its numbers) by its name: the log has it all
                what = text if len(text) <= 40 else text.split("(", 1)[0]
                raise CmmError(f"the CMM refused {what}: {error.text!r} ({error.code}, "
                               f"severity {error.severity})", file=self.name, error=error)

    def abort(self, reason):
        """``AbortE()``, the E-tagged fast command the server runs ahead of any command in
        progress: it stops the machine's motion. Never raises (called while an interrupt
        unwinds); True when the server acknowledged it. Later lines of the aborted
        command carry its own tag and are skipped by the next :meth:`command`."""
        if self.sock is None:
            return False
        self.log.note(f"aborting after: {reason}")
        self._event_tag = self._event_tag % 9999 + 1
        tag = f"E{self._event_tag:04d}"
        self.log.sent(f"{tag} AbortE()")
        try:
            self.sock.sendall(f"{tag} AbortE()\r\n".encode("ascii"))
            while True:
                raw = self._readline(min(self.timeout, ABORT_TIMEOUT))
                try:
                    response = parse_response(raw) if raw else None
                except ResponseSyntaxError:
                    continue
                if response is not None and response.tag == tag and response.kind == "%":
                    return True
        except (CmmError, OSError) as exc:
            self._drop()
            self.log.note(f"AbortE() unanswered: {exc}")
            return False

    def _optional(self, text, cleared=False):
        """A query a server may not know: its data, or None. A refusal saying the query
        is not supported (:data:`NOT_SUPPORTED`) while no error was held before is
        cleared at once (nothing moved); any other error (an emergency stop, 0514 of an
        error held) goes through :meth:`clear_errors` (the operator's word), then the
        query is asked once more."""
        held_before = self.held_error
        try:
            return self.command(text)
        except CmmError as exc:
            if exc.kind != "refused":
                raise
            if exc.error is not None and exc.error.code in NOT_SUPPORTED and \
                    held_before is None:
                self.log.note(f"{text} is not supported here ({exc.error}); cleared")
                self.command("ClearAllErrors()")
                self.held_error = None
                return None
            if cleared:
                raise
            self.clear_errors()
            return self._optional(text, cleared=True)

    # -- machine state -------------------------------------------------------------------
    def is_homed(self):
        data = self.command("IsHomed()")
        values = named_values([v for line in data for v in line])
        flag = values.get("IsHomed")
        if not flag or not isinstance(flag[0], float):
            raise CmmError(f"IsHomed() answered {data!r}", file=self.name, kind="state")
        return bool(flag[0])

    def prepare(self, home=False, tool=None):
        """Before anything moves: the machine homed (``Home()`` only with ``home``),
        the tool ``tool`` chosen (``ChangeTool``) or the active one queried, its radius
        queried, PtMeas to report ``X(), Y(), Z(), IJK(), ER()``. Returns a summary line."""
        self.open()
        self.homed = self.is_homed()
        if not self.homed:
            if not home:
                raise CmmError("the CMM is not homed (IsHomed() = 0): nothing was moved. Home "
                               "it at the machine, or let the session home it (--home-cmm: "
                               "Home() drives every axis to its reference; the way must be "
                               "clear)", file=self.name, kind="state")
            self.log.note("the CMM is not homed: Home() as the user asked")
            self.command("Home()", timeout=max(self.timeout, HOME_TIMEOUT))
            self.homed = self.is_homed()
            if not self.homed:
                raise CmmError("Home() finished but IsHomed() still answers 0", file=self.name,
                               kind="state")
        if tool:
            # a tool the CMM does not have would leave it in error (1502): ask first
            known = self._optional("EnumTools()")
            names = [str(v) for line in known or [] for v in line if isinstance(v, str)]
            if known is not None and tool not in names:
                raise CmmError(f"the CMM has no tool {tool!r} (EnumTools(): "
                               f"{', '.join(names) or 'none'})", file=self.name, kind="state")
            self.command(f'ChangeTool("{tool}")')
        name = named_values([v for line in self.command("GetProp(Tool.Name())")
                             for v in line]).get("Tool.Name")
        self.tool_name = str(name[0]) if name else None
        if tool and self.tool_name != tool:
            raise CmmError(f"ChangeTool(\"{tool}\") left the tool {self.tool_name!r} active",
                           file=self.name, kind="state")
        self.tool_radius = None
        data = self._optional("GetProp(Tool.AvrRadius())")
        for line in data or []:
            for value in line:
                if isinstance(value, Named) and value.name.endswith("AvrRadius") and \
                        value.args and isinstance(value.args[0], float) and value.args[0] > 0:
                    self.tool_radius = float(value.args[0])
        params = self._optional("GetProp(Tool.PtMeasPar.Approach(), Tool.PtMeasPar.Search(), "
                                "Tool.PtMeasPar.Retract())")
        self.command("OnPtMeasReport(X(), Y(), Z(), IJK(), ER())")
        summary = (f"CMM {self.name}: homed, tool {self.tool_name or '(unnamed)'}, radius "
                   f"{'unknown' if self.tool_radius is None else repr(self.tool_radius) + ' mm'}")
        if params:
            summary += ", " + ", ".join(f"{v.name.split('.')[-1].lower()} {float(v.args[0]):g}"
                                        for line in params for v in line
                                        if isinstance(v, Named) and v.args)
        self.log.note(summary)
        return summary

    def state_text(self):
        """The CMM's state in a few words, for a panel: connected, homed, tool, error."""
        if self.held_error is not None:
            return f"holds an error: {self.held_error.text} ({self.held_error.code})"
        if not self.connected:
            return "not connected"
        radius = "radius unknown" if self.tool_radius is None else f"r {self.tool_radius:g} mm"
        homed = {True: "homed", False: "not homed", None: "homing not asked"}[self.homed]
        return f"{homed}, tool {self.tool_name or '?'} ({radius})"

    # -- motion --------------------------------------------------------------------------
    def position(self):
        """``Get(X(), Y(), Z())``: the probe centre now, (3,) mm {m}."""
        values = named_values([v for line in self.command("Get(X(), Y(), Z())") for v in line])
        try:
            return np.array([float(values[a][0]) for a in "XYZ"])
        except (KeyError, IndexError, TypeError, ValueError):
            raise CmmError(f"Get(X(), Y(), Z()) answered {values!r}", file=self.name,
                           kind="refused") from None

    def go_to(self, xyz):
        """``GoTo`` the probe centre to ``xyz`` (mm, {m}) in a straight line."""
        x, y, z = (_fmt(v) for v in xyz)
        self.command(f"GoTo(X({x}), Y({y}), Z({z}))")

    def pt_meas(self, point, ijk):
        """``PtMeas`` of the nominal surface point ``point`` approached along ``-ijk``
        -> :class:`~.probe_touch.Touch` (the probe centre as reported, with IJK and ER
        when given)."""
        x, y, z = (_fmt(v) for v in point)
        i, j, k = (_fmt(v) for v in ijk)
        data = self.command(f"PtMeas(X({x}), Y({y}), Z({z}), IJK({i}, {j}, {k}))")
        if not data:
            raise CmmError("PtMeas returned no point", file=self.name)
        try:
            touch = touch_of(data[-1])
        except CmmError as exc:
            raise CmmError(exc.message, file=self.name) from None
        self.reports_er = self.reports_er or touch.radius is not None
        return touch
