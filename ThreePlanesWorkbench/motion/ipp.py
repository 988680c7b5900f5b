"""I++ DME 1.4 over TCP: the response parser and a client for a live CMM.

Protocol (I++ DME 1.4.3; facts in shared/docs/cmm-and-motion-notes.md). Every
client line carries a tag, ``00180 PtMeas(X(75.0), Y(50.0), Z(40.0), IJK(-1,0,0))``;
the server answers with lines of the same tag: ``&`` (acknowledged), ``#``
data lines, ``!`` an error ``Error(severity, code, "cause", "text")`` and
``%`` (done). Lines with an ``E`` tag (``E0000 ...``) are events: key
presses, move reports, errors not tied to a command; they may come between
any two lines. An error of severity 2 or more leaves the server answering
every command with 0514 "Use ClearAllErrors to continue" until
``ClearAllErrors()``.

:func:`parse_response` reads one server line into a :class:`Response`
(every response kind of NIST's ``allResOK.res``); :func:`parse_data` reads a
data payload (``X(1.5), IJK(0,0,1)``, ``"Probe1"``, ``(1, 0, 0)``,
``GoTo(Tool.A(45), X(1))``) into values: :class:`Named`, :class:`Number`,
strings.

:class:`IppClient` keeps a session: ``open()`` connects and sends
``StartSession()`` (a server holding an error is cleared only when the
caller's ``confirm_clear`` agrees), ``close()`` sends ``EndSession()``;
``prepare()`` checks ``IsHomed()`` (``Home()`` only when allowed), chooses or
queries the active tool (name and radius) and asks ``OnPtMeasReport(X(),
Y(), Z(), IJK(), ER())``; :meth:`IppClient.pt_meas` returns the probe
centre, the reported direction and the effective radius. A refusal, an
event error, a timeout or a dropped connection raises :class:`CmmError`
(an :class:`InputError`, so a session pauses on it) and, for the last two,
closes the connection so that the next :meth:`IppClient.open` starts afresh.
"""

import re
import socket
from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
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


class CmmError(InputError):
    """The CMM could not deliver points: an error reply, an event error, no answer
    within the timeout, or a lost connection.

    ``kind`` is ``"refused"`` (an ``!`` answer), ``"event"`` (an ``E``-tag error),
    ``"timeout"``, ``"dropped"`` or ``"state"`` (not homed, unknown tool, no
    radius: the client refuses); ``error`` the server's :class:`IppError` when
    there is one.
    """

    def __init__(self, message, file=None, kind="refused", error=None):
        super().__init__(message, file=file)
        self.kind = kind
        self.error = error

    def with_context(self, context):
        """The same error with ``context`` (the pose and point) before its message."""
        return CmmError(f"{context}: {self.message}", file=self.file, kind=self.kind,
                        error=self.error)


# -- response parser ---------------------------------------------------------------------
class Number(float):
    """A number of a response, keeping its text (error codes keep their leading zeros)."""

    def __new__(cls, text):
        value = super().__new__(cls, text)
        value.text = text
        return value


@dataclass(frozen=True)
class Named:
    """``name(args)`` of a response: ``Tool.Name("Probe1")``, ``IJK(0,0,1)``; an
    unnamed group ``(1, 0, 0)`` has the name ``""``."""

    name: str
    args: tuple


@dataclass(frozen=True)
class IppError:
    """``Error(severity, code, "cause", "text")``: severity 0-1 warn, 2 and up stop
    the server until ClearAllErrors(); ``code`` keeps its four digits."""

    severity: int
    code: str
    cause: str
    text: str

    def __str__(self):
        return f"error {self.code} (severity {self.severity}): {self.text}"


@dataclass(frozen=True)
class Response:
    """One server line: ``tag`` (``"00180"``, ``"E0000"``), ``kind`` (``&``, ``#``,
    ``!``, ``%``), the parsed ``data`` of a ``#`` line (a list of values), the
    :class:`IppError` of a ``!`` line."""

    tag: str
    kind: str
    data: tuple = ()
    error: IppError = None
    line: str = ""

    @property
    def event(self):
        return self.tag.startswith("E")


_TAG = re.compile(r"^(E\d{4}|\d{5})$")
_TOKEN = re.compile(r"""\s*(?:
    (?P<string>"[^"]*")
  | (?P<number>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)(?![A-Za-z_])
  | (?P<name>[A-Za-z_][A-Za-z0-9_.]*)
  | (?P<punct>[(),])
)""", re.VERBOSE)


class ResponseSyntaxError(ValueError):
    """A server line that is not I++ DME."""


def _tokens(text):
    position = 0
    text = text.rstrip()
    while position < len(text):
        match = _TOKEN.match(text, position)
        if not match or match.end() == position:
            raise ResponseSyntaxError(f"unexpected {text[position:position + 12]!r} at "
                                      f"position {position + 1}")
        position = match.end()
        kind = match.lastgroup
        yield kind, match.group(kind)


