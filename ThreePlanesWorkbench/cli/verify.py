"""``verify --desired D.csv --points F [--before-points F0] [--out errors.csv]``: the paper's IV.B.

The robot was driven to the desired poses (``pose,x,y,z,phi,theta,psi``, mm and
degrees, bTp; e.g. ``robot session run --params R.json --poses D.csv``, which
commands them with the inverse kinematics of R.json) and the CMM measured the
three planes there, with a home measurement (pose 0, h = 0) in the same
points. The reached poses are bTp(k) by the three-planes method relative to
that home; the errors reached - desired are printed as RMS, maximum and
3-sigma per component (um, arc-minutes). With ``--before-points`` (the same
desired poses driven with the nominal model) both runs are printed side by
side, as the paper's Table II. ``--out`` writes the per-pose errors:
``run,pose,x,y,z,phi,theta,psi`` (um, arc-minutes; run ``before`` or ``after``).
"""

from ThreePlanesWorkbench.cli.points_options import add_points_arguments
from ThreePlanesWorkbench.engine.verify.verification import COMPONENTS, UNITS, comparison_table
from ThreePlanesWorkbench.usecases.verify import verify_campaign

#: The statistics printed, in the order of the paper's discussion.
STATISTICS = ("rms", "max", "three_sigma")


def add_arguments(parser):
    parser.add_argument("--desired", required=True, metavar="D.csv",
                        help="the poses the robot was driven to: pose,x,y,z,phi,theta,psi "
                             "(mm, deg)")
    add_points_arguments(parser)
    parser.add_argument("--before-points", nargs="+", metavar="F0",
                        help="probe points of the same desired poses driven with the nominal "
                             "model (for before/after, the paper's Table II)")
    parser.add_argument("--out", metavar="ERRORS.csv",
                        help="output: run,pose,x,y,z,phi,theta,psi (um, arc-minutes)")


def run(args, diagnostics):
    runs = verify_campaign(args.desired, args.points, args.before_points, out=args.out,
                           plane_map=args.planes, units=args.units, pose=args.pose,
                           diagnostics=diagnostics, skip_unmapped=args.skip_unmapped)
    after = runs[-1][1]
    count = len(after.errors)
    if args.before_points:
        for statistic in STATISTICS:
            print(comparison_table(runs[0][1], after, statistic))
    else:
        print(f"Pose errors reached - desired over {count} pose{'s' if count > 1 else ''} "
              f"(um, arc-minutes)" + ("; 3-sigma needs two poses or more" if count < 2 else ""))
        print(f"{'pose variable':<14}" + "".join(f"{s:>14}" for s in
                                                 ("RMS", "maximum", "3-sigma")))
        for j, (name, unit) in enumerate(zip(COMPONENTS, UNITS)):
            print(f"{name + ' (' + unit + ')':<14}" + "".join(
                f"{after.statistics[s][j]:>14.4f}" if count > 1 or s != "three_sigma"
                else f"{'-':>14}" for s in STATISTICS))
    return 0
