"""Probe points in CSV and plain ASCII exports (mm or inch, in {m}).

Styles read (any mix of them):

- the SPEC's CSV: a header ``pose,plane,x,y,z[,i,j,k]``, columns in any order,
  further columns ignored, rows in any order (grouped by pose and plane; a
  plane given as two or more whole blocks is warned of, see :data:`MIN_BLOCK_POINTS`);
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
from ThreePlanesWorkbench.core.errors import InputError, quoted
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.plane_checks import check_plane, silent_planes
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.core.tables import MAX_POSE
from ThreePlanesWorkbench.formats.delimited import (decides_separator, sniff_separator,
                                                    split_fields, split_rows)
from ThreePlanesWorkbench.formats.file_names import label_from_name, pose_from_name
from ThreePlanesWorkbench.formats.length_units import resolve_units, unit_scale
from ThreePlanesWorkbench.formats.numbers import is_number, parse_number, parse_number_lines
from ThreePlanesWorkbench.formats.tables import PROJECT_TABLES, project_table_kind
from ThreePlanesWorkbench.formats.text import NotUtf8, line_batches

COMMENT_PREFIXES = ("#", "//", "!", "%", "$$")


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
_HEADER_UNIT = re.compile(r"^(.*?)[\s_]*(?:[\[(]\s*([A-Za-z]+)\s*[\])]|_(mm|in|inch))$", re.I)


def read_points_csv(path, units=None, pose=None, diagnostics=None, progress=None):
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
    progress : callable, optional
        ``progress(bytes read, total bytes or None)``, called as the file is read.

    Returns
    -------
    Measurements
        Labels as written (mapping to alpha/beta/gamma is ``core.plane_map.map_planes``),
        with ``diagnostics``.

    The file is read in one pass, :data:`~.text.CHUNK_BYTES` at a time: a bad
    line is reported when it is read (the rest of the file is not), and what
    is held beside the points read is one such part of the text. The rows of a
    part are parsed together (a part with anything unusual in it, row by row);
    the planes' checks run once the file is read, all planes at once.
    """
    diagnostics = gathering(diagnostics)
    try:
        parser = _parse(path, units, pose, progress, latin1=False)
    except NotUtf8:
        parser = _parse(path, units, pose, progress, latin1=True)
    return parser.measurements(diagnostics)


def _parse(path, units, pose, progress, latin1, header_only=False):
    parser = _PointsParser(path, units, pose, header_only)
    batches = line_batches(path, progress=progress, latin1=latin1)
    try:
        for first, lines in batches:
            parser.feed(first, lines)
            if parser.stopped:
                return parser
    finally:
        batches.close()
    parser.finish()
    return parser


#: First characters (of a stripped line) of the lines :meth:`_PointsParser.feed` classifies
#: one by one: blank, comment and units lines start so (and others, which it keeps).
_DIRECTIVE_STARTS = frozenset(["", "#", "/", "!", "%", "$", "u", "U"])
#: Pose fields of a whole part at once (one a line); longer numbers go row by row.
_POSE_LINES = re.compile(r"(?:\+?\d{1,10}(?:\.0*)?\n)*\+?\d{1,10}(?:\.0*)?")


