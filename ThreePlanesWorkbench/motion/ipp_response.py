"""The I++ DME response parser: one server line into a :class:`Response`, data into values.

Protocol (I++ DME 1.4.3; facts in shared/docs/cmm-and-motion-notes.md): the
server answers a command with lines of its tag, ``&`` (acknowledged), ``#``
data lines, ``!`` an error ``Error(severity, code, "cause", "text")`` and
``%`` (done); lines with an ``E`` tag are events.

:func:`parse_response` reads one server line into a :class:`Response`
(every response kind of NIST's ``allResOK.res``); :func:`parse_data` reads a
data payload (``X(1.5), IJK(0,0,1)``, ``"Probe1"``, ``(1, 0, 0)``,
``GoTo(Tool.A(45), X(1))``) into values: :class:`Named`, :class:`Number`,
strings; :func:`named_values` looks them up by name. A line that is not
I++ DME raises :class:`ResponseSyntaxError`.
"""

import re
from dataclasses import dataclass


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
