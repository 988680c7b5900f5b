"""The SPEC's small CSV tables: motor displacements, poses, fitted planes.

- motors: ``pose,h1,h2,h3,h4,h5,h6`` (mm from home)
- poses:  ``pose,x,y,z,phi,theta,psi`` (mm, degrees; the platform frame in {b})
- planes: ``pose,plane,x,y,z,i,j,k,points,flatness,rms`` (written by ``planes``)

They are read with the points CSV's separators: comma, semicolon, tab or
spaces, and a decimal comma in all but the comma-separated style. They are
written comma-separated with decimal points.
"""

import csv
import io
import math

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.tables import PoseTable
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.csv_points import sniff_separator, split_fields
from ThreePlanesWorkbench.formats.text import read_text, split_lines

MOTOR_COLUMNS = ("pose", "h1", "h2", "h3", "h4", "h5", "h6")
POSE_COLUMNS = ("pose", "x", "y", "z", "phi", "theta", "psi")
#: Pose numbers are 0 (home) and up; the bound keeps them in a C int.
MAX_POSE = 2 ** 31 - 1
PLANE_COLUMNS = ("pose", "plane", "x", "y", "z", "i", "j", "k", "points", "flatness", "rms")


def read_numeric_table(path, columns):
    """Read a CSV with a header naming ``columns`` (any order, extra columns ignored).

    Returns a :class:`~ThreePlanesWorkbench.core.tables.PoseTable`
    ``(pose_numbers, values)``: an int array (n,) and a float array
    (n, len(columns) - 1), with the file and the line of each pose's row.
    Raises :class:`InputError` naming file and line.
    """
    rows, decimal_comma = _rows(read_text(path), path)
    if not rows:
        raise InputError("the file is empty", file=path)
    header_line, header = rows[0]
    names = [h.strip().lower() for h in header]
    index = []
    for col in columns:
        if col not in names:
            raise InputError(f"header has no column {col!r} (expected {','.join(columns)})",
                             file=path, line=header_line)
        index.append(names.index(col))
    poses, values, seen = [], [], {}
    for line, row in rows[1:]:
        if len(row) < len(names):
            raise InputError(f"{len(row)} fields, expected {len(names)}", file=path, line=line)
        pose_text = row[index[0]].strip()
        try:
            pose = int(pose_text)
        except ValueError:
            pose = -1
        if not 0 <= pose <= MAX_POSE:
            raise InputError(f"pose {pose_text!r} is not a whole number from 0 to {MAX_POSE}",
                             file=path, line=line)
        if pose in seen:
            raise InputError(f"pose {pose} is given twice (first on line {seen[pose]})",
                             file=path, line=line)
        seen[pose] = line
        vals = []
        for col, k in zip(columns[1:], index[1:]):
            text_value = row[k].strip()
            try:
                v = float(_decimal_point(text_value) if decimal_comma else text_value)
            except ValueError:
                raise InputError(f"{col} = {text_value!r} is not a number", file=path,
                                 line=line) from None
            if not math.isfinite(v):
                raise InputError(f"{col} = {text_value!r} is not finite", file=path, line=line)
            vals.append(v)
        poses.append(pose)
        values.append(vals)
    if not poses:
        raise InputError("no data rows after the header", file=path, line=header_line)
    return PoseTable(np.array(poses, dtype=int), np.array(values, dtype=float), source=path,
                     lines=seen)


def _rows(text, path=None):
    """``([(line, fields)], decimal_comma)`` of a table's non-blank, non-comment lines.

    Separators as the points CSV takes them (:func:`csv_points.sniff_separator`):
    comma, semicolon, tab or spaces, a decimal comma in all but the comma style.
    """
    lines = [(n, line.strip()) for n, line in enumerate(split_lines(text), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    delimiter, decimal_comma = sniff_separator(line for _, line in lines)
    rows = []
    for n, line in lines:
        try:
            rows.append((n, split_fields(line, delimiter)))
        except InputError as exc:  # a line over the limit
            raise exc.located(file=path, line=n) from None
        except csv.Error as exc:
            raise InputError(f"not a CSV table: {exc}", file=path, line=n) from None
    return rows, decimal_comma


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


def read_motors(path):
    """``(poses (n,), h (n, 6))`` from a motor displacements CSV."""
    return read_numeric_table(path, MOTOR_COLUMNS)


def write_motors(path, poses, h):
    write_text_atomic(path, format_table(MOTOR_COLUMNS, [[int(p), *map(float, row)]
                                                         for p, row in zip(poses, h)]))


def read_poses(path):
    """``(poses (n,), pose_vectors (n, 6))`` from a poses CSV (mm, degrees)."""
    return read_numeric_table(path, POSE_COLUMNS)


def write_poses(path, poses, vectors):
    write_text_atomic(path, format_table(POSE_COLUMNS, [[int(p), *map(float, row)]
                                                        for p, row in zip(poses, vectors)]))