class _PointsParser:
    """The state of one pass over a points file (:func:`read_points_csv`).

    Lines go through :meth:`feed` in order: the units and format lines are
    taken wherever they are, the separator is sniffed from the first data
    lines, the header analysed when it comes, and every data row is stored as
    its (pose, label) group's number, its line and its values (unscaled: a
    units line may come last). ``header_only`` stops at the header (for
    :func:`file_table_kind`), keeping its fields in ``header_fields``.
    """

    def __init__(self, path, units, pose, header_only=False):
        self.path, self.units, self.pose, self.header_only = path, units, pose, header_only
        self.stopped = False
        self.header_fields = None
        # directives
        self.declared, self.declared_line, self.layout = None, None, None
        self.header_scale, self.header_units_line = None, None
        self.content_seen = False
        # separator and header
        self.unsniffed = []          # content lines before the separator is known
        self.delimiter, self.decimal_comma = None, None
        self.before_header = []      # one-field rows before the header: (line, fields)
        self.first_row_line = None
        self.columns = None
        # rows
        self.section, self.previous = None, -1
        self.index, self.group_labels = {}, []
        self.gid_parts, self.line_parts, self.value_parts, self.start_parts = [], [], [], []
        self.single_rows = []        # rows read by _row, stored together (_flush_single_rows)

    # -- lines -----------------------------------------------------------------

    def feed(self, first, lines):
        """Take the physical lines ``lines``, the first of them line ``first``."""
        stripped = list(map(str.strip, lines))
        if not self.content_seen or not _DIRECTIVE_STARTS.isdisjoint(
                {line[:1] for line in stripped}):
            numbers, content = self._directives(first, stripped)
        else:
            numbers, content = range(first, first + len(lines)), stripped
        if content:
            self._content(numbers, content)

    def _directives(self, first, lines):
        """``(numbers, content lines)`` of the stripped ``lines``; the units and format
        lines taken."""
        numbers, content = [], []
        for number, line in enumerate(lines, start=first):
            if not line:
                continue
            if line.startswith(COMMENT_PREFIXES):
                m = _UNITS_COMMENT.search(line)
                unit = m.group(1) if m else None
            elif (m := _FORMAT_LINE.fullmatch(line)) and not self.content_seen:
                self.layout = 6 if m.group(1) else 3
                unit = m.group(2)
            elif m := _UNITS_LINE.fullmatch(line):
                unit = m.group(1)
            else:
                self.content_seen = True
                numbers.append(number)
                content.append(line)
                continue
            if unit:
                self._declare(unit, number)
        return numbers, content

    def _declare(self, unit, number):
        scale = unit_scale(unit, file=self.path, line=number)
        if self.declared is not None and scale != self.declared:
            raise InputError(f"units {unit} contradict those of line {self.declared_line}",
                             file=self.path, line=number)
        if self.header_scale is not None and scale != self.header_scale:
            raise InputError(f"the header's units contradict those of line {number}",
                             file=self.path, line=self.header_units_line)
        self.declared, self.declared_line = scale, number
        if self.columns is not None:
            self.scale()

    def scale(self):
        """The factor to mm of the file's numbers, as declared so far and the option."""
        declared = self.header_scale if self.header_scale is not None else self.declared
        return resolve_units(declared, self.units, file=self.path, line=self.declared_line)

    def _content(self, numbers, lines):
        if self.columns is None and self.decimal_comma is None:  # no separator yet
            k = next((k for k, line in enumerate(lines) if decides_separator(line)), None)
            if k is None:
                self.unsniffed += zip(numbers, lines)
                return
            self.delimiter, self.decimal_comma = sniff_separator(
                [text for _, text in self.unsniffed] + [lines[k]])
            pending, self.unsniffed = self.unsniffed, []
            self._until_header([n for n, _ in pending], [text for _, text in pending])
        if self.columns is None:
            numbers, lines = self._until_header(numbers, lines)
            if self.columns is None or self.stopped:
                return
        self._rows(numbers, lines)

    def _until_header(self, numbers, lines):
        """Split lines one by one up to the header (analysed); the lines after it."""
        for k, (number, line) in enumerate(zip(numbers, lines)):
            fields = self._split(number, line)
            if self.first_row_line is None:
                self.first_row_line = number
            if len(fields) > 1:
                self._header(number, fields)
                return numbers[k + 1:], lines[k + 1:]
            self.before_header.append((number, fields))
        return [], []

    def _split(self, number, line):
        try:
            return split_fields(line, self.delimiter)
        except InputError as exc:
            raise exc.located(file=self.path, line=number) from None
        except csv.Error as exc:
            raise InputError(f"not a CSV line: {exc}", file=self.path, line=number) from None

    def _header(self, header_line, header):
        path = self.path
        if self.header_only:
            self.header_fields, self.stopped = header, True
            return
        rows = self.before_header
        if all(is_number(f, self.decimal_comma) for f in header):
            if self.layout is None and len(header) not in (3, 6):
                raise InputError(f"{len(header)} fields: a file without a header has 3 (x y z) "
                                 "or 6 (x y z i j k) per line", file=path, line=header_line)
            self.expected = self.layout or len(header)
            columns = dict(zip("xyzijk", range(self.expected)))
            self.like = "the XYZ format line" if self.layout else f"line {header_line}"
            rows = rows + [(header_line, header)]
            header_line = None
        else:
            if self.layout is not None:
                raise InputError("a header line after the XYZ... format line", file=path,
                                 line=header_line)
            kind = project_table_kind(header)
            if kind is not None:
                _, what, source = PROJECT_TABLES[kind]
                raise InputError(f"this is {what}, not probe points: give the probe points "
                                 f"(pose,plane,x,y,z[,i,j,k]){source}", file=path,
                                 line=header_line)
            columns, header_scale = _columns(header, path, header_line)
            if header_scale is not None:
                if self.declared is not None and header_scale != self.declared:
                    raise InputError(f"the header's units contradict those of line "
                                     f"{self.declared_line}", file=path, line=header_line)
                self.header_scale, self.header_units_line = header_scale, header_line
            self.expected, self.like = None, None
        self.columns = columns
        self.scale()
        if "pose" in columns and self.pose is not None:
            raise InputError("the file has a pose column: a pose cannot also be given for it",
                             file=path, line=header_line)
        self.file_pose = None if "pose" in columns else pose_from_name(path, self.pose)
        self.width = max(columns.values()) + 1
        self.value_names = [c for c in "xyzijk" if c in columns]
        self.value_columns = [columns[c] for c in self.value_names]
        self.before_header = []
        for number, fields in rows:
            self._row(number, fields)

    # -- rows ------------------------------------------------------------------

    def _rows(self, numbers, lines):
        """Data lines: all at once when nothing in them is unusual, else row by row."""
        if not lines:
            return
        if not self._fast_rows(numbers, lines):
            for number, line in zip(numbers, lines):
                self._row(number, self._split(number, line))

    def _fast_rows(self, numbers, lines):
        """Store the rows of ``lines`` parsed together; False (nothing stored) when one
        of them needs :meth:`_row`: quotes, a line ending in its separator, rows of
        different numbers of fields or of fewer than the header needs, a feature
        label line, or a field the batch parsing refuses (:meth:`_row` then names it).

        The fields of all rows are split as one list, row after row, so that a
        column is a slice of it.
        """
        columns = self.columns
        split = split_rows(lines, self.delimiter)
        if split is None:
            return False
        fields, width = split
        if width < max(self.width, 2) or (self.expected is not None and width != self.expected):
            return False
        n = len(lines)
        tokens = [token for k in self.value_columns for token in map(str.strip, fields[k::width])]
        if self.decimal_comma:
            tokens = [t.replace(",", ".", 1) if "," in t and "." not in t else t
                      for t in tokens]
        values = parse_number_lines(tokens)
        if values is None:
            return False
        if "pose" in columns:
            pose_text = "\n".join(map(str.strip, fields[columns["pose"]::width]))
            if not _POSE_LINES.fullmatch(pose_text):
                return False
            if "." in pose_text or "+" in pose_text:
                poses = [int(t.split(".")[0]) for t in pose_text.split("\n")]
            else:
                poses = list(map(int, pose_text.split("\n")))
            if max(poses) > MAX_POSE:
                return False
        else:
            poses = [self.file_pose] * n
        if "plane" in columns:
            labels = list(map(str.strip, fields[columns["plane"]::width]))
            if not all(labels):
                return False
            lowers = list(map(str.lower, labels))
        else:
            labels = [self.section] * n
            lowers = [(self.section or "").lower()] * n
        keys = list(zip(poses, lowers))
        get = self.index.get
        gids = [get(key) for key in keys]
        if None in gids:
            for k, gid in enumerate(gids):
                if gid is None:
                    gids[k] = self._group(keys[k], labels[k])
        gids = np.array(gids, dtype=np.int64)
        starts = np.empty(n, dtype=bool)
        starts[0] = gids[0] != self.previous
        np.not_equal(gids[1:], gids[:-1], out=starts[1:])
        self.previous = int(gids[-1])
        self._flush_single_rows()
        self.gid_parts.append(gids)
        self.line_parts.append(np.asarray(numbers, dtype=np.int64))
        self.value_parts.append(values.reshape(len(self.value_columns), n).T)
        self.start_parts.append(starts)
        return True

    def _group(self, key, label):
        gid = self.index.get(key)
        if gid is None:
            gid = self.index[key] = len(self.group_labels)
            self.group_labels.append(label)
        return gid

    def _row(self, number, fields):
        """One data row (or feature label line) read on its own: the reference for what
        :meth:`_fast_rows` does at once, and what names a bad row."""
        path, columns, decimal_comma = self.path, self.columns, self.decimal_comma
        if "plane" not in columns and len(fields) == 1 and not is_number(fields[0],
                                                                          decimal_comma):
            self.section = fields[0].strip("[]: ") or fields[0]
            self.previous = -1
            return
        if self.expected is not None and len(fields) != self.expected:
            raise InputError(f"{len(fields)} fields: a file without a header has 3 (x y z) "
                             f"or 6 (x y z i j k) on every line, {self.expected} like "
                             f"{self.like}", file=path, line=number)
        if len(fields) < self.width:
            raise InputError(f"{len(fields)} fields, the header needs {self.width}", file=path,
                             line=number)
        values = [parse_number(fields[k], c, path, number, decimal_comma=decimal_comma)
                  for c, k in zip(self.value_names, self.value_columns)]
        row_pose = _pose(fields[columns["pose"]], path, number) if "pose" in columns \
            else self.file_pose
        label = self.section
        if "plane" in columns:
            label = fields[columns["plane"]].strip()
            if not label:
                raise InputError("empty plane label", file=path, line=number)
        gid = self._group((row_pose, (label or "").lower()), label)
        self.single_rows.append((gid, number, values, gid != self.previous))
        self.previous = gid

    def _flush_single_rows(self):
        """Store the rows :meth:`_row` read as arrays, after those stored before them."""
        if self.single_rows:
            gids, numbers, values, starts = zip(*self.single_rows)
            self.single_rows = []
            self.gid_parts.append(np.array(gids, dtype=np.int64))
            self.line_parts.append(np.array(numbers, dtype=np.int64))
            self.value_parts.append(np.array(values, dtype=float).reshape(len(gids), -1))
            self.start_parts.append(np.array(starts, dtype=bool))

    # -- the end ---------------------------------------------------------------

    def finish(self):
        """The checks that need the whole file: points and a header at all."""
        if not self.content_seen:
            raise InputError("no points in the file", file=self.path)
        if self.columns is None and not self.stopped:
            if self.unsniffed:
                self.delimiter, self.decimal_comma = sniff_separator(
                    [text for _, text in self.unsniffed])
                pending, self.unsniffed = self.unsniffed, []
                self._until_header([n for n, _ in pending], [text for _, text in pending])
            if self.columns is None and not self.stopped:
                raise InputError("no line with coordinates (x y z)", file=self.path,
                                 line=self.first_row_line)
        self._compact()

    def _compact(self):
        """Join the stored parts into one array each."""
        self._flush_single_rows()
        if len(self.gid_parts) > 1:
            self.gid_parts = [np.concatenate(self.gid_parts)]
            self.line_parts = [np.concatenate(self.line_parts)]
            self.value_parts = [np.concatenate(self.value_parts)]
            self.start_parts = [np.concatenate(self.start_parts)]

    def measurements(self, diagnostics):
        """The :class:`Measurements` of the rows read, each plane checked."""
        path = self.path
        if not self.group_labels:
            raise InputError("no points in the file", file=path)
        self._compact()
        gids, lines = self.gid_parts[0], self.line_parts[0]
        values, starts = self.value_parts[0], self.start_parts[0]
        unlabelled = [g for g, label in enumerate(self.group_labels) if label is None]
        if self.section is not None and unlabelled:
            first = int(lines[np.isin(gids, unlabelled)].min())
            raise InputError("points before the first feature label line", file=path,
                             line=first)
        scale = self.scale()
        order = np.argsort(gids, kind="stable")
        counts = np.bincount(gids, minlength=len(self.group_labels))
        bounds = np.concatenate([[0], np.cumsum(counts)]).tolist()
        xyz = values[order, :3]
        xyz *= scale
        ijk = values[order, 3:6] if "i" in self.columns else None
        given = None
        if ijk is not None:
            given = np.add.reduceat(ijk.any(axis=1), bounds[:-1]) > 0
        ordered_lines = lines[order].tolist()
        file_label = label_from_name(path, pose_in_name=self.pose is None)
        planes, zero_vectors = [], []   # zero_vectors: the label named in that warning, or None
        for g, ((row_pose, _), label) in enumerate(zip(self.index, self.group_labels)):
            a, b = bounds[g], bounds[g + 1]
            plane_ijk = None if ijk is None else ijk[a:b]
            zero_vectors.append(None)
            if plane_ijk is not None and not given[g]:
                zero_vectors[-1] = label or "the points"
                plane_ijk = None
            planes.append(PlanePoints(pose=row_pose, label=file_label if label is None else label,
                                      xyz=xyz[a:b], ijk=plane_ijk, lines=ordered_lines[a:b],
                                      source=path))
        out = Measurements(diagnostics=diagnostics)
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
        self._warn_blocks(planes, gids, lines, starts, diagnostics)
        return out

    def _warn_blocks(self, planes, gids, lines, starts, diagnostics):
        """Warn of a plane given as two or more whole blocks (see :data:`MIN_BLOCK_POINTS`)."""
        first_rows = np.flatnonzero(starts)
        last_rows = np.concatenate([first_rows[1:] - 1, [len(gids) - 1]])
        block_gids = gids[first_rows]
        block_sizes = last_rows - first_rows + 1
        by_group = np.argsort(block_gids, kind="stable")
        blocks_of = np.bincount(block_gids, minlength=len(planes))
        offsets = np.concatenate([[0], np.cumsum(blocks_of)[:-1]])
        smallest = np.minimum.reduceat(block_sizes[by_group], offsets)
        for g in np.flatnonzero((blocks_of > 1) & (smallest >= MIN_BLOCK_POINTS)):
            mine = by_group[offsets[g]:offsets[g] + blocks_of[g]]
            plane = planes[g]
            label = self.group_labels[g]
            what = (f"pose {plane.pose}, " if plane.pose is not None else "") + \
                f"plane {label}"
            blocks = [(int(lines[first_rows[b]]), int(lines[last_rows[b]])) for b in mine]
            spans = [f"{first}-{last}" for first, last in blocks]
            spans = ", ".join(spans[:-1]) + " and " + spans[-1]
            diagnostics.warn(f"{what} is given in {len(mine)} separate blocks (lines {spans}), "
                             f"each a whole plane of {MIN_BLOCK_POINTS} or more points: they "
                             f"are read as one plane of {len(plane.xyz)} points (a plane "
                             f"measured again, pasted with the same pose number?); "
                             f"{_blocks_agreement(np.array(plane.lines), plane.xyz, blocks)}",
                             file=self.path, line=blocks[1][0])


