"""``calibrate --points F --motors M --nominal N.json --out R.json [--method seed|full]``.

Identifies the 60 geometric parameters from the probe points of every pose
and the motor displacements (SPEC.md sections 2-3) and writes them in the
SPEC's JSON, with the added keys ``method``, ``std`` (one standard deviation
per parameter, same layout as ``links``), ``statistics``,
``identifiability`` and ``outliers``. ``--method full`` (default) is the
project's statistically efficient estimator; ``--method seed`` the paper's
per-link least squares. Nothing is written unless the whole calibration
succeeds.
"""

from ThreePlanesWorkbench.engine.identification import METHODS, calibrate
from ThreePlanesWorkbench.engine.params import RobotParameters
from ThreePlanesWorkbench.cli.points_options import (add_points_arguments,
                                                     check_outputs_spare_inputs,
                                                     read_points_from_args)
from ThreePlanesWorkbench.formats.tables import read_motors


def add_arguments(parser):
    add_points_arguments(parser)
    parser.add_argument("--motors", required=True, metavar="M.csv",
                        help="pose,h1,...,h6 (mm from home)")
    parser.add_argument("--nominal", required=True, metavar="N.json",
                        help="nominal robot parameters (SPEC JSON), the start values")
    parser.add_argument("--out", required=True, metavar="R.json",
                        help="output: identified parameters (SPEC JSON plus statistics)")
    parser.add_argument("--method", choices=METHODS, default="full",
                        help="full (default): the project's estimator on the probe points; "
                             "seed: the paper's per-link method")


def run(args):
    check_outputs_spare_inputs([args.out], args.points + [args.motors, args.nominal])
    nominal = RobotParameters.read(args.nominal)
    numbers, h = read_motors(args.motors)
    measurements = read_points_from_args(args)
    result = calibrate(nominal, measurements, (numbers, h), method=args.method,
                       motors_source=args.motors, nominal_source=args.nominal)
    result.write(args.out)
    stats = result.statistics
    if "residual_rms_um" in stats:
        # The full method fits the probe points: its residual is the figure to read.
        quality = (f"probe-point residual RMS {stats['residual_rms_um']:.3g} um, "
                   f"{len(result.outliers)} point(s) left out")
        predicted = stats["predicted_pose_error"]
        # What a verification would show, not the in-sample fit.
        quality += ("; at new poses: " + predicted["note"] if predicted["position_um"] is None
                    else f"; predicted at new poses in the calibrated range "
                         f"{predicted['position_um']:.3g} um, {predicted['angle_arcmin']:.3g}'")
    else:
        fit = stats["pose_fit"]["rms"]
        quality = "measured vs model pose RMS (um, '): " + ", ".join(
            f"{k} {v:.3g}" for k, v in fit.items() if v is not None)
    print(f"calibrate ({result.method}): {len(result.poses)} poses; {quality}; wrote {args.out}")
    return 0
