"""``plan``: choose K measurement poses that make the calibration most accurate.

    plan --nominal N.json --count K --out poses.csv [--translation MM] [--rotation DEG]
         [--stroke LO:HI] [--max-condition C] [--seed S] [--candidates N]
         [--random-plans R] [--criterion I|D] [--motors-out motors.csv]
         [--model drive --screw-pitch MM [--harmonics 2]]

Writes the SPEC's poses file (``pose,x,y,z,phi,theta,psi``, mm and degrees)
with K rows, home (all zeros) first, and prints the plan's predicted
post-calibration pose error next to that of random plans of K poses within
the same limits (the plan: :mod:`ThreePlanesWorkbench.engine.plan.planning`; the
limits and the random plans: :mod:`ThreePlanesWorkbench.engine.plan.workspace`).

``--model drive`` also orders the poses (home first) so that the drive
model's backlash is best determined (each motor arriving from both sides:
:mod:`ThreePlanesWorkbench.engine.plan.drive_planning`), the file's rows being the
order to drive them in, and prints the backlash's predicted standard
deviations; drive terms the poses cannot separate are named.
"""

import numpy as np

from ThreePlanesWorkbench.engine.plan import planning, workspace
from ThreePlanesWorkbench.usecases.plan import plan_to_files
from ThreePlanesWorkbench.usecases.plan_prediction_words import (planned_error_words,
                                                                pose_error_words)


def add_arguments(parser):
    parser.add_argument("--nominal", required=True, metavar="N.json",
                        help="nominal robot parameters (SPEC JSON); its per-link 'stroke' "
                             "gives the motor limits unless --stroke is given")
    parser.add_argument("--count", required=True, type=int, metavar="K",
                        help="number of poses in the plan, home included (>= 2)")
    parser.add_argument("--out", required=True, metavar="poses.csv",
                        help="the poses file to write (home first)")
    parser.add_argument("--translation", type=float, default=workspace.DEFAULT_TRANSLATION,
                        metavar="MM", help="each of x, y, z within +-MM "
                                           f"(default {workspace.DEFAULT_TRANSLATION:g})")
    parser.add_argument("--rotation", type=float, default=workspace.DEFAULT_ROTATION,
                        metavar="DEG", help="each of phi, theta, psi within +-DEG "
                                            f"(default {workspace.DEFAULT_ROTATION:g})")
    parser.add_argument("--stroke", metavar="LO:HI",
                        help="motor limits in mm for every link, e.g. --stroke -40:40 or "
                             "-40,40 (overrides the nominal's 'stroke')")
    parser.add_argument("--max-condition", type=float, default=workspace.DEFAULT_MAX_CONDITION,
                        metavar="C", help="singularity margin: largest condition number of the "
                                          "scaled inverse Jacobian allowed at a pose "
                                          f"(default {workspace.DEFAULT_MAX_CONDITION:g}; "
                                          "the default robot has 1.6 at home)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the random candidates (default 0: reproducible plans)")
    parser.add_argument("--candidates", type=int, default=workspace.DEFAULT_CANDIDATES,
                        metavar="N", help="random candidate poses to choose from "
                                          f"(default {workspace.DEFAULT_CANDIDATES})")
    parser.add_argument("--random-plans", type=int, default=10, metavar="R",
                        help="random plans to compare with (default 10; 0 skips)")
    parser.add_argument("--criterion", choices=planning.CRITERIA,
                        default=planning.DEFAULT_CRITERION,
                        help="I: least average predicted pose error over random poses within "
                             "the limits, exchanged from the D_s design; D: D_s-optimal on the "
                             f"robot's parameters (default {planning.DEFAULT_CRITERION})")
    parser.add_argument("--noise-um", type=float, default=1.0, metavar="UM",
                        help="CMM noise per probe point for the prediction (default 1 um)")
    parser.add_argument("--points-per-plane", type=int, default=4, metavar="N",
                        help="probe points per plane and pose (default 4)")
    parser.add_argument("--motors-out", metavar="motors.csv",
                        help="also write the nominal's motor displacements of the plan")
    parser.add_argument("--model", default="geometric", choices=("geometric", "drive"),
                        help="drive: also order the poses to determine the drive model "
                             "(calibrate --model drive)")
    parser.add_argument("--screw-pitch", type=float, metavar="MM",
                        help="ball-screw pitch (mm) of the drive model (with --model drive)")
    parser.add_argument("--harmonics", type=int, default=1, choices=(1, 2),
                        help="harmonics of the drive model's lead error (default 1)")