#: Blocks of one plane whose points lie this many times their own scatter (and this
#: many mm, a few probe noises) off each other's plane disagree: not one plane twice.
BLOCKS_DISAGREE_FACTOR = 10.0
BLOCKS_DISAGREE_MM = 0.005


def _blocks_agreement(lines, xyz, blocks):
    """Whether the ``blocks`` ``[(first line, last line)]`` of one plane's points
    ``xyz`` (n, 3), mm, read from ``lines`` (n,) lie on one plane: the words for the
    warning.

    Each block after the first is compared with the first block's own plane
    (least squares): the RMS distance of its points from it, mm, against the
    first block's own scatter.
    """
    first = xyz[(lines >= blocks[0][0]) & (lines <= blocks[0][1])]
    centre = first.mean(axis=0)
    _, s, vt = np.linalg.svd(first - centre, full_matrices=False)
    if not s[1] > 0:
        return "the first block defines no plane to compare the others with"
    own = float(s[2] / np.sqrt(len(first)))
    worst = max(((float(np.sqrt(np.mean(((xyz[(lines >= a) & (lines <= b)] - centre)
                                          @ vt[2]) ** 2))), a, b) for a, b in blocks[1:]))
    off, a, b = worst
    if off > max(BLOCKS_DISAGREE_FACTOR * own, BLOCKS_DISAGREE_MM):
        return (f"the blocks disagree: lines {a}-{b} lie {off:.3g} mm (RMS) off the plane of "
                f"lines {blocks[0][0]}-{blocks[0][1]}, whose own points scatter "
                f"{own:.2g} mm; the plane merged from them is wrong: keep one block, or "
                f"give the other its own pose")
    return (f"the blocks agree (lines {a}-{b} lie {off:.2g} mm RMS off the plane of lines "
            f"{blocks[0][0]}-{blocks[0][1]})")


