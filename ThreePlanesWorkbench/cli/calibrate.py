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
(engine/calibrate/model_calibration.py): ``drive`` (per motor scale, lead error at
``--screw-pitch MM`` with ``--harmonics 2`` as an option, backlash; the
motors file's rows are the order driven), ``compliance`` (links shortened
under the load, ``--gravity GX,GY,GZ`` in the base frame), or both
(``drive,compliance``); the default stays ``geometric``. Every full-method
calibration is checked against the CMM's noise (``--cmm-noise-um``, else the
plane fits' own scatter) and says in one line when the model leaves more.
"""

import math

import numpy as np

from ThreePlanesWorkbench.cli.points_options import add_points_arguments
from ThreePlanesWorkbench.cli.progress import ReadProgress
from ThreePlanesWorkbench.core.errors import InputError, quoted
from ThreePlanesWorkbench.engine.calibrate.calibration import METHODS
from ThreePlanesWorkbench.usecases.calibration_summary import calibration_summary
from ThreePlanesWorkbench.usecases.campaign import calibrate_campaign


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
        raise InputError(f"--gravity {text if text.isprintable() else quoted(text)}: three "
                         f"numbers GX,GY,GZ, not all zero")
    return values


def run(args, diagnostics):
    gravity = None if args.gravity is None else parse_gravity(args.gravity)
    if args.cmm_noise_um is not None and not (math.isfinite(args.cmm_noise_um)
                                              and args.cmm_noise_um > 0):
        raise InputError(f"--cmm-noise-um {args.cmm_noise_um:g}: must be positive")
    with ReadProgress("probe points") as read_progress:
        result = calibrate_campaign(args.points, args.motors, args.nominal, out=args.out,
                                    method=args.method, plane_map=args.planes,
                                    units=args.units, pose=args.pose, model=args.model,
                                    screw_pitch_mm=args.screw_pitch, harmonics=args.harmonics,
                                    gravity=gravity, cmm_noise_um=args.cmm_noise_um,
                                    pattern=args.pattern, diagnostics=diagnostics,
                                    skip_unmapped=args.skip_unmapped,
                                    read_progress=read_progress)
    print(f"calibrate ({result.method}): {calibration_summary(result)}; wrote {args.out}")
    for line in model_lines(result.statistics.get("model", {})):
        print(f"  {line}")
    return 0


def model_lines(model):
    """A line per identified term (``statistics["model"]``), ranges over the motors/links."""
    def span(values):
        values = [abs(v) for v in values]
        return f"{min(values):.3g}-{max(values):.3g}"

    lines = []
    drive = model.get("drive")
    if drive:
        amplitude = [float(np.hypot(a, b)) for a, b in zip(np.ravel(drive["lead_sin_um"]),
                                                          np.ravel(drive["lead_cos_um"]))]
        lines.append(f"drive model ({drive['pitch_mm']:g} mm pitch): backlash "
                     f"{span(drive['backlash_um'])} um, scale error "
                     f"{span(np.asarray(drive['scale_ppm']) * 1e-4)} %, lead error amplitude "
                     f"{span(amplitude)} um (|values| over the motors)")
    compliance = model.get("compliance")
    if compliance:
        lines.append(f"compliance x load (kappa): {span(compliance['kappa_um'])} um per link, "
                     f"centre of mass {np.round(compliance['centre_of_mass_mm'], 1).tolist()} mm "
                     f"(only the products of compliance and load are identifiable)")
    drift = model.get("drift")
    if drift:
        lines.append(f"drift over the session: {drift['size_um']:.3g} um (removed)")
    if model.get("fixed_at_zero"):
        lines.append(f"{len(model['fixed_at_zero'])} term(s) fixed at zero, not shown by the data")
    return lines
