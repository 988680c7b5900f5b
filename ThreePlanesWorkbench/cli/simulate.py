"""``simulate``: measure the digital twin and write the SPEC's files (engine/twin.py).

    simulate --out DIR [--poses K] [--seed S] [--noise-um U] [--points-per-plane N]
             [--translation MM] [--rotation DEG] [--outliers N] [--outlier-um U]
             [--layout spread|random]

Writes DIR/points.csv, motors.csv, nominal.json, truth.json and
true_poses.csv: home (pose 0) and K poses the nominal robot is driven to,
drawn uniformly within +-MM and +-DEG. The CMM touches each plane in a
well-spread pattern as a CMM program does (``--layout spread``, the default)
or at uniformly random places on the face (``--layout random``, which
sometimes gives nearly collinear points and badly conditioned plane fits).
``calibrate --points DIR/points.csv
--motors DIR/motors.csv --nominal DIR/nominal.json`` then has a truth to be
compared with.
"""

import math
import os

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.formats.atomic import all_or_none, check_folder, check_writable


def add_arguments(parser):
    parser.add_argument("--out", required=True, help="folder to write the files into")
    parser.add_argument("--poses", type=int, default=20,
                        help="measurement poses besides home (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the twin (default 0)")
    parser.add_argument("--noise-um", type=float, default=1.0,
                        help="CMM noise per coordinate, um (default 1)")
    parser.add_argument("--points-per-plane", type=int, default=4,
                        help="points touched per plane and pose (default 4)")
    parser.add_argument("--translation", type=float, default=8.0,
                        help="poses within +-MM in x, y, z (default 8)")
    parser.add_argument("--rotation", type=float, default=4.0,
                        help="poses within +-DEG in phi, theta, psi (default 4)")
    parser.add_argument("--outliers", type=int, default=0,
                        help="mis-touched points to inject (default 0)")
    parser.add_argument("--outlier-um", type=float, default=30.0,
                        help="how far a mis-touch is off the surface, um (default 30)")
    parser.add_argument("--layout", choices=("spread", "random"), default="spread",
                        help="where the probe touches each plane: a CMM program's spread "
                             "pattern, jittered per pose (default), or uniformly at random")


#: The files written into the folder (engine.twin.DigitalTwin.write).
OUTPUT_FILES = ("points.csv", "motors.csv", "true_poses.csv", "nominal.json", "truth.json")


def run(args):
    if args.seed < 0:
        raise InputError(f"--seed {args.seed}: the seed must be zero or positive")
    if args.poses < 1:
        raise InputError(f"--poses {args.poses}: need at least one pose besides home")
    if args.points_per_plane < 3:
        raise InputError(f"--points-per-plane {args.points_per_plane}: a plane needs at least 3")
    for option, value in (("--noise-um", args.noise_um), ("--translation", args.translation),
                          ("--rotation", args.rotation), ("--outlier-um", args.outlier_um)):
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{option} {value:g}: must be a finite number, zero or positive")
    total = (args.poses + 1) * 3 * args.points_per_plane
    if not 0 <= args.outliers <= total:
        raise InputError(f"--outliers {args.outliers}: must be between 0 and {total} "
                         f"(the number of points)")
    # The folder and its files before any is written: a refused last file must not
    # leave the first ones.
    check_folder(args.out)
    if os.path.isdir(args.out):
        for name in OUTPUT_FILES:
            check_writable(os.path.join(args.out, name))

    from ThreePlanesWorkbench.engine.twin import make_twin
    twin = make_twin(seed=args.seed, noise_um=args.noise_um,
                     points_per_plane=args.points_per_plane, layout=args.layout)
    try:
        h = twin.calibration_motors(args.poses, args.translation, args.rotation)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    try:
        with all_or_none():  # a failed file (disk full) leaves the folder's old files
            twin.write(args.out, h, outliers=args.outliers, outlier_um=args.outlier_um)
    except OSError as exc:
        # The folder cannot be made (a file is in the way, no permission); the
        # files themselves are written by write_text_atomic, which says so itself.
        raise InputError(f"cannot make the folder: {exc.strerror or exc}",
                         file=exc.filename or args.out) from None
    print(f"simulate: wrote {args.poses + 1} poses ({total} points, {args.layout} layout, "
          f"noise {args.noise_um:g} um, "
          f"{args.outliers} mis-touched) to {args.out}: points.csv motors.csv nominal.json "
          f"truth.json true_poses.csv")
    return 0
