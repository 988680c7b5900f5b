"""What every CMM reader needs from a text file: decoding, lines, numbers, units, pose.

Real CMM software writes UTF-8, UTF-16 (with a byte-order mark) or a Windows
code page, with any line ending; numbers may carry a ``+`` sign, a Fortran ``D``
exponent or, in semicolon/tab separated exports, a decimal comma.
"""

import codecs
import json
import math
import os
import re
import stat

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import MM_PER_INCH

#: Length units a file may declare, as the factor that turns them into mm.
LENGTH_UNITS = {
    "mm": 1.0, "millimeter": 1.0, "millimeters": 1.0, "millimetre": 1.0,
    "millimetres": 1.0, "metric": 1.0,
    "inch": MM_PER_INCH, "inches": MM_PER_INCH, "in": MM_PER_INCH, "english": MM_PER_INCH,
    "imperial": MM_PER_INCH,
}

#: Limits every reader enforces before it parses (an InputError naming the file, the
#: limit and the value): a file's size (the readers hold a file in memory, about ten
#: times its size at the peak), a line of a line-based format (CSV, tables, DMIS; the
#: csv module's own field limit, so no field can exceed it), a JSON file's nesting
#: and the digits of a JSON integer.
MAX_FILE_BYTES = 512 * 2 ** 20
MAX_LINE_CHARS = 131072
MAX_JSON_DEPTH = 64
MAX_JSON_INT_DIGITS = 30

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?")
_INTEGER = re.compile(r"\d+")
#: The characters of tokens of :data:`_NUMBER` joined by newlines.
_NUMBER_CHARACTERS = b"0123456789.eEdD+-\n"


def read_bytes(path, limit=MAX_FILE_BYTES):
    """The bytes of ``path``; :class:`InputError` naming it when it cannot be read, is a
    device (``/dev/zero`` would never end) or holds more than ``limit`` bytes (a pipe
    is read up to the limit, a regular file's size is checked before reading)."""
    try:
        with open(path, "rb") as f:
            info = os.fstat(f.fileno())
            if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode):
                raise InputError("a device, not a file (the readers take files and pipes)",
                                 file=path)
            if stat.S_ISREG(info.st_mode) and info.st_size > limit:
                raise InputError(f"{info.st_size} bytes: over the limit of {limit} bytes "
                                 f"a file may hold", file=path)
            data = f.read(limit + 1)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", file=path) from None
    if len(data) > limit:
        raise InputError(f"more than {limit} bytes: over the limit a file may hold",
                         file=path)
    return data


#: Bytes the streaming readers (:func:`line_batches`) read at a time: a bad line is
#: reported once the batch holding it is read, and the text held beside a reader's
#: results is about this much.
CHUNK_BYTES = 1 << 20
#: Lines of an already decoded text (UTF-16) given per batch.
BATCH_LINES = 8192


class NotUtf8(Exception):
    """Raised by :func:`line_batches` when a byte that is not UTF-8 comes after UTF-8
    text that was not ASCII: the whole file is Latin-1 (as :func:`read_text` decodes
    it), so the lines given so far were decoded wrongly and the reader starts again
    with ``latin1=True``."""


def line_batches(path, progress=None, latin1=False, chunk_bytes=None):
    """``(first line number, [lines])`` of ``path``, read :data:`CHUNK_BYTES` at a time.

    The lines are those of :func:`split_lines` of :func:`read_text`, in order
    (a line ending split across two reads is one ending), with the same checks
    and messages, each raised when the part of the file holding the fault is
    read: a device, a file over :data:`MAX_FILE_BYTES` (a regular file's size is
    checked before reading), a NUL byte, bad UTF-16. UTF-8 is read as UTF-8 and
    a file with a byte that is not UTF-8 as Latin-1 (see :class:`NotUtf8`).
    ``progress(bytes read, total bytes or None)`` is called after each read of
    ``chunk_bytes`` (default :data:`CHUNK_BYTES`).
    """
    limit = MAX_FILE_BYTES
    chunk_bytes = chunk_bytes or CHUNK_BYTES
    try:
        with open(path, "rb") as f:
            info = os.fstat(f.fileno())
            if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode):
                raise InputError("a device, not a file (the readers take files and pipes)",
                                 file=path)
            total = info.st_size if stat.S_ISREG(info.st_mode) else None
            if total is not None and total > limit:
                raise InputError(f"{total} bytes: over the limit of {limit} bytes "
                                 f"a file may hold", file=path)
            yield from _batches(f, path, total, progress, latin1, chunk_bytes)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", file=path) from None


