"""``fk --params R.json --motors motors.csv --out poses.csv``: poses of motor displacements.

Newton forward kinematics (analytic Jacobian, batched, from home) of every
row of the motors CSV (``pose,h1..h6``, mm) into the poses CSV
(``pose,x,y,z,phi,theta,psi``, mm and degrees, bTp). Displacements that no
pose closes are bad input: exit 2 naming the motors file's line;
displacements outside a stroke given in the parameters are warned about.

With a drive model or a compliance term in the parameters (``calibrate
--model``), the rows are commands driven in order from home (reached moving
negative): the carriages are where the drive model puts them, the links
shortened under the load (engine/identify/model_kinematics.model_forward_kinematics).
"""

import numpy as np

from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_forward_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose
from ThreePlanesWorkbench.engine.robot.drive_model import last_directions
from ThreePlanesWorkbench.engine.robot.kinematics import (forward_kinematics, outside_stroke_text,
                                                          within_stroke)
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.output_paths import check_not_input
from ThreePlanesWorkbench.formats.tables import read_motors, write_poses
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters

#: Link residual (mm) at which a pose counts as solved.
TOLERANCE_MM = 1e-9
MAX_ITERATIONS = 50


def add_arguments(parser):
    parser.add_argument("--params", required=True, metavar="R.json",
                        help="robot parameters (SPEC JSON)")
    parser.add_argument("--motors", required=True, metavar="MOTORS.csv",
                        help="pose,h1,...,h6 (mm from home)")
    parser.add_argument("--out", required=True, metavar="POSES.csv",
                        help="output: pose,x,y,z,phi,theta,psi (mm, deg)")


def run(args, diagnostics):
    check_not_input([args.out], [args.params, args.motors])
    params = read_parameters(args.params, diagnostics=diagnostics)
    table = read_motors(args.motors)
    poses, h = table
    for k, j in np.argwhere(~within_stroke(params, h)):
        diagnostics.warn(outside_stroke_text(int(poses[k]), j, h[k, j], params.stroke[j]),
                         file=args.motors, line=table.lines[int(poses[k])])
    try:
        drive, compliance = models_of(params)
    except ValueError as exc:
        raise InputError(str(exc), file=args.params) from None
    carriages = h if drive is None else drive.carriage(h, last_directions(h))
    T, info = forward_kinematics(params, carriages, tol=TOLERANCE_MM, max_iter=MAX_ITERATIONS,
                                 full_output=True)
    failed = np.flatnonzero(~info["converged"])
    if failed.size:
        k = int(failed[0])
        pose = int(poses[k])
        more = f" ({failed.size} such rows)" if failed.size > 1 else ""
        raise InputError(f"pose {pose}: no platform pose closes all six links at these "
                         f"displacements (Newton from home stopped at a link residual of "
                         f"{info['residual'][k]:.3g} mm){more}", file=args.motors,
                         line=table.lines[pose])
    if compliance is not None:
        T = model_forward_kinematics(params, h, drive, compliance)
    write_poses(args.out, poses, matrix_to_pose(T))
    return 0
