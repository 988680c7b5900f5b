"""Probe points in CSV and plain ASCII exports (mm or inch, in {m}).

Styles read (any mix of them):

- the SPEC's CSV: a header ``pose,plane,x,y,z[,i,j,k]``, columns in any order,
  further columns ignored, rows in any order (grouped by pose and plane; a
  plane given as two or more whole blocks is warned of, see :func:`_groups`);
  header names are matched loosely (``X [mm]``, ``meas_x``, ``Feature``,
  ``NX``... see :data:`COLUMN_NAMES`);
- plain point exports without a header: 3 columns (x y z) or 6 (x y z i j k),
  optionally after a first line such as ``XYZIJK METRIC`` or ``XYZ INCH``;
  such a file is one pose (the last integer of its name, or the pose given)
  and, unless it has feature label lines (a line holding one word, e.g.
  ``PLN_A``, before that plane's points), one plane named after the file
  (``alpha_3.txt`` -> plane ``alpha`` of pose 3);
- separators: comma, semicolon, tab or spaces (a decimal comma is read in
  semicolon, tab and space separated files); comment lines starting with
  ``#``, ``//``, ``!``, ``%`` or ``$$``; a byte-order mark; any line ending;
- units: mm unless declared by a line ``units: inch`` / ``UNITS=MM`` (also in a
  comment), by the ``XYZ... INCH`` first line, by the x/y/z header
  (``x [in]``), or by the user's ``units`` option.
"""

import csv
import io
import re

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.plane_checks import check_plane, silent_planes
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.formats.text import (
    check_line_length, is_number, label_from_name, parse_number, parse_numbers,
    pose_from_name, read_text, resolve_units, split_lines, unit_scale)

COMMENT_PREFIXES = ("#", "//", "!", "%", "$$")

#: The largest pose number (as the motors and poses tables take, ``tables.MAX_POSE``).
MAX_POSE = 2 ** 31 - 1


def _names(*bases):
    return {f"{p}{b}{s}" for b in bases for p, s in
            (("", ""), ("meas", ""), ("", "meas"), ("measured", ""), ("", "measured"),
             ("act", ""), ("", "act"), ("actual", ""), ("", "actual"))}


#: Canonical column -> the (normalised: lower case, no spaces, ``_``, ``-``, ``.``)
#: header names that mean it.
COLUMN_NAMES = {
    "pose": {"pose", "poseno", "posenr", "posenum", "posenumber", "pose#", "poseid",
             "posenumber#"},
    "plane": {"plane", "feature", "label", "name", "feat", "featurename", "featurelabel",
              "featname", "planename", "planelabel", "element"},
    "x": _names("x"), "y": _names("y"), "z": _names("z"),
    "i": {"i", "nx", "normalx", "ni", "vectori", "veci", "probei"},
    "j": {"j", "ny", "normaly", "nj", "vectorj", "vecj", "probej"},
    "k": {"k", "nz", "normalz", "nk", "vectork", "veck", "probek"},
}
_ALIASES = {alias: col for col, names in COLUMN_NAMES.items() for alias in names}

_UNITS_LINE = re.compile(r"units?\s*[:=/,;\t ]\s*([A-Za-z]+)[\s,;]*", re.I)
_UNITS_COMMENT = re.compile(r"\bunits?\s*[:=]\s*([A-Za-z]+)", re.I)
_FORMAT_LINE = re.compile(r"XYZ(IJK)?(?:\s*[,;\t ]\s*([A-Za-z]+))?[\s,;]*", re.I)
_DECIMAL_COMMA = re.compile(r"[+-]?\d*,\d+(?:[eE][+-]?\d+)?|[+-]?\d+")
_HEADER_UNIT = re.compile(r"^(.*?)[\s_]*(?:[\[(]\s*([A-Za-z]+)\s*[\])]|_(mm|in|inch))$", re.I)


