"""``demo``: the main job on the embedded default, headless (``make demo``).

    demo [--out DIR] [--seed S] [--poses K] [--verify V] [--method full|seed] [--noise-um U]

1. finds FreeCAD's console library by itself (Debian: /usr/lib/freecad-python3/lib;
   ``FREECAD_LIB`` names another folder) and starts a document;
2. draws the embedded default robot (``engine.robot.nominal``) and its end-effector
   with the three planes, placed on the CMM's table where the digital twin
   stands (``document.demo_model``); picks the planes on the model;
3. binds a Robot object (``document.robot_object``) to the model's joints,
   tracks and links (filled from the naming convention of
   ``document.cad_nominal``) and starts a session from the Robot's nominal;
4. measures the digital twin (``engine.simulate.twin``: a truth the estimators never
   see) at home and at K poses, imports the points into the document;
5. calibrates (``usecases.measured_calibration``, as the Calibrate panel does: the
   geometric model and its adequacy check, whose residual pattern the report shows);
6. verifies as the paper does (``usecases.twin_demo``): V fresh desired poses,
   driven with the nominal and with the identified parameters, measured by the CMM
   (eqns 5-6);
7. writes DIR/calibration.FCStd, DIR/report.html with the plots of Figures 4-10,
   the campaign's files (points.csv, motors.csv, nominal.json from the CAD,
   calibrated.json, truth.json) and prints Table I and Table II.

Nothing is faked: without FreeCAD the command says so and fails (exit status 3).
"""

import importlib
import math
import os
import sys
import time

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.simulate import twin as twin_module
from ThreePlanesWorkbench.report import html as report_html
from ThreePlanesWorkbench.report import plots as report_plots
from ThreePlanesWorkbench.usecases.outputs import check_output_folder
from ThreePlanesWorkbench.usecases.twin_demo import (demo_report_data, minimum_poses,
                                                     true_error_text)

FREECAD_LIBS = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib",
                "/usr/local/lib/freecad/lib")
#: Exit status without FreeCAD: the demo cannot be run here.
MISSING = 3
#: The files the demo writes into its folder besides the report's plots.
OUTPUT_FILES = ("report.html", "points.csv", "motors.csv", "nominal.json", "calibrated.json",
                "truth.json", "calibration.FCStd")


class MissingPiece(Exception):
    """A part of the product the demo needs is not there."""


def add_arguments(parser):
    parser.add_argument("--out", default="demo-output",
                        help="folder for the document, the report and the files "
                             "(default demo-output)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the digital twin (default 1)")
    parser.add_argument("--poses", type=int, default=20,
                        help="calibration poses besides home (default 20, as the paper)")
    parser.add_argument("--verify", type=int, default=20,
                        help="verification poses (default 20)")
    parser.add_argument("--method", choices=("full", "seed"), default="full",
                        help="identification method (default full, the most accurate)")
    parser.add_argument("--noise-um", type=float, default=1.0,
                        help="CMM noise per coordinate, um (default 1)")


def import_freecad():
    """Import FreeCAD's console modules from their install folder; the module ``FreeCAD``."""
    if "FreeCAD" in sys.modules:
        return sys.modules["FreeCAD"]
    folders = [os.environ["FREECAD_LIB"]] if os.environ.get("FREECAD_LIB") else []
    folders += [f for f in FREECAD_LIBS if f not in folders]
    for folder in folders:
        if os.path.exists(os.path.join(folder, "FreeCAD.so")) and folder not in sys.path:
            sys.path.append(folder)
    try:
        import FreeCAD  # late: importable only once its folder is on sys.path (above)
    except ImportError as exc:
        raise MissingPiece(f"FreeCAD's console library was not found (looked in "
                           f"{', '.join(folders)}; set FREECAD_LIB): {exc}") from None
    return FreeCAD


def _demo_run():
    """The demo's document steps (``document.demo_run``). Loaded late on purpose: they
    import FreeCAD, which :func:`import_freecad` has to find first."""
    return importlib.import_module("ThreePlanesWorkbench.document.demo_run")


