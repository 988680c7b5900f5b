"""The SPEC's small CSV tables: motor displacements, poses, fitted planes.

- motors: ``pose,h1,h2,h3,h4,h5,h6`` (mm from home)
- poses:  ``pose,x,y,z,phi,theta,psi`` (mm, degrees; the platform frame in {b})
- planes: ``pose,plane,x,y,z,i,j,k,points,flatness,rms`` (written by ``planes``)

They are read with the points CSV's separators (``formats.delimited``): comma,
semicolon, tab or spaces, and a decimal comma in all but the comma-separated
style. They are written comma-separated with decimal points. A header tells
which of them a table is (:func:`project_table_kind`), so that the points
readers can refuse or pass over them.
"""

import csv
import io
import math
import re

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError, quoted
from ThreePlanesWorkbench.core.tables import MAX_POSE, PoseTable
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.delimited import (decides_separator, sniff_separator,
                                                    split_fields, split_rows)
from ThreePlanesWorkbench.formats.numbers import parse_number_lines
from ThreePlanesWorkbench.formats.text import NotUtf8, line_batches

MOTOR_COLUMNS = ("pose", "h1", "h2", "h3", "h4", "h5", "h6")
POSE_COLUMNS = ("pose", "x", "y", "z", "phi", "theta", "psi")
PLANE_COLUMNS = ("pose", "plane", "x", "y", "z", "i", "j", "k", "points", "flatness", "rms")

#: Tables the project writes that are not probe points: kind -> (the header names that
#: tell it, what it is, what to give instead). A header holding all those names is not
#: a CMM export's (no CMM names a column h4 or flatness next to x, y, z by chance).
PROJECT_TABLES = {
    "planes": ({"pose", "plane", "points", "flatness", "rms"},
               "a planes table (one fitted plane per row, as `planes` writes it)",
               " the planes were fitted to"),
    "poses": (set(POSE_COLUMNS),
              "a poses table (pose,x,y,z,phi,theta,psi, as `frames`, `fk` and `plan` "
              "write it)", ""),
    "motors": (set(MOTOR_COLUMNS),
               "a motor displacements table (pose,h1,...,h6: the motors input)", ""),
}


def project_table_kind(header):
    """``'planes'``, ``'poses'``, ``'motors'`` or None: which table of the project a header is.

    ``header`` is the list of a first row's fields (see :data:`PROJECT_TABLES`).
    """
    names = {h.strip().lower() for h in header}
    return next((kind for kind, (needed, _, _) in PROJECT_TABLES.items() if needed <= names),
                None)


def read_numeric_table(path, columns, progress=None):
    """Read a CSV with a header naming ``columns`` (any order, extra columns ignored).

    Returns a :class:`~ThreePlanesWorkbench.core.tables.PoseTable`
    ``(pose_numbers, values)``: an int array (n,) and a float array
    (n, len(columns) - 1), with the file and the line of each pose's row.
    Raises :class:`InputError` naming file and line. The file streams as the
    points CSV does (``formats.text.line_batches``, ``progress`` as there): a
    bad row is reported when it is read, the rows of a part parsed together.
    """
    try:
        table = _TableParser(path, columns)
        table.read(progress, latin1=False)
    except NotUtf8:
        table = _TableParser(path, columns)
        table.read(progress, latin1=True)
    return table.result()


