"""Probe points in the SPEC's CSV: ``pose,plane,x,y,z[,i,j,k]`` (mm, {m})."""

import csv
import io
import math

import numpy as np

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.points import Measurements, PlanePoints


def read_points_csv(path):
    """Read a SPEC points CSV into :class:`Measurements` (labels as written)."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=path) from None
    rows = [(n, row) for n, row in enumerate(csv.reader(io.StringIO(text)), start=1)
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    if not rows:
        raise InputError("the file is empty", file=path)
    header_line, header = rows[0]
    names = [h.strip().lower() for h in header]
    for col in ("pose", "plane", "x", "y", "z"):
        if col not in names:
            raise InputError(f"header has no column {col!r} (expected pose,plane,x,y,z[,i,j,k])",
                             file=path, line=header_line)
    has_ijk = all(c in names for c in ("i", "j", "k"))
    cols = ["x", "y", "z"] + (["i", "j", "k"] if has_ijk else [])
    groups = {}
    for line, row in rows[1:]:
        if len(row) < len(names):
            raise InputError(f"{len(row)} fields, expected {len(names)}", file=path, line=line)
        pose_text = row[names.index("pose")].strip()
        try:
            pose = int(pose_text)
        except ValueError:
            raise InputError(f"pose {pose_text!r} is not an integer", file=path,
                             line=line) from None
        label = row[names.index("plane")].strip()
        if not label:
            raise InputError("empty plane label", file=path, line=line)
        values = []
        for col in cols:
            text_value = row[names.index(col)].strip()
            try:
                v = float(text_value)
            except ValueError:
                raise InputError(f"{col} = {text_value!r} is not a number", file=path,
                                 line=line) from None
            if not math.isfinite(v):
                raise InputError(f"{col} = {text_value!r} is not finite", file=path, line=line)
            values.append(v)
        groups.setdefault((pose, label.lower()), (label, []))[1].append((line, values))
    if not groups:
        raise InputError("no points after the header", file=path, line=header_line)
    out = Measurements()
    for (pose, _), (label, entries) in groups.items():
        data = np.array([v for _, v in entries])
        out.add(PlanePoints(pose=pose, label=label, xyz=data[:, :3],
                            ijk=data[:, 3:6] if has_ijk else None,
                            lines=[n for n, _ in entries], source=path))
    return out


def write_points_csv(path, measurements):
    """Write :class:`Measurements` as a SPEC points CSV (with i,j,k when all have them)."""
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