def read_points_csv(path, units=None, pose=None, diagnostics=None):
    """Read a points CSV or plain ASCII export into :class:`Measurements`.

    Parameters
    ----------
    path : str
    units : {'mm', 'inch'} or None
        Units of a file that does not declare them (a file that declares
        other units is an error).
    pose : int or None
        Pose of a file without a pose column (default: the last integer of
        its name); an error for a file with one.

    diagnostics : core.diagnostics.Diagnostics, optional
        Also given what the reader finds odd (see ``core.diagnostics``).

    Returns
    -------
    Measurements
        Labels as written (mapping to alpha/beta/gamma is ``Measurements.mapped``),
        with ``diagnostics``.
    """
    diagnostics = gathering(diagnostics)
    content, declared, declared_line, layout = _directives(read_text(path), path)
    rows, header_at, decimal_comma = _table_rows(content, path)
    if header_at is None:
        raise InputError("no line with coordinates (x y z)", file=path, line=rows[0][0])
    header_line, header = rows[header_at]
    if all(is_number(f, decimal_comma) for f in header):
        if layout is None and len(header) not in (3, 6):
            raise InputError(f"{len(header)} fields: a file without a header has 3 (x y z) "
                             "or 6 (x y z i j k) per line", file=path, line=header_line)
        expected = layout or len(header)
        columns = dict(zip("xyzijk", range(expected)))
        like = "the XYZ format line" if layout else f"line {header_line}"
        header_line = None
    else:
        if layout is not None:
            raise InputError("a header line after the XYZ... format line", file=path,
                             line=header_line)
        kind = project_table_kind(header)
        if kind is not None:
            _, what, source = PROJECT_TABLES[kind]
            raise InputError(f"this is {what}, not probe points: give the probe points "
                             f"(pose,plane,x,y,z[,i,j,k]){source}", file=path, line=header_line)
        columns, header_scale = _columns(header, path, header_line)
        if header_scale is not None:
            if declared is not None and header_scale != declared:
                raise InputError(f"the header's units contradict those of line "
                                 f"{declared_line}", file=path, line=header_line)
            declared = header_scale
        expected, like = None, None
        rows = rows[:header_at] + rows[header_at + 1:]
    scale = resolve_units(declared, units, file=path, line=declared_line)
    if "pose" in columns and pose is not None:
        raise InputError("the file has a pose column: a pose cannot also be given for it",
                         file=path, line=header_line)
    file_pose = None if "pose" in columns else pose_from_name(path, pose)
    groups, runs = _groups(rows, columns, expected, like, file_pose, decimal_comma, path)
    out = Measurements(diagnostics=diagnostics)
    planes, zero_vectors = [], []   # zero_vectors: the label named in that warning, or None
    for (row_pose, _), (label, entries) in groups.items():
        data = np.array([v for _, v in entries], dtype=float)
        ijk = data[:, 3:6] if "i" in columns else None
        zero_vectors.append(None)
        if ijk is not None and not np.any(ijk):
            zero_vectors[-1] = label or "the points"
            ijk = None
        if label is None:
            label = label_from_name(path, pose_in_name=pose is None)
        planes.append(PlanePoints(pose=row_pose, label=label, xyz=data[:, :3] * scale, ijk=ijk,
                                  lines=[n for n, _ in entries], source=path))
    clean = silent_planes(planes)  # all planes' checks at once; the others one by one
    for k, (plane, zero) in enumerate(zip(planes, zero_vectors)):
        if zero:
            diagnostics.warn(f"the probe vectors of {zero} are all zero: ignored",
                             file=path, line=plane.lines[0])
        if k in clean:
            plane.ijk = clean[k]
        else:
            check_plane(plane, diagnostics=diagnostics)
        out.add(plane)
    # After every plane passed its checks: a file refused says only why.
    for key, blocks in runs.items():
        if len(blocks) > 1 and min(count for _, _, count in blocks) >= MIN_BLOCK_POINTS:
            row_pose, (label, entries) = key[0], groups[key]
            what = (f"pose {row_pose}, " if row_pose is not None else "") + f"plane {label}"
            spans = [f"{first}-{last}" for first, last, _ in blocks]
            spans = ", ".join(spans[:-1]) + " and " + spans[-1]
            diagnostics.warn(f"{what} is given in {len(blocks)} separate blocks (lines {spans}), each "
                             f"a whole plane of {MIN_BLOCK_POINTS} or more points: they are read as one "
                             f"plane of {len(entries)} points (a plane measured again, pasted with the "
                             f"same pose number?); {_blocks_agreement(entries, blocks, scale)}",
                             file=path, line=blocks[1][0])
    return out


#: Blocks of one plane whose points lie this many times their own scatter (and this
#: many mm, a few probe noises) off each other's plane disagree: not one plane twice.
BLOCKS_DISAGREE_FACTOR = 10.0
BLOCKS_DISAGREE_MM = 0.005


