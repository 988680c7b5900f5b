"""The probe-point options shared by ``planes``, ``frames`` and ``calibrate``."""

from ThreePlanesWorkbench.formats.atomic import check_not_input
from ThreePlanesWorkbench.formats.load import read_from_folder, read_points
from ThreePlanesWorkbench.core.points import parse_plane_map


def add_points_arguments(parser):
    """``--points F... [--planes MAP] [--units mm|inch] [--pose N]``."""
    parser.add_argument("--points", required=True, nargs="+", metavar="F",
                        help="probe points: a CSV, DMIS/QIF files, or a folder of them")
    parser.add_argument("--planes", metavar="MAP",
                        help="alpha=LABEL,beta=LABEL,gamma=LABEL (CMM feature labels)")
    parser.add_argument("--units", choices=("mm", "inch"),
                        help="units of files that do not declare theirs (default mm)")
    parser.add_argument("--pose", type=int, metavar="N",
                        help="pose number of the one CMM file given (default: the last "
                             "number in its file name)")


def read_points_from_args(args, paths=None):
    """The :class:`Measurements` the options name (``paths`` instead of ``--points``:
    another set of files read with the same options), labels mapped to alpha/beta/gamma."""
    return read_points(args.points if paths is None else paths, parse_plane_map(args.planes),
                       units=args.units, pose=args.pose)


def check_outputs_spare_inputs(outputs, inputs):
    """:func:`check_not_input` with the folder rule of probe points (``--points DIR``,
    ``--cmm watch:DIR``): the one check of every command on its outputs."""
    check_not_input(outputs, inputs, folder_reads=read_from_folder)
