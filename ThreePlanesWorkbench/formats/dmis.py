"""DMIS programs and results (``.dmi``, ``.dmo``, ``.dms``; ANSI/DMIS 105) as probe points.

One file is one pose (SPEC.md section 2). What is read:

- ``UNITS/MM|CM|METER|INCH|FEET,...`` (lengths converted to mm; mm when absent,
  or the user's ``units``);
- ``F(lbl)=FEAT/PLANE,CART,x,y,z,i,j,k`` (nominal plane, kept as
  ``PlanePoints.nominal``) and ``FA(lbl)=FEAT/PLANE,...`` (the measured, fitted
  plane: ``PlanePoints.fitted``, enough for the frame without points);
- ``MEAS/PLANE,F(lbl),n`` ... ``PTMEAS/CART,x,y,z[,i,j,k]`` ... ``ENDMES``: the
  probe points (other statements, e.g. ``GOTO``, may stand between);
- ``F(p)=FEAT/POINT``, ``FA(p)=FEAT/POINT`` and ``MEAS/POINT`` blocks, used by
  ``CONST/PLANE,F(lbl),BF,FA(p1),FA(p2),...`` (a plane best-fitted to point
  features);
- other features (circles, cylinders...) are listed in ``Measurements.others``.

Syntax as real files write it: ``$$`` comments, a trailing ``$`` continuing a
statement, spaces around ``=``, ``/`` and commas, ``+`` signs, keywords in any
case, ``ENDFIL`` ending the file. The i,j,k of PTMEAS and FEAT are outward
normals.
"""

import re
from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector, gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import MM_PER_INCH
from ThreePlanesWorkbench.formats.plane_checks import check_plane, silent_planes
from ThreePlanesWorkbench.core.points import (Measurements, OtherFeature, PlanePoints,
                                               feature_kind)
from ThreePlanesWorkbench.formats.file_names import pose_from_name
from ThreePlanesWorkbench.formats.length_units import resolve_units, unit_scale
from ThreePlanesWorkbench.formats.numbers import parse_number
from ThreePlanesWorkbench.formats.text import check_line_length, read_text, split_lines

#: DMIS length units -> mm.
DMIS_UNITS = {"mm": 1.0, "cm": 10.0, "meter": 1000.0, "m": 1000.0, "inch": MM_PER_INCH,
              "feet": 12 * MM_PER_INCH}

_LABELLED = re.compile(r"\s*([A-Za-z]{1,3})\s*\(\s*([^()]*?)\s*\)\s*=\s*(.*)", re.S)
_MAJOR = re.compile(r"\s*([A-Za-z][A-Za-z0-9_]*)\s*(?:/\s*(.*))?", re.S)
_REFERENCE = re.compile(r"([A-Za-z]{1,3})\s*\(\s*([^()]*?)\s*\)")


@dataclass
class Statement:
    line: int
    label_type: str  # 'F', 'FA', ... or '' for an unlabelled statement
    label: str
    major: str  # upper case
    args: list


@dataclass
class DmisFile:
    """What a DMIS file says, before it becomes planes (all lengths in mm).

    ``nominal``/``actual``: ``{label: (kind, line, values)}`` from FEAT
    statements of F and FA labels (values: the numbers x,y,z[,i,j,k] of a
    PLANE or POINT, the argument strings of other features); ``measured``: ``{label: (kind, line,
    [(line, xyz, ijk or None), ...])}`` from MEAS blocks; ``constructed``:
    ``{label: (line, [(label_type, label), ...])}`` from ``CONST/PLANE ... BF``.
    """

    path: str
    nominal: dict = field(default_factory=dict)
    actual: dict = field(default_factory=dict)
    measured: dict = field(default_factory=dict)
    constructed: dict = field(default_factory=dict)