def _say(text):
    print(text, flush=True)


def run(args, diagnostics):
    try:
        return _run(args, diagnostics)
    except MissingPiece as exc:
        print(f"error: {exc}", file=sys.stderr)
        return MISSING


def _check_options(args):
    """Refuse bad options before anything is made (InputError: exit status 2, one line)."""
    # whole-number options are 0..their limit by the parser (cli.parser.INT_LIMITS)
    if args.poses < 1:
        raise InputError(f"--poses {args.poses}: need at least one pose besides home")
    if args.verify < 1:
        raise InputError(f"--verify {args.verify}: need at least one verification pose")
    if not (math.isfinite(args.noise_um) and args.noise_um >= 0):
        raise InputError(f"--noise-um {args.noise_um:g}: must be a finite number, zero or "
                         f"positive")


def _run(args, diagnostics):
    started = time.time()
    _check_options(args)
    twin = twin_module.make_twin(seed=args.seed, noise_um=args.noise_um)
    least = minimum_poses(args.method, twin.points_per_plane)
    if args.poses < least:
        raise InputError(f"--poses {args.poses}: the {args.method} method needs at least "
                         f"{least} poses besides home")
    out = os.path.abspath(args.out)
    # The folder and every file the demo writes into it, checked before anything is made.
    check_output_folder(out, OUTPUT_FILES + tuple(f for f, *_ in report_plots.FIGURES)
                        + (report_plots.PATTERN_FIGURE[0],))
    FreeCAD = import_freecad()
    demo_run = _demo_run()

    _say(f"FreeCAD {'.'.join(FreeCAD.Version()[:3])}: building the default robot and its "
         f"end-effector")
    built = demo_run.build(twin, args.method)
    planes, robot, session, nominal = (built[k] for k in ("planes", "robot", "session",
                                                         "nominal"))
    drift = np.max(np.abs(nominal.to_vector() - twin.nominal.to_vector()))
    _say(f"nominal parameters from the Robot bound to the CAD model (largest difference from "
         f"the embedded default: {drift:.1e} mm; conditioning at home {robot.Condition:.2f}); "
         f"planes at {planes.AngleAlphaBeta.Value:.1f}, {planes.AngleAlphaGamma.Value:.1f}, "
         f"{planes.AngleBetaGamma.Value:.1f} deg, condition {planes.Condition:.2f}")

    measured = demo_run.measure(session, twin, args.poses, diagnostics)
    _say(f"digital twin measured at home and {args.poses} poses "
         f"({twin.points_per_plane} points per plane in the {twin.layout} layout, "
         f"noise {args.noise_um:g} um)")

    shown = {"step": -1}

    def progress(fraction, message):
        step = int(fraction * 10)
        if step > shown["step"]:
            shown["step"] = step
            _say(f"  calibrating {fraction:4.0%} {message}")

    calibration, calibrate_seconds = demo_run.calibrate(session, nominal, args.method,
                                                        progress, diagnostics)
    _say(f"calibrated ({calibration.method}) in {calibrate_seconds:.2f} s")

    errors, true_runs, result = demo_run.verify(session, twin, nominal, calibration,
                                                args.verify, diagnostics)
    data = demo_report_data(twin, nominal, calibration, errors, true_runs, poses=args.poses,
                            verify=args.verify, noise_um=args.noise_um, twin_seed=args.seed,
                            seconds=calibrate_seconds)
    result_label = result.Label
    page, fcstd = demo_run.save_all(built["doc"], out, data, twin, measured, nominal,
                                    calibration)

    _say("")
    _say(report_html.text_tables(data))
    _say("Table II is measured by the CMM, as in the paper: each pose's own measurement noise")
    _say("is in it. The pose truly reached, which only the twin knows (RMS):")
    for name in ("before", "after"):
        _say(f"  {name:<6} {true_error_text(true_runs[name].statistics)}")
    _say("")
    _say(f"document: {fcstd}")
    _say(f"report:   {page}")
    _say(f"({result_label}: ParametersJson holds the identified parameters; "
         f"done in {time.time() - started:.1f} s)")
    return 0
