"""``planes --points F [--planes MAP] --out planes.csv``: fit every plane of every pose.

One row per plane (SPEC.md section 3) with the extra columns of
``usecases.fitted_planes``: ``pose,plane,x,y,z,i,j,k,points,flatness,rms,minimum_zone,
u_normal,u_offset``. Without MAP, planes keep their own labels.
"""

from ThreePlanesWorkbench.cli.points_options import add_points_arguments, read_points_from_args
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.tables import PLANE_COLUMNS, format_table
from ThreePlanesWorkbench.usecases.fitted_planes import EXTRA_COLUMNS, fitted_planes, plane_rows
from ThreePlanesWorkbench.usecases.outputs import check_outputs_spare_inputs


def add_arguments(parser):
    add_points_arguments(parser)
    parser.add_argument("--out", required=True, metavar="PLANES.csv",
                        help="output: " + ",".join(PLANE_COLUMNS + EXTRA_COLUMNS))


def run(args, diagnostics):
    check_outputs_spare_inputs([args.out], args.points)
    measurements = read_points_from_args(args, diagnostics)
    fits = fitted_planes(measurements, diagnostics)
    write_text_atomic(args.out, format_table(PLANE_COLUMNS + EXTRA_COLUMNS, plane_rows(fits)))
    return 0