def read_dmis(path, units=None, pose=None, diagnostics=None):
    """Read the planes of one DMIS file (one pose) into :class:`Measurements`.

    ``units`` applies when the file has no UNITS statement (one that
    contradicts it is an error); ``pose`` overrides the pose number taken from
    the file name. Raises :class:`InputError` naming the file and line. The
    result carries the diagnostics, also given to ``diagnostics``.
    """
    diagnostics = gathering(diagnostics)
    dmis = parse_dmis(path, units, diagnostics)
    out = Measurements(diagnostics=diagnostics)
    labels = {}
    for table in (dmis.nominal, dmis.actual, dmis.measured):
        for label, (kind, line, _) in table.items():
            labels.setdefault(label, (kind, line))
    for label, (line, _) in dmis.constructed.items():
        labels.setdefault(label, ("PLANE", line))
    planes = []
    for label, (kind, line) in labels.items():
        kinds = {t[label][0] for t in (dmis.nominal, dmis.actual, dmis.measured) if label in t}
        if kinds - {"PLANE"} and (kinds & {"PLANE"} or label in dmis.constructed):
            raise InputError(f"feature {label} is both a PLANE and a "
                             f"{'/'.join(sorted(kinds - {'PLANE'}))}", file=path, line=line)
        if "PLANE" not in kinds and label not in dmis.constructed:
            out.others.append(OtherFeature(None, label, feature_kind(kind), path, line))
            continue
        plane = _plane(dmis, label, diagnostics)
        if plane is None:
            out.others.append(OtherFeature(None, label, "a PLANE with only its nominal F() "
                                           "definition (not measured)", path, line))
            continue
        planes.append(plane)
    if not planes:
        found = ", ".join(f"{o.label} ({o.kind})" for o in out.others) or "no features"
        raise InputError(f"no measured plane in the file (found: {found})", file=path)
    file_pose = pose_from_name(path, pose)
    clean = silent_planes([plane for plane, _ in planes])  # at once; the others one by one
    for k, (plane, fitted_line) in enumerate(planes):
        plane.pose = file_pose
        if k in clean:
            plane.ijk = clean[k]
        else:
            check_plane(plane, fitted_line=fitted_line, diagnostics=diagnostics)
        out.add(plane)
    for other in out.others:
        other.pose = file_pose
    return out


def _plane(dmis, label, diagnostics):
    """``(PlanePoints, fitted_line)`` of a plane label, or None for a nominal-only plane."""
    path = dmis.path
    nominal = dmis.nominal.get(label)
    actual = dmis.actual.get(label)
    points = []
    if label in dmis.measured:
        if label in dmis.constructed:
            raise InputError(f"plane {label} is both measured (line {dmis.measured[label][1]})"
                             " and constructed", file=path, line=dmis.constructed[label][0])
        points = dmis.measured[label][2]
    elif label in dmis.constructed:
        points = [_point_feature(dmis, ref, dmis.constructed[label][0])
                  for ref in dmis.constructed[label][1]]
    if not points and actual is None:
        return None
    with_ijk = bool(points) and all(p[2] is not None for p in points)
    if points and not with_ijk and any(p[2] is not None for p in points):
        diagnostics.warn(f"only some points of plane {label} have probe vectors: vectors ignored",
                         file=path, line=points[0][0])
    plane = PlanePoints(
        pose=0, label=label,
        xyz=np.array([p[1] for p in points], dtype=float).reshape(-1, 3),
        ijk=np.array([p[2] for p in points], dtype=float) if with_ijk else None,
        lines=[p[0] for p in points], source=path,
        fitted=(np.array(actual[2][:3]), np.array(actual[2][3:6])) if actual else None,
        nominal=(np.array(nominal[2][:3]), np.array(nominal[2][3:6])) if nominal else None)
    return plane, actual[1] if actual else None


def _point_feature(dmis, ref, line):
    """``(line, xyz, ijk or None)`` of the measured point feature ``ref`` of a CONST."""
    _, label = ref
    if label in dmis.actual and dmis.actual[label][0] == "POINT":
        _, at, values = dmis.actual[label]
        return at, values[:3], values[3:6] if len(values) == 6 else None
    if label in dmis.measured and dmis.measured[label][0] == "POINT":
        _, at, pts = dmis.measured[label]
        if len(pts) != 1:
            raise InputError(f"point feature {label} was measured with {len(pts)} points, "
                             "not one", file=dmis.path, line=at)
        return pts[0]
    raise InputError(f"CONST/PLANE uses {label}, which is not a measured point feature "
                     f"(no FA({label})=FEAT/POINT nor MEAS/POINT)", file=dmis.path, line=line)