def parse_data(text):
    """The values of a data payload, in order: ``"X(1.5), Y(2)"`` ->
    ``[Named("X", (1.5,)), Named("Y", (2.0,))]``. Named groups nest
    (``GoTo(Tool.A(45), X(1))``); bare words (``OBB``, ``Switch``) are strings,
    quoted strings lose their quotes. ResponseSyntaxError on bad syntax."""
    tokens = list(_tokens(text))
    position = 0

    def value():
        nonlocal position
        if position >= len(tokens):
            raise ResponseSyntaxError(f"a value is missing at the end of {text!r}")
        kind, token = tokens[position]
        position += 1
        if kind == "string":
            return token[1:-1]
        if kind == "number":
            return Number(token)
        if kind == "name":
            if position < len(tokens) and tokens[position] == ("punct", "("):
                position += 1
                return Named(token, group())
            return token
        if token == "(":
            return Named("", group())
        raise ResponseSyntaxError(f"unexpected {token!r} in {text!r}")

    def group():
        nonlocal position
        args = []
        if position < len(tokens) and tokens[position] == ("punct", ")"):
            position += 1
            return ()
        while True:
            args.append(value())
            if position >= len(tokens):
                raise ResponseSyntaxError(f"')' missing in {text!r}")
            _, token = tokens[position]
            position += 1
            if token == ")":
                return tuple(args)
            if token != ",":
                raise ResponseSyntaxError(f"',' or ')' expected, not {token!r}, in {text!r}")

    out = []
    while position < len(tokens):
        out.append(value())
        if position < len(tokens):
            if tokens[position] != ("punct", ","):
                raise ResponseSyntaxError(f"',' expected after {out[-1]!r} in {text!r}")
            position += 1
    return out


def _error(payload, line):
    values = parse_data(payload)
    if len(values) != 1 or not isinstance(values[0], Named) or values[0].name != "Error" or \
            len(values[0].args) != 4 or not all(isinstance(a, Number) for a in values[0].args[:2]):
        raise ResponseSyntaxError(f"not Error(severity, code, \"cause\", \"text\"): {line!r}")
    severity, code, cause, text = values[0].args
    return IppError(int(severity), code.text.lstrip("+").zfill(4), str(cause), str(text))


def parse_response(line):
    """One server line -> :class:`Response`; ResponseSyntaxError if it is not I++."""
    text = line.strip()
    tag, _, rest = text.partition(" ")
    if not _TAG.match(tag):
        raise ResponseSyntaxError(f"no tag (5 digits or E and 4 digits) at the start of "
                                  f"{line!r}")
    rest = rest.strip()
    kind, payload = rest[:1], rest[1:].strip()
    if kind in ("&", "%"):
        if payload:
            raise ResponseSyntaxError(f"text after {kind!r} in {line!r}")
        return Response(tag, kind, line=text)
    if kind == "#":
        return Response(tag, kind, tuple(parse_data(payload)), line=text)
    if kind == "!":
        return Response(tag, kind, error=_error(payload, line), line=text)
    raise ResponseSyntaxError(f"unknown response kind {kind!r} in {line!r}")


def named_values(data):
    """``{name: args}`` of the :class:`Named` values of a data line (name as sent)."""
    return {v.name: v.args for v in data if isinstance(v, Named)}


def _vector(args, size, what):
    if len(args) != size or not all(isinstance(a, float) for a in args):
        raise ValueError(f"{what}: expected {size} numbers, got {args!r}")
    return np.array([float(a) for a in args])


# -- the client --------------------------------------------------------------------------
@dataclass
class Touch:
    """One PtMeas as reported: ``centre`` (3,) of the probe ball, mm {m}; ``ijk``
    the reported direction (unit, out of the material), None when not reported;
    ``radius`` the reported effective radius ER, None when not reported."""

    centre: np.ndarray
    ijk: np.ndarray
    radius: float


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
        -> :class:`Touch` (the probe centre as reported, with IJK and ER when given)."""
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


def touch_of(data):
    """The :class:`Touch` of a PtMeas data line (values by name, in any order)."""
    values = named_values(data)
    try:
        centre = np.array([float(values[a][0]) for a in "XYZ"])
        direction = _vector(values["IJK"], 3, "IJK") if "IJK" in values else None
        radius = float(values["ER"][0]) if values.get("ER") else None
    except (KeyError, IndexError, TypeError, ValueError):
        raise CmmError(f"PtMeas returned no X, Y, Z: {data!r}") from None
    return Touch(centre, direction, radius)


def surface_point(touch, fallback_radius, commanded_ijk, max_angle_deg=30.0):
    """The touched surface point ``centre - ER * IJK`` (IJK normalised, pointing out of
    the material towards the probe) and the radius used.

    The radius is the reported ER, else ``fallback_radius`` (the tool's); neither ->
    CmmError. IJK is the reported one, else the commanded; a reported direction more
    than ``max_angle_deg`` from the commanded one is refused (a wrong compensation
    would move the point by up to twice the radius)."""
    radius = touch.radius if touch.radius is not None else fallback_radius
    if radius is None:
        raise CmmError("the CMM reports no effective radius ER() and the tool's radius is "
                       "unknown (GetProp(Tool.AvrRadius()) gave none): the probe centre "
                       "cannot be compensated to the surface", kind="state")
    commanded = np.asarray(commanded_ijk, dtype=float)
    commanded = commanded / np.linalg.norm(commanded)
    ijk = commanded if touch.ijk is None else touch.ijk
    norm = np.linalg.norm(ijk)
    if not norm > 0:
        raise CmmError(f"the CMM reported the direction IJK{tuple(ijk)} of no length")
    ijk = ijk / norm
    angle = np.degrees(np.arccos(np.clip(ijk @ commanded, -1.0, 1.0)))
    if angle > max_angle_deg:
        raise CmmError(f"the CMM reported the direction IJK({', '.join(f'{v:.4f}' for v in ijk)}"
                       f") {angle:.0f} deg from the approach IJK({', '.join(f'{v:.4f}' for v in commanded)}"
                       f"): not compensated")
    return touch.centre - radius * ijk, ijk, radius


__all__ = ["CmmError", "IppClient", "IppError", "Named", "Number", "Response",
           "ResponseSyntaxError", "Touch", "named_values", "parse_data", "parse_response",
           "surface_point", "touch_of", "DEFAULT_PORT"]