def _blocks_agreement(entries, blocks, scale):
    """Whether the ``blocks`` ``[first line, last line, points]`` of one plane's
    ``entries`` ``[(line, values)]`` lie on one plane: the words for the warning.

    Each block after the first is compared with the first block's own plane
    (least squares): the RMS distance of its points from it, mm, against the
    first block's own scatter.
    """
    lines = np.array([n for n, _ in entries])
    xyz = np.array([v[:3] for _, v in entries], dtype=float) * scale
    first = xyz[(lines >= blocks[0][0]) & (lines <= blocks[0][1])]
    centre = first.mean(axis=0)
    _, s, vt = np.linalg.svd(first - centre, full_matrices=False)
    if not s[1] > 0:
        return "the first block defines no plane to compare the others with"
    own = float(s[2] / np.sqrt(len(first)))
    worst = max(((float(np.sqrt(np.mean(((xyz[(lines >= a) & (lines <= b)] - centre)
                                          @ vt[2]) ** 2))), a, b) for a, b, _ in blocks[1:]))
    off, a, b = worst
    if off > max(BLOCKS_DISAGREE_FACTOR * own, BLOCKS_DISAGREE_MM):
        return (f"the blocks disagree: lines {a}-{b} lie {off:.3g} mm (RMS) off the plane of "
                f"lines {blocks[0][0]}-{blocks[0][1]}, whose own points scatter "
                f"{own:.2g} mm; the plane merged from them is wrong: keep one block, or "
                f"give the other its own pose")
    return (f"the blocks agree (lines {a}-{b} lie {off:.2g} mm RMS off the plane of lines "
            f"{blocks[0][0]}-{blocks[0][1]})")


def _table_rows(content, path=None):
    """``(rows, header_at, decimal_comma)`` of a file's content lines (:func:`_directives`).

    ``rows`` is ``[(line number, fields)]``; ``header_at`` is the index in ``rows``
    of the first row of more than one field (the header, or the first data row
    of a file without one), None when there is none: a one-word line before it
    is a title or a feature label, not the header.
    """
    delimiter, decimal_comma = sniff_separator(line for _, line in content)
    rows = []
    for n, line in content:
        try:
            rows.append((n, split_fields(line, delimiter)))
        except InputError as exc:
            raise exc.located(file=path, line=n) from None
        except csv.Error as exc:
            raise InputError(f"not a CSV line: {exc}", file=path, line=n) from None
    header_at = next((k for k, (_, f) in enumerate(rows) if len(f) > 1), None)
    return rows, header_at, decimal_comma


#: Tables the project writes that are not probe points: kind -> (the header names that
#: tell it, what it is, what to give instead). A header holding all those names is not
#: a CMM export's (no CMM names a column h4 or flatness next to x, y, z by chance).
PROJECT_TABLES = {
    "planes": ({"pose", "plane", "points", "flatness", "rms"},
               "a planes table (one fitted plane per row, as `planes` writes it)",
               " the planes were fitted to"),
    "poses": ({"pose", "x", "y", "z", "phi", "theta", "psi"},
              "a poses table (pose,x,y,z,phi,theta,psi, as `frames`, `fk` and `plan` "
              "write it)", ""),
    "motors": ({"pose", "h1", "h2", "h3", "h4", "h5", "h6"},
               "a motor displacements table (pose,h1,...,h6: the motors input)", ""),
}


def project_table_kind(header):
    """``'planes'``, ``'poses'``, ``'motors'`` or None: which table of the project a header is.

    ``header`` is the list of a first row's fields (see :data:`PROJECT_TABLES`).
    """
    names = {h.strip().lower() for h in header}
    return next((kind for kind, (needed, _, _) in PROJECT_TABLES.items() if needed <= names),
                None)


def file_table_kind(path):
    """:func:`project_table_kind` of a file's header; None when it is not one.

    For choosing the files of a folder. The header is found as
    :func:`read_points_csv` finds it (the first line of more than one field: a
    title line before it is passed over). A file that cannot be read, or whose
    header is no such table's, gives None (its reader then says what is wrong).
    """
    try:
        content, _, _, _ = _directives(read_text(path), path)
        rows, header_at, _ = _table_rows(content, path)
    except InputError:
        return None
    return None if header_at is None else project_table_kind(rows[header_at][1])