def _batches(f, path, total, progress, latin1, chunk_bytes):
    limit = MAX_FILE_BYTES
    done, newlines, number, carry = 0, 0, 1, ""
    decoder = None if latin1 else codecs.getincrementaldecoder("utf-8")()
    given_non_ascii, first_text = False, True
    while True:
        chunk = f.read(chunk_bytes if done else max(chunk_bytes, 2))  # a UTF-16 BOM whole
        if done == 0 and chunk.startswith((b"\xff\xfe", b"\xfe\xff")):
            yield from _utf16_batches(chunk, f, path, progress)
            return
        done += len(chunk)
        if done > limit:
            raise InputError(f"more than {limit} bytes: over the limit a file may hold",
                             file=path)
        if b"\x00" in chunk:
            line = newlines + chunk[:chunk.index(b"\x00")].count(b"\n") + 1
            raise InputError("binary data (a NUL byte): not a text file", file=path, line=line)
        newlines += chunk.count(b"\n")
        final = not chunk
        if decoder is None:
            text = chunk.decode("latin-1")
        else:
            try:
                text = decoder.decode(chunk, final=final)
            except UnicodeDecodeError as exc:
                if given_non_ascii and total is None:
                    # A pipe cannot be read again from its start as Latin-1.
                    line = (newlines - chunk.count(b"\n")
                            + exc.object[:exc.start].count(b"\n") + 1)
                    raise InputError("a byte that is not UTF-8 after UTF-8 text: save the "
                                     "file as UTF-8 (a pipe cannot be read again as "
                                     "Latin-1)", file=path, line=line) from None
                if given_non_ascii:
                    raise NotUtf8() from None
                decoder, text = None, chunk.decode("latin-1")
        if first_text and text:
            first_text = False
            if decoder is not None and text.startswith("\ufeff"):
                text = text[1:]  # the UTF-8 byte-order mark ("utf-8-sig")
        given_non_ascii = given_non_ascii or not chunk.isascii()
        lines, carry = _complete_lines(carry + text, final)
        if progress is not None:
            progress(done, total)
        if lines:
            yield number, lines
            number += len(lines)
        if final:
            return


def _utf16_batches(first, f, path, progress):
    data = first + f.read(MAX_FILE_BYTES + 1 - len(first))
    if len(data) > MAX_FILE_BYTES:
        raise InputError(f"more than {MAX_FILE_BYTES} bytes: over the limit a file may hold",
                         file=path)
    try:
        text = data.decode("utf-16")
    except UnicodeDecodeError as exc:
        raise InputError(f"not valid UTF-16 text ({exc.reason} at byte {exc.start})",
                         file=path) from None
    if progress is not None:
        progress(len(data), len(data))
    lines = split_lines(text)
    for start in range(0, len(lines), BATCH_LINES):
        yield start + 1, lines[start:start + BATCH_LINES]


def _complete_lines(text, final):
    """``(lines, rest)``: the whole lines of ``text`` and what follows the last ending.

    A CR at the very end is kept in ``rest``: a LF may follow it in the next read.
    """
    if final:
        return split_lines(text), ""
    end = len(text) - 1 if text.endswith("\r") else len(text)
    cut = max(text.rfind("\n", 0, end), text.rfind("\r", 0, end))
    if cut < 0:
        return [], text
    body = text[:cut - 1] if text[cut] == "\n" and text[cut - 1:cut] == "\r" else text[:cut]
    return split_lines(body), text[cut + 1:]


def check_line_length(line, file=None, number=None):
    """:class:`InputError` naming the line when it is longer than :data:`MAX_LINE_CHARS`."""
    if len(line) > MAX_LINE_CHARS:
        raise InputError(f"a line of {len(line)} characters: over the limit of "
                         f"{MAX_LINE_CHARS}", file=file, line=number)