def parse_dmis(path, units=None, diagnostics=None):
    """The features and measurements of a DMIS file, as a :class:`DmisFile`."""
    diagnostics = collector(diagnostics)
    dmis = DmisFile(path)
    scale = resolve_units(None, units)
    block = None  # (kind, label, line, points) inside MEAS ... ENDMES
    for st in _statements(read_text(path), path):
        major = st.major
        if major == "ENDFIL":
            break
        if major == "UNITS":
            if not st.args or not st.args[0]:
                raise InputError("UNITS without a length unit", file=path, line=st.line)
            declared = unit_scale(st.args[0], file=path, line=st.line, known=DMIS_UNITS)
            scale = resolve_units(declared, units, file=path, line=st.line)
        elif major == "FEAT" and st.label_type in ("F", "FA"):
            kind, values = _feature(st, scale, path)
            table = dmis.nominal if st.label_type == "F" else dmis.actual
            if st.label in table and table[st.label][2] != values:
                raise InputError(f"{st.label_type}({st.label}) is defined twice, differently "
                                 f"(first on line {table[st.label][1]})", file=path,
                                 line=st.line)
            table.setdefault(st.label, (kind, st.line, values))
        elif major == "MEAS":
            if block is not None:
                raise InputError(f"MEAS inside the MEAS block of line {block[2]} (no ENDMES "
                                 "before it)", file=path, line=st.line)
            block = _meas(st, path)
        elif major in ("PTMEAS", "PTMEA"):
            if block is None:
                raise InputError("PTMEAS outside a MEAS ... ENDMES block", file=path,
                                 line=st.line)
            block[3].append(_ptmeas(st, scale, path))
        elif major == "ENDMES":
            if block is None:
                raise InputError("ENDMES without MEAS", file=path, line=st.line)
            kind, label, line, points, declared = block
            if kind == "PLANE" and not points:
                raise InputError(f"the MEAS block of plane {label} has no PTMEAS points",
                                 file=path, line=line)
            if declared is not None and declared != len(points):
                diagnostics.warn(f"MEAS/{kind} of F({label}) announces {declared} points, its block has "
                                 f"{len(points)}", file=path, line=line)
            if label in dmis.measured:
                raise InputError(f"F({label}) is measured twice (first on line "
                                 f"{dmis.measured[label][1]}): one measurement per feature "
                                 "and file", file=path, line=line)
            dmis.measured[label] = (kind, line, points)
            block = None
        elif major == "CONST" and len(st.args) >= 3 and st.args[0].upper() == "PLANE":
            target = _reference(st.args[1], path, st.line)
            if st.args[2].upper() == "BF":
                refs = [_reference(a, path, st.line) for a in st.args[3:] if a]
                dmis.constructed[target[1]] = (st.line, refs)
    if block is not None:
        raise InputError(f"the MEAS block of F({block[1]}) has no ENDMES", file=path,
                         line=block[2])
    return dmis


def _statements(text, path):
    """Statements with their first line: comments removed, continuations joined."""
    statements, pending, start = [], None, None
    for number, raw in enumerate(split_lines(text), start=1):
        check_line_length(raw, path, number)
        code = _without_comment(raw).rstrip()
        continued = code.endswith("$")
        if continued:
            code = code[:-1]
        if pending is None:
            if not code.strip() and not continued:
                continue
            pending, start = code, number
        else:
            pending += code
        if not continued:
            statements.append(_statement(pending, start, path))
            pending = None
    if pending is not None and pending.strip():
        statements.append(_statement(pending, start, path))
    return [s for s in statements if s is not None]