class _TableParser:
    """One pass over a motors or poses table (:func:`read_numeric_table`)."""

    def __init__(self, path, columns):
        self.path, self.columns = path, columns
        self.unsniffed = []                  # lines before the separator is known
        self.delimiter, self.decimal_comma = None, None
        self.header_line, self.names, self.index = None, None, None
        self.seen = {}                       # pose -> line
        self.pose_parts, self.value_parts = [], []

    def read(self, progress, latin1):
        batches = line_batches(self.path, progress=progress, latin1=latin1)
        try:
            for first, lines in batches:
                self._feed(first, lines)
        finally:
            batches.close()
        if self.names is None and self.unsniffed:
            self._sniff([line for _, line in self.unsniffed])
            pending, self.unsniffed = self.unsniffed, []
            self._content([n for n, _ in pending], [line for _, line in pending])

    def _feed(self, first, lines):
        stripped = list(map(str.strip, lines))
        if "" in stripped or any(line.startswith("#") for line in stripped):
            numbers = [n for n, line in enumerate(stripped, start=first)
                       if line and not line.startswith("#")]
            stripped = [line for line in stripped if line and not line.startswith("#")]
        else:
            numbers = range(first, first + len(stripped))
        if not stripped:
            return
        if self.delimiter is None and self.decimal_comma is None:  # no separator yet
            k = next((k for k, line in enumerate(stripped) if decides_separator(line)), None)
            if k is None:
                self.unsniffed += zip(numbers, stripped)
                return
            self._sniff([line for _, line in self.unsniffed] + [stripped[k]])
            pending, self.unsniffed = self.unsniffed, []
            numbers = [n for n, _ in pending] + list(numbers)
            stripped = [line for _, line in pending] + stripped
        self._content(numbers, stripped)

    def _sniff(self, lines):
        self.delimiter, self.decimal_comma = sniff_separator(lines)

    def _content(self, numbers, lines):
        if not lines:
            return
        if self.names is None:
            self._header(numbers[0], self._split(numbers[0], lines[0]))
            numbers, lines = numbers[1:], lines[1:]
            if not lines:
                return
        if not self._fast_rows(numbers, lines):
            for number, line in zip(numbers, lines):
                self._row(number, self._split(number, line))

    def _split(self, number, line):
        try:
            return split_fields(line, self.delimiter)
        except InputError as exc:  # a line over the limit
            raise exc.located(file=self.path, line=number) from None
        except csv.Error as exc:
            raise InputError(f"not a CSV table: {exc}", file=self.path, line=number) from None

    def _header(self, header_line, header):
        names = [h.strip().lower() for h in header]
        index = []
        for col in self.columns:
            if col not in names:
                raise InputError(f"header has no column {col!r} (expected "
                                 f"{','.join(self.columns)})", file=self.path, line=header_line)
            index.append(names.index(col))
        self.header_line, self.names, self.index = header_line, names, index

    def _fast_rows(self, numbers, lines):
        """Store the rows of ``lines`` parsed together; False (nothing stored) when one
        needs :meth:`_row`: quotes, a line ending in its separator, rows of different
        numbers of fields or of fewer than the header's, a pose that is not plain
        digits or is given twice, a value the batch parsing refuses."""
        split = split_rows(lines, self.delimiter)
        if split is None:
            return False
        fields, width = split
        if width < len(self.names):
            return False
        pose_text = "\n".join(map(str.strip, fields[self.index[0]::width]))
        if not _POSE_DIGITS.fullmatch(pose_text):
            return False
        poses = list(map(int, pose_text.split("\n")))
        if max(poses) > MAX_POSE or len(set(poses)) < len(poses) or \
                not self.seen.keys().isdisjoint(poses):
            return False
        tokens = [token for k in self.index[1:] for token in map(str.strip, fields[k::width])]
        if self.decimal_comma:
            tokens = list(map(_decimal_point, tokens))
        values = parse_number_lines(tokens, fortran=False)
        if values is None:
            return False
        self.seen.update(zip(poses, numbers))
        self.pose_parts.append(np.array(poses, dtype=int))
        self.value_parts.append(values.reshape(len(self.index) - 1, len(poses)).T)
        return True

    def _row(self, line, row):
        """One data row read on its own: what :meth:`_fast_rows` does at once, and what
        names a bad row."""
        path, columns, index = self.path, self.columns, self.index
        if len(row) < len(self.names):
            raise InputError(f"{len(row)} fields, expected {len(self.names)}", file=path,
                             line=line)
        pose_text = row[index[0]].strip()
        try:
            pose = int(pose_text)
        except ValueError:
            pose = -1
        if not 0 <= pose <= MAX_POSE:
            raise InputError(f"pose {quoted(pose_text)} is not a whole number from 0 to {MAX_POSE}",
                             file=path, line=line)
        if pose in self.seen:
            raise InputError(f"pose {pose} is given twice (first on line {self.seen[pose]})",
                             file=path, line=line)
        self.seen[pose] = line
        vals = []
        for col, k in zip(columns[1:], index[1:]):
            text_value = row[k].strip()
            try:
                v = float(_decimal_point(text_value) if self.decimal_comma else text_value)
            except ValueError:
                raise InputError(f"{col} = {quoted(text_value)} is not a number", file=path,
                                 line=line) from None
            if not math.isfinite(v):
                raise InputError(f"{col} = {quoted(text_value)} is not finite", file=path, line=line)
            vals.append(v)
        self.pose_parts.append(np.array([pose], dtype=int))
        self.value_parts.append(np.array([vals], dtype=float))

    def result(self):
        if self.names is None:
            raise InputError("the file is empty", file=self.path)
        if not self.seen:
            raise InputError("no data rows after the header", file=self.path,
                             line=self.header_line)
        return PoseTable(np.concatenate(self.pose_parts), np.concatenate(self.value_parts),
                         source=self.path, lines=self.seen)


#: Pose fields of a whole part (one a line) that are plain digits, in a C int's range of
#: lengths; any other pose field goes row by row (``int`` decides, as it always did).
_POSE_DIGITS = re.compile(r"(?:\d{1,10}\n)*\d{1,10}")


def _decimal_point(text):
    # "1,5" -> "1.5"; a field with both marks ("1.000,5") is left for float() to refuse.
    return text.replace(",", ".", 1) if "." not in text else text


def format_table(columns, rows):
    """CSV text with a header; floats written with enough digits to round-trip."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow([_fmt(v) for v in row])
    return out.getvalue()


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v)) if v != 0 else "0.0"
    if isinstance(v, np.integer):
        return str(int(v))
    return v


def read_motors(path, progress=None):
    """``(poses (n,), h (n, 6))`` from a motor displacements CSV."""
    return read_numeric_table(path, MOTOR_COLUMNS, progress)


def write_motors(path, poses, h):
    write_text_atomic(path, format_table(MOTOR_COLUMNS, [[int(p), *map(float, row)]
                                                         for p, row in zip(poses, h)]))


def read_poses(path, progress=None):
    """``(poses (n,), pose_vectors (n, 6))`` from a poses CSV (mm, degrees)."""
    return read_numeric_table(path, POSE_COLUMNS, progress)


def write_poses(path, poses, vectors):
    write_text_atomic(path, format_table(POSE_COLUMNS, [[int(p), *map(float, row)]
                                                        for p, row in zip(poses, vectors)]))