def _json_integer(text):
    if len(text.lstrip("-")) > MAX_JSON_INT_DIGITS:
        raise ValueError(f"an integer of {len(text.lstrip('-'))} digits in the JSON: over "
                         f"the limit of {MAX_JSON_INT_DIGITS}")
    return int(text)


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


def json_depth(text):
    """The deepest nesting of arrays and objects in JSON ``text`` (strings skipped)."""
    code = np.frombuffer(_JSON_STRING.sub('""', text).encode("utf-8", "replace"), np.uint8)
    steps = (np.isin(code, OPENING).astype(np.int64) - np.isin(code, CLOSING))
    return int(np.cumsum(steps).max(initial=0))


#: The bytes that open and close JSON arrays and objects.
OPENING, CLOSING = np.frombuffer(b"[{", np.uint8), np.frombuffer(b"]}", np.uint8)


def load_json(text, file=None):
    """``json.loads(text)`` within :data:`MAX_JSON_DEPTH` and :data:`MAX_JSON_INT_DIGITS`,
    or an :class:`InputError` naming the file (and the line of a syntax error)."""
    depth = json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise InputError(f"JSON nested {depth} deep: over the limit of {MAX_JSON_DEPTH}",
                         file=file)
    try:
        return json.loads(text, parse_int=_json_integer)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", file=file, line=exc.lineno) from None
    except ValueError as exc:  # an integer over the limit
        raise InputError(str(exc), file=file) from None


def read_json(path):
    """The JSON document of the file ``path`` (:func:`read_text`, :func:`load_json`)."""
    return load_json(read_text(path), file=path)


def read_text(path):
    """Decoded text of ``path`` (BOM honoured; UTF-8, else UTF-16 by BOM, else Latin-1):
    the one decoding of every text file the project reads.

    Raises :class:`InputError` for an unreadable or binary file.
    """
    data = read_bytes(path)
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError as exc:
            raise InputError(f"not valid UTF-16 text ({exc.reason} at byte {exc.start})",
                             file=path) from None
    if b"\x00" in data:
        line = data[:data.index(b"\x00")].count(b"\n") + 1
        raise InputError("binary data (a NUL byte): not a text file", file=path, line=line)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        # Windows CMM software writes its code page (e.g. a degree sign in a comment).
        return data.decode("latin-1")


def split_lines(text):
    """Physical lines for CR LF, LF or CR endings (line k of an editor is item k-1).

    ``str.splitlines`` is not used: it also splits at form feeds and other
    separators, which would shift line numbers away from what an editor shows.
    """
    if "\r" not in text:
        return text.split("\n")  # the common cases at C speed
    if text.count("\r") == text.count("\r\n") == text.count("\n"):
        return text.split("\r\n")
    return re.split(r"\r\n|\r|\n", text)


def parse_number(token, what, file=None, line=None, element=None, decimal_comma=False):
    """``float`` of ``token``, finite, or :class:`InputError` naming ``what``.

    Accepts a sign, a decimal point, an exponent (``e``, ``E``, ``d``, ``D``) and,
    when ``decimal_comma`` is set, a comma as the decimal mark.
    """
    text = token.strip()
    if decimal_comma and "," in text and "." not in text:
        text = text.replace(",", ".", 1)
    if not _NUMBER.fullmatch(text):
        raise InputError(f"{what} = {token.strip()!r} is not a number", file=file, line=line,
                         element=element)
    value = float(text.replace("d", "e").replace("D", "e"))
    if not math.isfinite(value):
        raise InputError(f"{what} = {token.strip()!r} is out of range", file=file, line=line,
                         element=element)
    return value


def parse_number_lines(tokens, fortran=True):
    """Float array of ``tokens`` (stripped, no decimal comma), each a number
    :func:`parse_number` accepts, parsed at once; None when one of them it would
    refuse (then :func:`parse_number` of each, in its turn, names the first).
    Without ``fortran``, a ``d`` or ``D`` exponent is refused too (the tables take
    what Python's ``float`` takes).

    The tokens are checked to hold only digits, signs, points and exponent
    letters; over those characters Python's ``float`` accepts what
    :data:`_NUMBER` does, once ``d`` and ``D`` exponents are written ``e``.
    """
    text = "\n".join(tokens)
    allowed = _NUMBER_CHARACTERS if fortran else _NUMBER_CHARACTERS.translate(None, b"dD")
    if not tokens or not text.isascii() or text.encode("ascii").translate(None, allowed):
        return None
    if fortran:
        text = text.replace("d", "e").replace("D", "e")
    try:
        values = np.fromiter(map(float, text.split("\n")), dtype=float, count=len(tokens))
    except ValueError:
        return None
    return values if np.isfinite(values).all() else None


