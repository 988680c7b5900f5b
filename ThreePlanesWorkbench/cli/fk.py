"""``fk --params R.json --motors motors.csv --out poses.csv``: poses of motor displacements.

Newton forward kinematics (analytic Jacobian, batched, from home) of every
row of the motors CSV (``pose,h1..h6``, mm) into the poses CSV
(``pose,x,y,z,phi,theta,psi``, mm and degrees, bTp) by
``usecases.kinematics_tables``. Displacements that no
pose closes are bad input: exit 2 naming the motors file's line;
displacements outside a stroke given in the parameters are warned about.

With a drive model or a compliance term in the parameters (``calibrate
--model``), the rows are commands driven in order from home (reached moving
negative): the carriages are where the drive model puts them, the links
shortened under the load (engine/identify/model_kinematics.model_forward_kinematics).
"""

from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose
from ThreePlanesWorkbench.formats.output_paths import check_not_input
from ThreePlanesWorkbench.formats.tables import read_motors, write_poses
from ThreePlanesWorkbench.usecases.kinematics_tables import poses_of_motors
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters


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
    T = poses_of_motors(params, table, args.motors, args.params, diagnostics)
    write_poses(args.out, table[0], matrix_to_pose(T))
    return 0