def backlash_text(std):
    """The motors' backlash std (mm, ``DriveDesign.std``: inf where undetermined) in words:
    the range over the determined motors, in um, and the undetermined ones named."""
    determined = np.isfinite(std)
    if not determined.any():
        return "every motor's backlash undetermined"
    lo, hi = std[determined].min() * 1e3, std[determined].max() * 1e3
    text = (f"predicted std {lo:.2f} um" if determined.sum() == 1
            else f"predicted std {lo:.2f}-{hi:.2f} um per motor")
    motors = [str(i + 1) for i in np.flatnonzero(~determined)]
    if motors:
        names = (f"motor {motors[0]}" if len(motors) == 1
                 else f"motors {', '.join(motors[:-1])} and {motors[-1]}")
        text += f", {names}'s backlash undetermined"
    return text


def run(args, diagnostics):
    plan, drive = plan_to_files(args.nominal, args.count, args.out, args.motors_out,
                                translation=args.translation, rotation=args.rotation,
                                stroke=args.stroke, max_condition=args.max_condition,
                                seed=args.seed, candidates=args.candidates,
                                random_plans=args.random_plans, criterion=args.criterion,
                                noise_um=args.noise_um, points_per_plane=args.points_per_plane,
                                model=args.model, screw_pitch_mm=args.screw_pitch,
                                harmonics=args.harmonics, diagnostics=diagnostics)
    limits = plan.limits
    print(f"plan: {args.count} poses (home + {args.count - 1}) chosen from {plan.candidates} "
          f"candidates within +-{limits.translation:g} mm, +-{limits.rotation:g} deg, "
          f"strokes [{limits.stroke[:, 0].min():g}, {limits.stroke[:, 1].max():g}] mm, "
          f"condition <= {limits.max_condition:g}")
    if plan.criterion == "I":
        criterion = (f"I-optimal (least average predicted pose error over "
                     f"{planning.WEIGHT_POSES} random poses), from the D_s-optimal design")
    else:
        criterion = "D-optimal (D_s on the robot's parameters)"
        if args.criterion == "I":
            criterion += " (not I: some unknowns stay undetermined)"
    print(f"criterion: {criterion}; {plan.design.exchanges} exchanges in "
          f"{plan.design.passes} passes; the plan determines {plan.rank} of "
          f"{plan.identifiable} identifiable combinations")
    print(f"predicted post-calibration pose error (RMS per axis over {plan.held_out} held-out "
          f"poses, CMM noise {args.noise_um:g} um, "
          f"{args.points_per_plane} points per plane):")
    print(f"  planned: {planned_error_words(plan.predicted)}")
    if plan.random_predicted:
        finite = [p for p in plan.random_predicted if np.isfinite(p.position_rms_mm)]
        if finite:
            pos = np.median([p.position_rms_mm for p in finite])
            ang = np.median([p.orientation_rms_rad for p in finite])
            ratio_p = pos / plan.predicted.position_rms_mm
            ratio_a = ang / plan.predicted.orientation_rms_rad
            print(f"  random:  {pose_error_words(pos, ang)} (median of "
                  f"{len(finite)} random plans of {args.count} poses, same limits; "
                  f"planned is {ratio_p:.2f}x / {ratio_a:.2f}x lower)")
        if len(finite) < len(plan.random_predicted):
            print(f"  ({len(plan.random_predicted) - len(finite)} random plans left parameters "
                  f"undetermined)")
    if drive is not None:
        print(f"drive model ({args.screw_pitch:g} mm pitch): poses ordered to be driven as "
              f"written, for the backlash: {backlash_text(drive.std)} (the plan's own order: "
              f"{backlash_text(drive.std_planned)})")
    print(f"wrote {args.out}" + (f" and {args.motors_out}" if args.motors_out else ""))
    return 0
