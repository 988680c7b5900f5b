"""Planning a session from files (usecases.session_plan_files): the poses file's line of a refused
pose, the header's options."""
import numpy as np
import pytest

from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.motion.safety import MotionLimits, MoveRefused
from ThreePlanesWorkbench.usecases.session_plan_files import plan_session_poses


def test_the_panels_plan_from_a_poses_file_names_the_line_of_a_refused_pose(tmp_path, twin):
    limits = MotionLimits.for_params(twin.nominal, max_feed=3000.0)
    poses = tmp_path / "poses.csv"
    write_poses(str(poses), [0, 1, 2], np.array([np.zeros(6), [1.0, 0, 2, 0, 1, 0],
                                                 [0, 0, 80.0, 0, 0, 0]]))
    with pytest.raises(MoveRefused) as refused:
        plan_session_poses(twin.nominal, limits, str(poses), port="tpsim://x")
    assert (refused.value.file, refused.value.line) == (str(poses), 4)  # header + 3 rows
    write_poses(str(poses), [0, 1], np.array([np.zeros(6), [1.0, 0, 2, 0, 1, 0]]))
    planned = plan_session_poses(twin.nominal, limits, str(poses), port="tpsim://x",
                                 dialect="grbl")
    assert planned["options"] == {"port": "tpsim://x", "dialect": "grbl",
                                  "poses_file": str(poses)}
    np.testing.assert_allclose([p["h"] for p in planned["plan"]],
                               twin.motors_for(np.array([np.zeros(6), [1.0, 0, 2, 0, 1, 0]])),
                               atol=1e-9)
