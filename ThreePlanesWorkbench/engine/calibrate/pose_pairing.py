"""Measured poses paired with their motor displacements (SPEC.md section 2): which poses
are home, which displacements are left out, and the files to name when one is missing.

Displacements in mm from home, one row of six per pose.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.tables import row_lines
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.robot.kinematics import outside_stroke_text


def motors_table(motors):
    """``{pose: h (6,)}`` from a dict or from ``(pose_numbers, h)`` as ``read_motors`` returns."""
    if isinstance(motors, dict):
        return {int(p): np.asarray(h, dtype=float).reshape(LINKS) for p, h in motors.items()}
    numbers, h = motors
    return {int(p): np.asarray(row, dtype=float).reshape(LINKS) for p, row in zip(numbers, h)}


def pair_poses(measurements, motors, motors_source=None, stroke=None, diagnostics=None):
    """Pose numbers measured and their displacements: ``(poses, h (K, 6), is_home (K,))``.

    SPEC.md section 2: pose 0 is home (its displacements, if given, must be
    zero) and so is every pose whose six displacements are zero. A measured
    pose without displacements is an :class:`InputError`; displacements
    without measurements are warned about and left out, and so are
    displacements outside ``stroke`` ((6, 2) mm, the nominal's), which the
    robot cannot have made unless the stroke or the file is wrong (both told
    to ``diagnostics``, see ``core.diagnostics``).
    """
    diagnostics = collector(diagnostics)
    table, lines = motors_table(motors), row_lines(motors)
    measured = measurements.poses()
    if 0 in table and np.any(table[0] != 0.0):
        raise InputError("pose 0 is the home measurement, but its motor displacements are "
                         f"not all zero ({', '.join(f'{v:g}' for v in table[0])})",
                         file=motors_source, line=lines.get(0))
    missing = [p for p in measured if p != 0 and p not in table]
    if missing:
        shown = ", ".join(str(p) for p in missing[:5]) + (", ..." if len(missing) > 5 else "")
        raise InputError(f"no motor displacements for measured pose(s) {shown}",
                         file=motors_source)
    unmeasured = sorted(set(table) - set(measured))
    if unmeasured:
        shown = ", ".join(str(p) for p in unmeasured[:5]) + (", ..." if len(unmeasured) > 5
                                                             else "")
        diagnostics.warn(f"motor displacements of pose(s) {shown} have no probe points and are not used",
                         file=motors_source)
    h = np.array([table.get(p, np.zeros(LINKS)) for p in measured]).reshape(-1, LINKS)
    if stroke is not None:
        outside = np.argwhere((h < stroke[:, 0]) | (h > stroke[:, 1]))
        if len(outside):
            k, j = outside[0]
            more = f" ({len(outside)} displacements in all)" if len(outside) > 1 else ""
            diagnostics.warn(outside_stroke_text(measured[k], j, h[k, j], stroke[j]) + more,
                             file=motors_source, line=lines.get(measured[k]))
    is_home = np.array([p == 0 or not np.any(h[k]) for k, p in enumerate(measured)], dtype=bool)
    if not is_home.any():
        # The probe points lack it: they are the file to fix (or the motors file, if a
        # measured pose's displacements were meant to be zero).
        raise InputError("no home measurement: pose 0, or a pose whose motor displacements "
                         "are all zero, must be measured",
                         file=points_files(measurements) or motors_source)
    return measured, h, is_home


def points_files(measurements):
    """The probe points' files, for messages: ``a.csv`` or ``p_0.dmi, p_1.dmi, ... (13 files)``."""
    files = sorted({pp.source for pp in measurements.planes if pp.source})
    if len(files) > 3:
        return f"{', '.join(files[:2])}, ... ({len(files)} files)"
    return ", ".join(files) or None


__all__ = ["motors_table", "pair_poses", "points_files"]
