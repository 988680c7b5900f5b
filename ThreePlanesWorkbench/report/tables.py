"""The paper's two tables (Ji, Sun, Yu, section V) from a calibration, as rows and as text.

- Table I: per link, the ten parameters ``Px Py Pz Bx By Bz ux uy uz l``,
  nominal against identified (mm; u unitless), with the standard deviation
  and, when the truth is known (a digital twin), the true value.
- Table II: the RMS of the pose errors before and after calibration, per
  pose variable: x, y, z in micrometres and phi, theta, psi in arc-minutes.

Pose errors come in as ``(K, 6)`` arrays, reached minus desired, in the
units of :func:`ThreePlanesWorkbench.engine.verify.verification.pose_errors`:
``x, y, z`` in micrometres and ``phi, theta, psi`` in arc-minutes. This
module only summarises; it computes no kinematics.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import (LINKS, REPORT_ANGLE_UNIT, REPORT_LENGTH_UNIT,
                                            factors_from_report_units)
from ThreePlanesWorkbench.engine.robot.params import LINK_PARAMETER_NAMES
from ThreePlanesWorkbench.engine.verify.verification import COMPONENTS as POSE_VARIABLES
from ThreePlanesWorkbench.engine.verify.verification import UNITS as REPORT_UNITS


#: Unit of each of a link's ten parameters: the joint centres P (in {p}) and B (in {b}) and
#: the length l in mm; the track direction u is a unit vector, its components have none.
PARAMETER_UNITS = {"Px": "mm", "Py": "mm", "Pz": "mm", "Bx": "mm", "By": "mm", "Bz": "mm",
                   "ux": "1", "uy": "1", "uz": "1", "l": "mm"}


def parameter_meaning(name, link):
    """What parameter ``name`` (``LINK_PARAMETER_NAMES``) of ``link`` (1-based) is, in words."""
    if name == "l":
        return f"length of link {link}"
    axis = name[1].upper()
    return {"P": f"platform joint {link}, {axis} in {{p}}",
            "B": f"carriage joint {link} at home, {axis} in {{b}}",
            "u": f"track {link} direction, {axis} component"}[name[0]]


def rms(errors):
    """Root mean square over poses of ``(K, 6)`` errors, per variable (same units)."""
    errors = np.asarray(errors, dtype=float).reshape(-1, 6)
    if errors.shape[0] == 0:
        raise ValueError("no pose errors to summarise")
    return np.sqrt(np.mean(errors ** 2, axis=0))


def table_one_rows(nominal, identified, std=None, truth=None, links=None):
    """Rows ``(link, name, nominal, identified, std|None, truth|None)`` of Table I.

    ``nominal``, ``identified``, ``truth``: RobotParameters; ``std``: the 60
    standard deviations in :meth:`RobotParameters.to_vector` order. ``links``
    are 1-based link numbers (all six by default).
    """
    nominal_v = nominal.to_vector().reshape(LINKS, 10)
    identified_v = identified.to_vector().reshape(LINKS, 10)
    std_v = None if std is None else np.asarray(std, dtype=float).reshape(LINKS, 10)
    truth_v = None if truth is None else truth.to_vector().reshape(LINKS, 10)
    rows = []
    for link in links or range(1, LINKS + 1):
        i = link - 1
        for k, name in enumerate(LINK_PARAMETER_NAMES):
            rows.append((link, name, float(nominal_v[i, k]), float(identified_v[i, k]),
                         None if std_v is None else float(std_v[i, k]),
                         None if truth_v is None else float(truth_v[i, k])))
    return rows


def table_one_header(with_std, with_truth):
    header = ["link", "parameter", "nominal", "identified"]
    if with_std:
        header.append("std")
    if with_truth:
        header += ["truth", "identified - truth"]
    return header


def table_one_cells(rows):
    """Table I as strings (header first): mm to 4 decimals, std and truth errors to 1e-5 mm."""
    with_std = any(r[4] is not None for r in rows)
    with_truth = any(r[5] is not None for r in rows)
    out = [table_one_header(with_std, with_truth)]
    for link, name, nom, ident, sd, true in rows:
        cells = [str(link), _symbol(name, link), _fixed(nom, 4), _fixed(ident, 4)]
        if with_std:
            cells.append("" if sd is None else _fixed(sd, 5))
        if with_truth:
            cells += ["" if true is None else _fixed(true, 4),
                      "" if true is None else _fixed(ident - true, 5, sign=True)]
        out.append(cells)
    return out


def table_two_rows(errors_before, errors_after):
    """Rows ``(variable, unit, rms_before, rms_after)`` of Table II (um, arc-minutes)."""
    before = rms(errors_before)
    after = rms(errors_after)
    return [(name, unit, float(b), float(a))
            for name, unit, b, a in zip(POSE_VARIABLES, REPORT_UNITS, before, after)]


def worst_rms_text(errors_before, errors_after, kind, length_unit=REPORT_LENGTH_UNIT,
                   angle_unit=REPORT_ANGLE_UNIT):
    """One line: the largest RMS position and angle errors before and after, over the
    poses ``kind`` names; ``length_unit``, ``angle_unit``: (name, factor from mm / deg)."""
    rows = table_two_rows(errors_before, errors_after)
    lf, af = factors_from_report_units(length_unit, angle_unit)

    def worst(group, column):
        return max(r[column] for r in group)
    position, angle = rows[:3], rows[3:]
    return (f"Worst RMS over the {kind}: position {worst(position, 2) * lf:.4g} -> "
            f"{worst(position, 3) * lf:.4g} {length_unit[0]}, angle {worst(angle, 2) * af:.4g}"
            f" -> {worst(angle, 3) * af:.4g} {angle_unit[0]} (nominal -> identified).")


def table_two_cells(rows):
    out = [["pose variable", "unit", "pre-calibration", "post-calibration"]]
    out += [[name, unit, f"{b:.4f}", f"{a:.4f}"] for name, unit, b, a in rows]
    return out


def format_text_table(cells, title=None):
    """A plain-text table with aligned columns (numbers right-aligned)."""
    widths = [max(len(row[c]) for row in cells) for c in range(len(cells[0]))]

    def line(row):
        parts = []
        for c, text in enumerate(row):
            numeric = _is_number(text)
            parts.append(text.rjust(widths[c]) if numeric else text.ljust(widths[c]))
        return "  ".join(parts).rstrip()

    lines = [title] if title else []
    lines.append(line(cells[0]))
    lines.append("  ".join("-" * w for w in widths))
    lines += [line(row) for row in cells[1:]]
    return "\n".join(lines)


def _fixed(value, decimals, sign=False):
    """Fixed-point text without a minus sign on a value that rounds to zero."""
    text = f"{value:+.{decimals}f}" if sign else f"{value:.{decimals}f}"
    if float(text) == 0.0:
        text = f"{0.0:+.{decimals}f}" if sign else f"{0.0:.{decimals}f}"
    return text


def _symbol(name, link):
    """``Px`` -> ``P4x``, ``ux`` -> ``u4x``, ``l`` -> ``l4`` (the paper's notation)."""
    return f"{name[0]}{link}{name[1:]}"


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True