def _without_comment(line):
    """The line up to a ``$$`` that is not inside a quoted text."""
    if "$$" not in line:
        return line
    if "'" not in line:
        return line[:line.index("$$")]
    quoted = False
    for k, ch in enumerate(line):
        if ch == "'":
            quoted = not quoted
        elif not quoted and line.startswith("$$", k):
            return line[:k]
    return line


def _statement(text, line, path):
    label_type, label, body = "", "", text
    m = _LABELLED.fullmatch(text)
    if m:
        label_type, label, body = m.group(1).upper(), m.group(2), m.group(3)
    m = _MAJOR.fullmatch(body)
    if m is None:
        if label_type:
            raise InputError(f"{label_type}({label}) = is not followed by a statement",
                             file=path, line=line)
        return None  # free text (e.g. a header line of some writers): not a statement
    args = _split_args(m.group(2) or "")
    return Statement(line, label_type, label, m.group(1).upper(), args)


def _split_args(text):
    """Comma-separated arguments, commas inside quotes or parentheses kept."""
    if "'" not in text and "(" not in text and ")" not in text:
        args = [arg.strip() for arg in text.split(",")]  # nothing kept together
        return args if any(args) else []
    args, depth, quoted, current = [], 0, False, []
    for ch in text:
        if ch == "'":
            quoted = not quoted
        elif not quoted and ch == "(":
            depth += 1
        elif not quoted and ch == ")":
            depth = max(depth - 1, 0)
        elif not quoted and depth == 0 and ch == ",":
            args.append("".join(current).strip())
            current = []
            continue
        current.append(ch)
    args.append("".join(current).strip())
    return args if any(args) else []


def _reference(arg, path, line):
    m = _REFERENCE.fullmatch(arg.strip())
    if m is None:
        raise InputError(f"{arg!r} is not a feature label like F(NAME) or FA(NAME)",
                         file=path, line=line)
    return m.group(1).upper(), m.group(2)


def _numbers(args, count, what, path, line):
    if len(args) < count:
        raise InputError(f"{what} has {len(args)} values, expected {count}", file=path,
                         line=line)
    names = "xyzijk"
    return [parse_number(a, f"{what} {names[k] if k < 6 else k + 1}", path, line)
            for k, a in enumerate(args[:count])]


def _coordinates(args, what, path, line):
    if not args or args[0].upper() != "CART":
        got = args[0] if args else "nothing"
        raise InputError(f"{what}: only CART coordinates are read, not {got!r}", file=path,
                         line=line)
    return args[1:]


def _feature(st, scale, path):
    """``(kind, values)`` of a FEAT statement; lengths scaled to mm."""
    if not st.args:
        raise InputError("FEAT without a feature type", file=path, line=st.line)
    kind = st.args[0].upper()
    what = f"{st.label_type}({st.label})=FEAT/{kind}"
    if kind == "PLANE":
        values = _numbers(_coordinates(st.args[1:], what, path, st.line), 6, what, path,
                          st.line)
    elif kind == "POINT":
        coords = _coordinates(st.args[1:], what, path, st.line)
        values = _numbers(coords, 6 if len(coords) >= 6 else 3, what, path, st.line)
    else:
        return kind, tuple(st.args[1:])  # not a plane: kept as written, for reference
    values[:3] = [v * scale for v in values[:3]]
    return kind, values


def _meas(st, path):
    if len(st.args) < 2:
        raise InputError("MEAS needs a feature type and a label, e.g. MEAS/PLANE,F(PLN1),4",
                         file=path, line=st.line)
    _, label = _reference(st.args[1], path, st.line)
    declared = None
    if len(st.args) > 2 and re.fullmatch(r"\+?\d+", st.args[2]):
        declared = int(st.args[2])
    return st.args[0].upper(), label, st.line, [], declared


def _ptmeas(st, scale, path):
    coords = _coordinates(st.args, "PTMEAS", path, st.line)
    numbers = [a for a in coords if a]
    count = 6 if len(numbers) >= 6 else 3
    values = _numbers(numbers, count, "PTMEAS", path, st.line)
    xyz = [v * scale for v in values[:3]]
    return st.line, xyz, values[3:6] if count == 6 else None
