"""``calibrate --points F --motors M --nominal N.json --out R.json [--method seed|full]``.

Identifies the 60 geometric parameters from the probe points of every pose
and the motor displacements (SPEC.md sections 2-3) and writes them in the
SPEC's JSON, with the added keys ``method``, ``std`` (one standard deviation
per parameter, same layout as ``links``), ``statistics``,
``identifiability`` and ``outliers``. ``--method full`` (default) is the
project's statistically efficient estimator; ``--method seed`` the paper's
per-link least squares. Nothing is written unless the whole calibration
succeeds.

``--model`` adds terms beyond the geometry to the full method
(engine/model_calibration.py): ``drive`` (per motor scale, lead error at
``--screw-pitch MM`` with ``--harmonics 2`` as an option, backlash; the
motors file's rows are the order driven), ``compliance`` (links shortened
under the load, ``--gravity GX,GY,GZ`` in the base frame), or both
(``drive,compliance``); the default stays ``geometric``. Every full-method
calibration is checked against the CMM's noise (``--cmm-noise-um``, else the
plane fits' own scatter) and says in one line when the model leaves more.
"""

import math

from ThreePlanesWorkbench.engine.identification import METHODS
from ThreePlanesWorkbench.engine.model_calibration import calibrate_model
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.params import RobotParameters
from ThreePlanesWorkbench.cli.points_options import (add_points_arguments,
                                                     check_outputs_spare_inputs,
                                                     read_points_from_args)
from ThreePlanesWorkbench.formats.atomic import all_or_none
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
    parser.add_argument("--model", default="geometric", metavar="TERMS",
                        help="geometric (default), drive, compliance or drive,compliance: "
                             "terms beyond the 60 parameters (full method)")
    parser.add_argument("--screw-pitch", type=float, metavar="MM",
                        help="ball-screw pitch (mm) of the drive model's lead error")
    parser.add_argument("--harmonics", type=int, default=1, choices=(1, 2),
                        help="harmonics of the lead error at the screw pitch (default 1)")
    parser.add_argument("--gravity", metavar="GX,GY,GZ",
                        help="gravity's direction in the base frame for the compliance term "
                             "(the paper's set-up: 0,-1,0)")
    parser.add_argument("--pattern", metavar="F.png",
                        help="write the residual pattern (apparent motor errors against "
                             "displacement and direction, pose errors against time) as a PNG")
    parser.add_argument("--cmm-noise-um", type=float, metavar="U",
                        help="the CMM's noise (um) for the model adequacy check (default: "
                             "the plane fits' own scatter)")


def parse_gravity(text):
    """``"GX,GY,GZ"`` -> three floats, or an InputError naming the option."""
    try:
        values = [float(v) for v in text.replace(";", ",").split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values) or not any(values):
        raise InputError(f"--gravity {text}: three numbers GX,GY,GZ, not all zero")
    return values


def run(args):
    outputs = [args.out] + ([args.pattern] if args.pattern else [])
    check_outputs_spare_inputs(outputs, args.points + [args.motors, args.nominal])
    gravity = None if args.gravity is None else parse_gravity(args.gravity)
    if args.cmm_noise_um is not None and not (math.isfinite(args.cmm_noise_um)
                                              and args.cmm_noise_um > 0):
        raise InputError(f"--cmm-noise-um {args.cmm_noise_um:g}: must be positive")
    nominal = RobotParameters.read(args.nominal)
    numbers, h = read_motors(args.motors)
    measurements = read_points_from_args(args)
    result = calibrate_model(nominal, measurements, (numbers, h), model=args.model,
                             screw_pitch_mm=args.screw_pitch, harmonics=args.harmonics,
                             gravity=gravity, cmm_noise_um=args.cmm_noise_um,
                             method=args.method, motors_source=args.motors,
                             nominal_source=args.nominal)
    pattern = result.statistics.get("adequacy", {}).get("pattern")
    if args.pattern and pattern is None:
        raise InputError("--pattern: the residual pattern comes from the full method "
                         "(--method full)")
    if args.pattern:
        # matplotlib loads late, on purpose: only --pattern draws.
        from ThreePlanesWorkbench.report.plots import PATTERN_FIGURE, plot_model_pattern
        with all_or_none():
            plot_model_pattern(pattern, args.pattern, title=PATTERN_FIGURE[1].split(":")[0])
            result.write(args.out)
    else:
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
    adequacy = stats.get("adequacy")
    if adequacy and adequacy["noise_um"] is not None:
        quality += (f"; model {result.params.extra.get('model', 'geometric')}: sigma "
                    f"{adequacy['sigma_um']:.3g} um against the CMM's {adequacy['noise_um']:.3g} "
                    f"um ({'fits' if adequacy['fits'] else 'does not fit'})")
    print(f"calibrate ({result.method}): {len(result.poses)} poses; {quality}; wrote {args.out}")
    return 0