def is_number(token, decimal_comma=False):
    """True when :func:`parse_number` would accept ``token``."""
    text = token.strip()
    if decimal_comma and "," in text and "." not in text:
        text = text.replace(",", ".", 1)
    return bool(_NUMBER.fullmatch(text))


def unit_scale(name, file=None, line=None, element=None, known=LENGTH_UNITS):
    """The factor turning a length in unit ``name`` into mm (:class:`InputError` if unknown)."""
    key = name.strip().lower()
    if key not in known:
        raise InputError(f"unknown unit {name.strip()!r} (known: mm, inch)", file=file,
                         line=line, element=element)
    return known[key]


def resolve_units(declared, user, file=None, line=None, element=None):
    """Scale to mm from the file's declaration and the user's ``units`` option.

    ``declared`` is the file's factor (or None), ``user`` the option's unit
    name (or None). When both are given they must agree: a file that says one
    unit and a user who says another is a mistake to stop, not to guess at.
    """
    user_scale = unit_scale(user, element="units option") if user else None
    if declared is None:
        return 1.0 if user_scale is None else user_scale
    if user_scale is not None and not math.isclose(declared, user_scale):
        raise InputError(f"the file declares {_unit_name(declared)} but the units option "
                         f"says {user}", file=file, line=line, element=element)
    return declared


def _unit_name(scale):
    return "mm" if scale == 1.0 else "inch" if scale == MM_PER_INCH else f"{scale:g} mm per unit"


#: The largest pose number, as every table and option takes (``tables.MAX_POSE``).
MAX_POSE = 2 ** 31 - 1


def pose_from_name(path, pose=None):
    """Pose number of a one-pose file: ``pose`` if given, else the last integer of its name.

    The name is the base name without its extension (``pose_12.dmo`` -> 12).
    A number beyond :data:`MAX_POSE` is an :class:`InputError`.
    """
    if pose is not None:
        if isinstance(pose, bool) or not isinstance(pose, int) or not 0 <= pose <= MAX_POSE:
            raise InputError(f"pose {pose!r} is not a whole number from 0 to {MAX_POSE}",
                             file=path)
        return pose
    stem = os.path.splitext(os.path.basename(path))[0]
    numbers = _INTEGER.findall(stem)
    if not numbers:
        raise InputError("no pose number in the file name (name it like pose_3"
                         f"{os.path.splitext(path)[1]}, or give the pose)", file=path)
    if len(numbers[-1].lstrip("0")) > len(str(MAX_POSE)) or int(numbers[-1]) > MAX_POSE:
        raise InputError(f"the pose number {numbers[-1]} of the file name is beyond "
                         f"{MAX_POSE} (rename the file, or give the pose)", file=path)
    return int(numbers[-1])


def label_from_name(path, pose_in_name=True):
    """Plane label of a one-plane file: its name without extension and pose number.

    ``alpha_3.txt`` -> ``alpha``; ``PLN_A-07.xyz`` -> ``PLN_A``. With
    ``pose_in_name`` False (the user gave the pose) the whole name is the label.
    """
    stem = os.path.splitext(os.path.basename(path))[0]
    if pose_in_name:
        matches = list(_INTEGER.finditer(stem))
        if matches:
            m = matches[-1]
            left, right = stem[:m.start()].rstrip("_-. "), stem[m.end():].lstrip("_-. ")
            stem = "_".join(s for s in (left, right) if s)
    return stem or os.path.basename(path)


def feature_kind(kind):
    """``'a CIRCLE feature'`` / ``'an EdgePoint feature'``: a feature type for messages."""
    return f"{'an' if kind[:1].lower() in 'aeiou' else 'a'} {kind} feature"
