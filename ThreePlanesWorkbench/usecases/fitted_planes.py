"""The fitted planes of a campaign as the ``planes`` command writes them: one row per plane.

Row columns (SPEC.md section 3): ``pose,plane,x,y,z,i,j,k,points,flatness,rms`` (a point
on the plane and its outward unit normal in {m}, the number of points, least-squares
flatness and RMS residual, mm), then :data:`EXTRA_COLUMNS`: ``minimum_zone`` (exact
minimum-zone flatness, mm), ``u_normal`` (standard uncertainty of the normal's
direction, deg) and ``u_offset`` (of the plane's position along its normal, mm), both
from the plane's own residuals (NaN with 3 points: no degrees of freedom). A plane given
only as a fitted feature has ``points`` 0 and NaN statistics.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes

EXTRA_COLUMNS = ("minimum_zone", "u_normal", "u_offset")


def fitted_planes(measurements, diagnostics=None):
    """``{pose: {label: PlaneFit}}`` of every plane of ``measurements``; a plane whose
    outward side nothing tells (no probe vectors, no other plane) is a diagnostic naming
    its file and line, as its normal's sign is then only a convention."""
    diagnostics = collector(diagnostics)
    fits = measured_planes(measurements, diagnostics=diagnostics)
    given = measurements.by_pose()
    for pose, planes in fits.items():
        for label, fit in planes.items():
            if not fit.oriented:
                source, line = given[pose][label].where(0)
                diagnostics.warn(f"pose {pose}, plane {label}: no probe vectors and no other "
                                 "plane to tell the outward side; the normal's sign is a "
                                 "convention (largest component positive)",
                                 file=source, line=line)
    return fits


def plane_rows(fits):
    """Table rows (``PLANE_COLUMNS`` + :data:`EXTRA_COLUMNS`) of ``{pose: {label: PlaneFit}}``."""
    rows = []
    for pose, planes in fits.items():
        for label, fit in planes.items():
            rows.append([int(pose), label, *map(float, fit.point), *map(float, fit.normal),
                         int(fit.n_points), float(fit.flatness), float(fit.rms),
                         float(fit.minimum_zone_flatness), float(np.degrees(fit.normal_std)),
                         float(fit.offset_std)])
    return rows


__all__ = ["EXTRA_COLUMNS", "fitted_planes", "plane_rows"]
