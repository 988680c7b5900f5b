"""``ik --params R.json --poses poses.csv --out motors.csv``: motor displacements of poses.

Closed-form inverse kinematics (paper eqn 9, SPEC.md branch rule) of every
pose of the poses CSV (``pose,x,y,z,phi,theta,psi``, mm and degrees) into the
motors CSV (``pose,h1..h6``, mm), by ``usecases.kinematics_tables``. An
unreachable pose is bad input: exit 2
naming the poses file's line and the link. Displacements outside a stroke
given in the parameters are written but warned about.

Parameters holding a drive model or a compliance term (``calibrate --model``;
the JSON keys ``drive_model``, ``compliance_model``) give the commands that
put the loaded robot's carriages where the geometry wants them: the rows are
the order the poses will be driven in, from home reached moving negative,
and the drive model is inverted row by row with the direction of each
motor's move (engine/identify/model_kinematics.model_inverse_kinematics).
"""

from ThreePlanesWorkbench.formats.output_paths import check_not_input
from ThreePlanesWorkbench.formats.tables import read_poses, write_motors
from ThreePlanesWorkbench.usecases.kinematics_tables import motors_of_poses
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
    h = motors_of_poses(params, table, args.poses, args.params, diagnostics)
    write_motors(args.out, table[0], h)
    return 0