def file_table_kind(path):
    """:func:`project_table_kind` of a file's header; None when it is not one.

    For choosing the files of a folder. The header is found as
    :func:`read_points_csv` finds it (the first line of more than one field: a
    title line before it is passed over), and the file is read no further. A
    file that cannot be read, or whose header is no such table's, gives None
    (its reader then says what is wrong).
    """
    try:
        try:
            parser = _parse(path, None, None, None, latin1=False, header_only=True)
        except NotUtf8:
            parser = _parse(path, None, None, None, latin1=True, header_only=True)
    except InputError:
        return None
    return None if parser.header_fields is None else project_table_kind(parser.header_fields)


#: A block of a plane's rows this long is a plane measurement on its own (a plane
#: needs three points): two or more such blocks of one plane of one pose are warned of.
#:
#: Telling a shuffled file from a plane given twice (a re-measured plane pasted
#: with the same pose number, which would be merged into one wrong plane): the
#: reader warns when a group's rows form two or more blocks and EVERY block has
#: :data:`MIN_BLOCK_POINTS` or more points, each block then being a plane
#: measurement on its own. Shuffled rows break a group into many short blocks
#: (mostly single rows), and a group whose blocks are all that long is all but
#: contiguous, which a shuffle almost never gives (in 20000 random shuffles:
#: 0.15 % of those of one pose's 3 planes of 8 points, none of 3 planes of 4 or
#: 20 points, nor of 9 or 21 planes of 8 points); a plane
#: whose last point came after other rows (a block of 1 or 2) is no second
#: measurement either. (A block copied unchanged is also refused when the planes
#: are fitted: ``engine.measure.planes`` refuses a point given twice.)
MIN_BLOCK_POINTS = 3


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
    digits = value.lstrip("+").split(".")[0].lstrip("0")
    if not re.fullmatch(r"\+?\d+(\.0*)?", value) or len(digits) > 10 or \
            int(value.split(".")[0]) > MAX_POSE:
        raise InputError(f"pose {quoted(value)} is not a whole number from 0 to {MAX_POSE}",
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
