"""``simulate``: measure the digital twin and write the SPEC's files (usecases.simulated_campaign).

    simulate --out DIR [--poses K] [--seed S] [--noise-um U] [--points-per-plane N]
             [--translation MM] [--rotation DEG] [--outliers N] [--outlier-um U]
             [--layout spread|random] [--drive-errors [--screw-pitch MM]]
             [--load-n N [--gravity GX,GY,GZ]] [--drift-um U] [--repeat-home N]

Writes DIR/points.csv, motors.csv, nominal.json, truth.json and
true_poses.csv: home (pose 0) and K poses the nominal robot is driven to,
drawn uniformly within +-MM and +-DEG. The CMM touches each plane in a
well-spread pattern as a CMM program does (``--layout spread``, the default)
or at uniformly random places on the face (``--layout random``, which
sometimes gives nearly collinear points and badly conditioned plane fits).
``calibrate --points DIR/points.csv
--motors DIR/motors.csv --nominal DIR/nominal.json`` then has a truth to be
compared with.

Effects beyond the geometry (engine/simulate/twin_effects.py, the twin made by
``usecases.simulated_campaign.simulation_twin``), drawn from the seed at
its default magnitudes, their truth in truth.json (``twin_drives``,
``twin_load``, ``twin_drift``): ``--drive-errors`` (scale 0.15 %, lead error
1.5-3 um at ``--screw-pitch`` (default 5 mm), backlash 4-8 um; the motors
file's rows are the order driven, from home reached moving negative);
``--load-n N`` (link compliance 1.2-2.8 um/N, the load's centre of mass 30 mm
off the platform's origin, gravity along ``--gravity``, default 0,-1,0);
``--drift-um U`` (the CMM's view of the base drifting by U um over the
session); ``--repeat-home N`` measures home again after every N poses and
at the end (what drift estimation needs).
"""

import math

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.cli.calibrate import parse_gravity
from ThreePlanesWorkbench.usecases.outputs import check_output_folder
from ThreePlanesWorkbench.usecases.simulated_campaign import (CAMPAIGN_FILES, campaign_motors,
                                                             simulation_twin,
                                                             write_simulated_campaign)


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
    parser.add_argument("--drive-errors", action="store_true",
                        help="ball-screw drive errors: scale, lead error, backlash")
    parser.add_argument("--screw-pitch", type=float, default=5.0, metavar="MM",
                        help="screw pitch of the drive errors' lead error (default 5)")
    parser.add_argument("--load-n", type=float, default=0.0, metavar="N",
                        help="load on the platform (N) on compliant links (default 0: rigid)")
    parser.add_argument("--gravity", default="0,-1,0", metavar="GX,GY,GZ",
                        help="gravity's direction in the base frame (default 0,-1,0)")
    parser.add_argument("--drift-um", type=float, default=0.0, metavar="U",
                        help="drift of the CMM's view of the base over the session, um")
    parser.add_argument("--repeat-home", type=int, default=0, metavar="N",
                        help="measure home again after every N poses and at the end")


#: At most this many probe points (about 750 bytes of memory each while the twin makes
#: them: 10,000 poses of 12 points took 147 MB): a little over the --poses limit at the
#: default four points per plane; more is refused before any work starts.
MAX_POINTS = 1_300_000
#: The largest --noise-um, --outlier-um and --drift-um (um, a metre): beyond, the points
#: leave any CMM's volume and the readers would refuse the files written.
MAX_MICROMETRES = 1e6
#: The largest --load-n (N): at the twin's compliance (up to 2.8 um/N) 10 kN shortens
#: a link by 28 mm, a quarter of its length; beyond, the loaded links do not close.
MAX_LOAD_N = 1e4


def run(args, diagnostics):
    # whole-number options are 0..their limit by the parser (cli.parser.INT_LIMITS)
    if args.poses < 1:
        raise InputError(f"--poses {args.poses}: need at least one pose besides home")
    if args.points_per_plane < 3:
        raise InputError(f"--points-per-plane {args.points_per_plane}: a plane needs at least 3")
    for option, value in (("--noise-um", args.noise_um), ("--translation", args.translation),
                          ("--rotation", args.rotation), ("--outlier-um", args.outlier_um)):
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{option} {value:g}: must be a finite number, zero or positive")
    total = (args.poses + 1) * 3 * args.points_per_plane
    repeats = -(-args.poses // args.repeat_home) if args.repeat_home else 0
    if (args.poses + 1 + repeats) * 3 * args.points_per_plane > MAX_POINTS:
        more = f" and --repeat-home {args.repeat_home}" if repeats else ""
        raise InputError(f"--poses {args.poses} with --points-per-plane "
                         f"{args.points_per_plane}{more}: "
                         f"{(args.poses + 1 + repeats) * 3 * args.points_per_plane} probe "
                         f"points, beyond the "
                         f"{MAX_POINTS} the twin makes in bounded memory (about 750 bytes each)")
    for option, value in (("--noise-um", args.noise_um), ("--outlier-um", args.outlier_um),
                          ("--drift-um", args.drift_um)):
        if value > MAX_MICROMETRES:
            raise InputError(f"{option} {value:g}: beyond {MAX_MICROMETRES:g} um")
    if args.load_n > MAX_LOAD_N:
        raise InputError(f"--load-n {args.load_n:g}: beyond {MAX_LOAD_N:g} N (the twin's "
                         f"links would shorten by more than a quarter of their length)")
    if not 0 <= args.outliers <= total:
        raise InputError(f"--outliers {args.outliers}: must be between 0 and {total} "
                         f"(the number of points)")
    # The folder and its files before any is written: a refused last file must not
    # leave the first ones.
    check_output_folder(args.out, CAMPAIGN_FILES)

    for option, value in (("--screw-pitch", args.screw_pitch), ("--load-n", args.load_n),
                          ("--drift-um", args.drift_um)):
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{option} {value:g}: must be a finite number, zero or positive")
    if args.screw_pitch <= 0:
        raise InputError(f"--screw-pitch {args.screw_pitch:g}: must be positive")
    gravity = np.array(parse_gravity(args.gravity))
    twin = simulation_twin(args.seed, args.noise_um, args.points_per_plane, args.layout,
                           drive_errors=args.drive_errors, screw_pitch_mm=args.screw_pitch,
                           load_n=args.load_n, gravity=gravity, drift_um=args.drift_um)
    h = campaign_motors(twin, args.poses, args.translation, args.rotation,
                        repeat_home=args.repeat_home)
    total = len(h) * 3 * args.points_per_plane
    if args.outliers > total:
        raise InputError(f"--outliers {args.outliers}: must be between 0 and {total} "
                         f"(the number of points)")
    try:
        with all_or_none():  # a failed file (disk full) leaves the folder's old files
            write_simulated_campaign(twin, args.out, h, outliers=args.outliers,
                                     outlier_um=args.outlier_um)
    except OSError as exc:
        # The folder cannot be made (a file is in the way, no permission); the
        # files themselves are written by write_text_atomic, which says so itself.
        raise InputError(f"cannot make the folder: {exc.strerror or exc}",
                         file=exc.filename or args.out) from None
    print(f"simulate: wrote {len(h)} poses ({total} points, {args.layout} layout, "
          f"noise {args.noise_um:g} um, "
          f"{args.outliers} mis-touched) to {args.out}: points.csv motors.csv nominal.json "
          f"truth.json true_poses.csv")
    return 0
