"""``planes --points F [--planes MAP] --out planes.csv``: fit every plane of every pose.

One row per plane (SPEC.md section 3): ``pose,plane,x,y,z,i,j,k,points,flatness,rms``
(a point on the plane and its outward unit normal in {m}, the number of points,
least-squares flatness and RMS residual, mm), followed by three more columns:
``minimum_zone`` (exact minimum-zone flatness, mm), ``u_normal`` (standard
uncertainty of the normal's direction, deg) and ``u_offset`` (of the plane's
position along its normal, mm), both from the plane's own residuals (NaN with
3 points: no degrees of freedom). A plane given only as a fitted feature has
``points`` 0 and NaN statistics. Without MAP, planes keep their own labels.
"""

import numpy as np

from ThreePlanesWorkbench.cli.points_options import add_points_arguments, read_points_from_args
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.tables import PLANE_COLUMNS, format_table
from ThreePlanesWorkbench.usecases.outputs import check_outputs_spare_inputs

EXTRA_COLUMNS = ("minimum_zone", "u_normal", "u_offset")


def add_arguments(parser):
    add_points_arguments(parser)
    parser.add_argument("--out", required=True, metavar="PLANES.csv",
                        help="output: " + ",".join(PLANE_COLUMNS + EXTRA_COLUMNS))


def plane_rows(fits):
    """Table rows (PLANE_COLUMNS + EXTRA_COLUMNS) of ``{pose: {label: PlaneFit}}``."""
    rows = []
    for pose, planes in fits.items():
        for label, fit in planes.items():
            rows.append([int(pose), label, *map(float, fit.point), *map(float, fit.normal),
                         int(fit.n_points), float(fit.flatness), float(fit.rms),
                         float(fit.minimum_zone_flatness), float(np.degrees(fit.normal_std)),
                         float(fit.offset_std)])
    return rows


def run(args, diagnostics):
    check_outputs_spare_inputs([args.out], args.points)
    measurements = read_points_from_args(args, diagnostics)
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
    text = format_table(PLANE_COLUMNS + EXTRA_COLUMNS, plane_rows(fits))
    write_text_atomic(args.out, text)
    return 0