def _directives(text, path):
    """``(content lines, declared scale, its line, layout)``: units and format lines read.

    ``content`` is ``[(line number, text)]`` of the lines that are neither blank,
    comments, units declarations nor the ``XYZ[IJK] [unit]`` first line;
    ``layout`` is 3 or 6 when that line gives the columns, else None.
    """
    declared, declared_line, layout = None, None, None
    content = []
    for number, raw in enumerate(split_lines(text), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith(COMMENT_PREFIXES):
            m = _UNITS_COMMENT.search(line)
            unit = m.group(1) if m else None
        elif (m := _FORMAT_LINE.fullmatch(line)) and not content:
            layout = 6 if m.group(1) else 3
            unit = m.group(2)
        elif m := _UNITS_LINE.fullmatch(line):
            unit = m.group(1)
        else:
            content.append((number, line))
            continue
        if unit:
            scale = unit_scale(unit, file=path, line=number)
            if declared is not None and scale != declared:
                raise InputError(f"units {unit} contradict those of line {declared_line}",
                                 file=path, line=number)
            declared, declared_line = scale, number
    if not content:
        raise InputError("no points in the file", file=path)
    return content, declared, declared_line, layout


#: A block of a plane's rows this long is a plane measurement on its own (a plane
#: needs three points): two or more such blocks of one plane of one pose are warned of.
MIN_BLOCK_POINTS = 3


def _groups(rows, columns, expected, like, file_pose, decimal_comma, path):
    """``(groups, runs)`` of the data rows (see :func:`_grouped_rows`).

    The numbers of every row are parsed at once after the rows are grouped; a
    file with anything to refuse is read again row by row, number by number, so
    that the error is that of the first bad row.
    """
    if not decimal_comma:
        try:
            grouped = _grouped_rows(rows, columns, expected, like, file_pose, False, path,
                                    numbers_later=True)
        except InputError:
            grouped = None
        if grouped is not None:
            return grouped
    return _grouped_rows(rows, columns, expected, like, file_pose, decimal_comma, path)


def _grouped_rows(rows, columns, expected, like, file_pose, decimal_comma, path,
                  numbers_later=False):
    """``(groups, runs)`` of the data rows; with ``numbers_later`` their numbers parsed
    in one batch after the loop, and None when one of them is refused.

    ``groups`` is ``{(pose, label lower): (label, [(line, values)])}``; ``runs``
    is ``{same key: [[first line, last line, points]]}``, the blocks of
    consecutive rows of each group (a feature label line starts a new block).

    Without a plane column, a row of one word starts the points of that feature
    label; the label is None for files without such rows (the file is one plane).
    Rows are grouped by (pose, plane) wherever they are: the SPEC sets no row
    order (a file sorted by plane, or shuffled, is the same measurement), and
    each point keeps its own line for messages.

    Telling a shuffled file from a plane given twice (a re-measured plane pasted
    with the same pose number, which would be merged into one wrong plane): the
    reader warns when a group's rows form two or more blocks and EVERY block has
    :data:`MIN_BLOCK_POINTS` or more points, each block then being a plane
    measurement on its own. Shuffled rows break a group into many short blocks
    (mostly single rows), and a group whose blocks are all that long is all but
    contiguous, which a shuffle almost never gives (in 20000 random shuffles:
    0.15 % of those of one pose's 3 planes of 8 points, none of 3 planes of 4 or
    20 points, nor of 9 or 21 planes of 8 points); a plane
    whose last point came after other rows (a block of 1 or 2) is no second
    measurement either. (A block copied unchanged is also refused when the planes
    are fitted: ``engine.planes`` refuses a point given twice.)
    """
    width = max(columns.values()) + 1
    value_names = [c for c in "xyzijk" if c in columns]
    value_columns = [columns[c] for c in value_names]
    tokens = []   # numbers_later: every row's number fields, parsed after the loop
    groups, runs, section, previous = {}, {}, None, None
    for number, fields in rows:
        if "plane" not in columns and len(fields) == 1 and not is_number(fields[0],
                                                                          decimal_comma):
            section = fields[0].strip("[]: ") or fields[0]
            previous = None
            continue
        if expected is not None and len(fields) != expected:
            raise InputError(f"{len(fields)} fields: a file without a header has 3 (x y z) "
                             f"or 6 (x y z i j k) on every line, {expected} like {like}",
                             file=path, line=number)
        if len(fields) < width:
            raise InputError(f"{len(fields)} fields, the header needs {width}", file=path,
                             line=number)
        if numbers_later:
            values = len(tokens)
            tokens.extend([fields[k] for k in value_columns])
        else:
            values = [parse_number(fields[k], c, path, number, decimal_comma=decimal_comma)
                      for c, k in zip(value_names, value_columns)]
        row_pose = _pose(fields[columns["pose"]], path, number) if "pose" in columns \
            else file_pose
        label = section
        if "plane" in columns:
            label = fields[columns["plane"]].strip()
            if not label:
                raise InputError("empty plane label", file=path, line=number)
        key = (row_pose, (label or "").lower())
        groups.setdefault(key, (label, []))[1].append((number, values))
        blocks = runs.setdefault(key, [])
        if key != previous:
            blocks.append([number, number, 0])
        blocks[-1][1:] = [number, blocks[-1][2] + 1]
        previous = key
    if not groups:
        raise InputError("no points in the file", file=path)
    if section is not None and any(label is None for label, _ in groups.values()):
        first = min(n for label, entries in groups.values() if label is None
                    for n, _ in entries)
        raise InputError("points before the first feature label line", file=path, line=first)
    if numbers_later:
        values = parse_numbers(tokens)
        if values is None:
            return None
        table = np.array(values).reshape(-1, len(value_columns))
        for _, entries in groups.values():
            entries[:] = [(number, table[start // len(value_columns)])
                          for number, start in entries]
    return groups, runs


def sniff_separator(lines):
    """``(delimiter, decimal_comma)`` of a table's text lines (no blank or comment lines).

    The delimiter is that of the first line that has one: tab, semicolon,
    comma, or None for spaces. Commas in a space-separated line of
    decimal-comma numbers (``1,5 2,5 3,5``) are decimal marks, not separators.
    A decimal comma is read in every style but the comma-separated one. The
    points CSV and the motors/poses tables (``formats.tables``) share this rule.
    """
    delimiter = None
    for line in lines:
        if "\t" in line or ";" in line:
            delimiter = "\t" if "\t" in line else ";"
            break
        words = line.split()
        if "," in line:
            if not (len(words) > 1 and all(_DECIMAL_COMMA.fullmatch(w) for w in words)):
                delimiter = ","
            break
        if len(words) > 1:
            break
    return delimiter, delimiter != ","


def split_fields(line, delimiter):
    """Fields of ``line`` (stripped) for a delimiter of :func:`sniff_separator`.

    Quotes are honoured as in CSV; empty fields at the end of the line are
    dropped (exports often end every line with a separator).
    """
    check_line_length(line)  # the caller names the file and line
    if delimiter is None:
        fields = line.split()
    else:
        fields = next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))
    fields = [f.strip() for f in fields]
    while len(fields) > 1 and not fields[-1]:
        fields.pop()
    return fields


def _columns(header, path, line):
    """``({column: index}, header_scale_or_None)`` from a header row."""
    columns, scale = {}, None
    for index, title in enumerate(header):
        base, unit = title.strip(), None
        m = _HEADER_UNIT.match(base)
        if m and m.group(1):
            base, unit = m.group(1), m.group(2) or m.group(3)
        key = re.sub(r"[\s_\-.]", "", base.lower())
        column = _ALIASES.get(key)
        if column is None:
            continue
        if column in columns:
            raise InputError(f"two columns for {column}: {header[columns[column]]!r} and "
                             f"{title!r}", file=path, line=line)
        columns[column] = index
        if unit and column in ("x", "y", "z"):
            s = unit_scale(unit, file=path, line=line)
            if scale is not None and s != scale:
                raise InputError(f"the x, y, z columns have different units", file=path,
                                 line=line)
            scale = s
    for column in ("x", "y", "z"):
        if column not in columns:
            raise InputError(f"the header has no column {column!r} (expected "
                             "pose,plane,x,y,z[,i,j,k])", file=path, line=line)
    vector = [c for c in ("i", "j", "k") if c in columns]
    if vector and len(vector) < 3:
        raise InputError(f"the header has {', '.join(vector)} but not all of i, j, k",
                         file=path, line=line)
    return columns, scale


def _pose(text, path, line):
    value = text.strip()
    if not re.fullmatch(r"\+?\d+(\.0*)?", value) or int(value.split(".")[0]) > MAX_POSE:
        raise InputError(f"pose {value!r} is not a whole number from 0 to {MAX_POSE}",
                         file=path, line=line)
    return int(value.split(".")[0])


def write_points_csv(path, measurements):
    """Write :class:`Measurements` as a SPEC points CSV (with i,j,k when all have them).

    Raises :class:`InputError` for what the format cannot hold: a plane given
    only as a fitted feature, or uncompensated points (ball centres).
    """
    for p in measurements.planes:
        if len(p.xyz) == 0:
            raise InputError(f"pose {p.pose}, plane {p.label} has no points (only a fitted "
                             "plane): a points CSV cannot hold it", file=path)
        if not p.compensated:
            raise InputError(f"pose {p.pose}, plane {p.label}: uncompensated points (ball "
                             "centres) cannot be written as a points CSV", file=path)
    with_ijk = all(p.ijk is not None for p in measurements.planes)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["pose", "plane", "x", "y", "z"] + (["i", "j", "k"] if with_ijk else []))
    for p in measurements.planes:
        for k, xyz in enumerate(p.xyz):
            row = [p.pose, p.label] + [repr(float(v)) for v in xyz]
            if with_ijk:
                row += [repr(float(v)) for v in p.ijk[k]]
            w.writerow(row)
    write_text_atomic(path, out.getvalue())
