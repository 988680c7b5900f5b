"""The probe-point options shared by ``planes``, ``frames``, ``calibrate`` and ``verify``."""

from ThreePlanesWorkbench.cli.progress import ReadProgress
from ThreePlanesWorkbench.usecases.campaign_points import read_campaign_points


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
    parser.add_argument("--skip-unmapped", action="store_true",
                        help="leave out (with a warning naming each file) the plane "
                             "features --planes does not name, instead of refusing them")


def read_points_from_args(args, diagnostics, paths=None):
    """The :class:`~ThreePlanesWorkbench.core.points.Measurements` the options name
    (``paths`` instead of ``--points``: another set of files read with the same
    options), labels mapped to alpha/beta/gamma.
    A long read shows its progress on a terminal (``cli.progress``)."""
    with ReadProgress("probe points") as progress:
        return read_campaign_points(args.points if paths is None else paths, args.planes,
                                    units=args.units, pose=args.pose,
                                    diagnostics=diagnostics, skip_unmapped=args.skip_unmapped,
                                    progress=progress)
