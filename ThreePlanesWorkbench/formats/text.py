"""The text of a file as every reader takes it: its bytes within limits, decoded, in lines.

Real CMM software writes UTF-8, UTF-16 (with a byte-order mark) or a Windows
code page, with any line ending. A file is read whole (:func:`read_text`) or
streamed a part at a time (:func:`line_batches`), with the same decoding,
limits and messages.
"""

import codecs
import contextlib
import os
import re
import stat

from ThreePlanesWorkbench.core.errors import InputError

#: Limits every reader enforces before it parses (an InputError naming the file, the
#: limit and the value): a file's size (the readers hold a file in memory, about ten
#: times its size at the peak) and a line of a line-based format (CSV, tables, DMIS;
#: the csv module's own field limit, so no field can exceed it). JSON has limits of
#: its own (``formats.json_limits``).
MAX_FILE_BYTES = 512 * 2 ** 20
MAX_LINE_CHARS = 131072
#: The byte-order marks of UTF-16 (little and big endian).
UTF16_MARKS = (b"\xff\xfe", b"\xfe\xff")


@contextlib.contextmanager
def _opened(path, limit, name=None):
    """``(file, size)``: ``path`` open for reading bytes and its size (None for a pipe).

    :class:`InputError` naming it when it cannot be opened or read (inside the
    block too; "cannot read ``name``" when given, e.g. "the journal"), is a device
    (``/dev/zero`` would never end) or is a regular file of more than ``limit``
    bytes (checked before reading).
    """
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
            yield f, total
    except OSError as exc:
        what = f" {name}" if name else ""
        raise InputError(f"cannot read{what}: {exc.strerror or exc}", file=path) from None


def read_bytes(path, limit=MAX_FILE_BYTES, name=None):
    """The bytes of ``path``; :class:`InputError` naming it when it cannot be read, is a
    device (``/dev/zero`` would never end) or holds more than ``limit`` bytes (a pipe
    is read up to the limit, a regular file's size is checked before reading).
    ``name`` says what the file is in the message when it cannot be read."""
    with _opened(path, limit, name) as (f, _):
        data = f.read(limit + 1)
    if len(data) > limit:
        raise _over_limit(limit, path)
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
    chunk_bytes = chunk_bytes or CHUNK_BYTES
    with _opened(path, MAX_FILE_BYTES) as (f, total):
        yield from _batches(f, path, total, progress, latin1, chunk_bytes)


def _batches(f, path, total, progress, latin1, chunk_bytes):
    limit = MAX_FILE_BYTES
    done, newlines, number, carry = 0, 0, 1, ""
    decoder = None if latin1 else codecs.getincrementaldecoder("utf-8")()
    given_non_ascii, first_text = False, True
    while True:
        chunk = f.read(chunk_bytes if done else max(chunk_bytes, 2))  # a UTF-16 BOM whole
        if done == 0 and chunk.startswith(UTF16_MARKS):
            yield from _utf16_batches(chunk, f, path, progress)
            return
        done += len(chunk)
        if done > limit:
            raise _over_limit(limit, path)
        if b"\x00" in chunk:
            raise _binary(chunk, path, newlines)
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
        raise _over_limit(MAX_FILE_BYTES, path)
    text = _utf16_text(data, path)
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


def _over_limit(limit, path):
    return InputError(f"more than {limit} bytes: over the limit a file may hold", file=path)


def _binary(data, path, newlines_before=0):
    """The refusal of ``data`` holding a NUL byte, naming its line (after
    ``newlines_before`` line endings read before ``data``)."""
    line = newlines_before + data[:data.index(b"\x00")].count(b"\n") + 1
    return InputError("binary data (a NUL byte): not a text file", file=path, line=line)


def _utf16_text(data, path):
    try:
        return data.decode("utf-16")
    except UnicodeDecodeError as exc:
        raise InputError(f"not valid UTF-16 text ({exc.reason} at byte {exc.start})",
                         file=path) from None


def check_line_length(line, file=None, number=None):
    """:class:`InputError` naming the line when it is longer than :data:`MAX_LINE_CHARS`."""
    if len(line) > MAX_LINE_CHARS:
        raise InputError(f"a line of {len(line)} characters: over the limit of "
                         f"{MAX_LINE_CHARS}", file=file, line=number)


def read_text(path):
    """Decoded text of ``path`` (BOM honoured; UTF-8, else UTF-16 by BOM, else Latin-1):
    the one decoding of every text file the project reads.

    Raises :class:`InputError` for an unreadable or binary file.
    """
    data = read_bytes(path)
    if data.startswith(UTF16_MARKS):
        return _utf16_text(data, path)
    if b"\x00" in data:
        raise _binary(data, path)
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
