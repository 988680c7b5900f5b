"""``frames --points F [--planes MAP] [--absolute] --out poses.csv``: measured platform frames.

One row per pose, ``pose,x,y,z,phi,theta,psi`` (mm, deg; SPEC.md sections 1-3):
the relative pose bTp(k) = inverse(mTp(home)) . mTp(k), or with ``--absolute``
the platform frame in the CMM frame, mTp(k).

Home measurements: pose 0, and with ``--motors M`` also every pose whose motor
displacements are all zero; several are averaged as rotations. Options beyond
the SPEC's: ``--motors`` (as said), ``--uncertainty U.csv`` writes the
propagated standard uncertainties ``pose,u_x,u_y,u_z,u_phi,u_theta,u_psi``
(mm, deg), and ``--sigma MM`` sets the probe noise used for them (default: the
noise pooled from all planes' residuals). They are computed by
``usecases.measured_poses``.
"""

import numpy as np

from ThreePlanesWorkbench.cli.points_options import add_points_arguments, read_points_from_args
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.atomic import all_or_none, write_text_atomic
from ThreePlanesWorkbench.formats.tables import POSE_COLUMNS, format_table
from ThreePlanesWorkbench.usecases.measured_poses import measured_poses
from ThreePlanesWorkbench.usecases.outputs import check_output_files, check_outputs_spare_inputs

UNCERTAINTY_COLUMNS = ("pose", "u_x", "u_y", "u_z", "u_phi", "u_theta", "u_psi")


def add_arguments(parser):
    add_points_arguments(parser)
    parser.add_argument("--absolute", action="store_true",
                        help="write mTp(k), the platform frame in the CMM frame")
    parser.add_argument("--motors", metavar="M.csv",
                        help="motor displacements pose,h1..h6: every all-zero pose is home too")
    parser.add_argument("--uncertainty", metavar="U.csv",
                        help="also write the standard uncertainties pose,u_x..u_psi (mm, deg)")
    parser.add_argument("--sigma", type=float, metavar="MM",
                        help="probe noise (standard deviation along the normal, mm) for "
                             "--uncertainty; default: pooled from the planes' residuals")
    parser.add_argument("--out", required=True, metavar="POSES.csv",
                        help="output: pose,x,y,z,phi,theta,psi (mm, deg)")


def run(args, diagnostics):
    if args.sigma is not None and not (np.isfinite(args.sigma) and args.sigma > 0):
        raise InputError(f"--sigma {args.sigma:g}: the probe noise must be a positive number")
    check_outputs_spare_inputs([args.out, args.uncertainty], args.points + [args.motors])
    check_output_files([args.out, args.uncertainty])
    measurements = read_points_from_args(args, diagnostics).require_planes()
    poses, vectors, u = measured_poses(measurements, args.motors, args.absolute,
                                       uncertainty=bool(args.uncertainty), sigma=args.sigma,
                                       diagnostics=diagnostics)
    uncertainty_text = None
    if u is not None:
        uncertainty_text = format_table(UNCERTAINTY_COLUMNS,
                                        [[int(p), *map(float, row)] for p, row in zip(poses, u)])
    text = format_table(POSE_COLUMNS, [[int(p), *map(float, row)] for p, row in zip(poses, vectors)])
    with all_or_none():  # both files or neither; both tables, in order, to one device
        write_text_atomic(args.out, text)
        if uncertainty_text is not None:
            write_text_atomic(args.uncertainty, uncertainty_text)
    return 0
