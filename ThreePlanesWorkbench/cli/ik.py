"""``ik --params R.json --poses poses.csv --out motors.csv``: motor displacements of poses.

Closed-form inverse kinematics (paper eqn 9, SPEC.md branch rule) of every
pose of the poses CSV (``pose,x,y,z,phi,theta,psi``, mm and degrees) into the
motors CSV (``pose,h1..h6``, mm). An unreachable pose is bad input: exit 2
naming the poses file's line and the link. Displacements outside a stroke
given in the parameters are written but warned about.

Parameters holding a drive model or a compliance term (``calibrate --model``;
the JSON keys ``drive_model``, ``compliance_model``) give the commands that
put the loaded robot's carriages where the geometry wants them: the rows are
the order the poses will be driven in, from home reached moving negative,
and the drive model is inverted row by row with the direction of each
motor's move (engine/identify/model_kinematics.model_inverse_kinematics).
"""

import numpy as np

from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import (UnreachablePoseError,
                                                          outside_stroke_text, within_stroke)
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.output_paths import check_not_input
from ThreePlanesWorkbench.formats.tables import read_poses, write_motors
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters


def add_arguments(parser):
    parser.add_argument("--params", required=True, metavar="R.json",
                        help="robot parameters (SPEC JSON)")
    parser.add_argument("--poses", required=True, metavar="POSES.csv",
                        help="pose,x,y,z,phi,theta,psi (mm, deg): bTp of each pose")
    parser.add_argument("--out", required=True, metavar="MOTORS.csv",
                        help="output: pose,h1,...,h6 (mm from home)")


def run(args, diagnostics):
    check_not_input([args.out], [args.params, args.poses])
    params = read_parameters(args.params, diagnostics=diagnostics)
    table = read_poses(args.poses)
    poses, vectors = table
    try:
        drive, compliance = models_of(params)
    except ValueError as exc:
        raise InputError(str(exc), file=args.params) from None
    try:
        h, consistent = model_inverse_kinematics(params, pose_to_matrix(vectors), drive,
                                                 compliance)
    except UnreachablePoseError as exc:
        pose = int(poses[exc.pose_index])
        why = (f"its platform joint is {exc.shortfall:.4g} mm beyond the link length from "
               f"its track" if np.isfinite(exc.shortfall) else "too far for floating point")
        raise InputError(f"pose {pose} is unreachable: link {exc.link} cannot reach it ({why})",
                         file=args.poses, line=table.lines[pose]) from None
    for k, j in np.argwhere(~consistent):
        diagnostics.warn(f"pose {int(poses[k])}: motor {j + 1} moves less than its backlash "
                         f"from the previous pose, so no single move puts it there; approach "
                         f"it from farther", file=args.poses, line=table.lines[int(poses[k])])
    inside = within_stroke(params, h)
    for k, j in np.argwhere(~inside):
        diagnostics.warn(outside_stroke_text(int(poses[k]), j, h[k, j], params.stroke[j]),
                         file=args.poses, line=table.lines[int(poses[k])])
    write_motors(args.out, poses, h)
    return 0
