"""The kinematics of the SPEC's tables (usecases/kinematics_tables.py): rows of motors to
poses and back, and the file and line of a row no pose closes or out of reach."""
import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.tables import PoseTable
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.usecases.kinematics_tables import motors_of_poses, poses_of_motors

POSES = np.array([[0, 0, 0, 0, 0, 0], [5.0, -3.0, 2.0, 1.0, -2.0, 3.0],
                  [-4.0, 6.0, -1.0, -3.0, 2.0, 1.0]])


def table(values, first_line=2):
    numbers = np.arange(len(values))
    return PoseTable(numbers, np.asarray(values, float), source="t.csv",
                     lines={int(p): first_line + int(p) for p in numbers})


def test_motors_of_poses_and_back_give_the_poses():
    params = default_nominal()
    diagnostics = Diagnostics()
    h = motors_of_poses(params, table(POSES), "poses.csv", "r.json", diagnostics)
    T = poses_of_motors(params, table(h), "motors.csv", "r.json", diagnostics)
    np.testing.assert_allclose(matrix_to_pose(T), POSES, atol=1e-8)  # mm, degrees
    assert not diagnostics


def test_a_row_no_pose_closes_names_its_line():
    h = np.zeros((3, 6))
    h[2, 0] = 300.0  # beyond the 95 mm link from its track
    with pytest.raises(InputError) as error:
        poses_of_motors(default_nominal(), table(h), "motors.csv", "r.json", Diagnostics())
    assert (error.value.file, error.value.line) == ("motors.csv", 4)
    assert error.value.message.startswith("pose 2: no platform pose closes all six links")


def test_a_pose_out_of_reach_names_its_line_and_a_stroke_exceeded_is_warned():
    far = np.vstack([POSES, [500.0, 0, 0, 0, 0, 0]])
    with pytest.raises(InputError) as error:
        motors_of_poses(default_nominal(), table(far), "poses.csv", "r.json", Diagnostics())
    assert (error.value.file, error.value.line) == ("poses.csv", 5)
    assert "pose 3 is unreachable: link" in error.value.message
    diagnostics = Diagnostics()
    high = np.array([[0, 0, 0, 0, 0, 0], [0, 0, 45.0, 0, 0, 0]])  # 45 mm up: strokes +-40
    motors_of_poses(default_nominal(), table(high), "poses.csv", "r.json", diagnostics)
    assert diagnostics and all(d.file == "poses.csv" and d.line == 3 for d in diagnostics)
