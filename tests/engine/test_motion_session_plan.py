"""A session's plan (motion.session_plan): a pose outside the strokes or out of reach is refused
before anything is sent, naming the pose and the poses file's line."""
import numpy as np
import pytest

from ThreePlanesWorkbench.formats.tables import read_poses
from ThreePlanesWorkbench.motion.safety import MotionLimits, MoveRefused
from ThreePlanesWorkbench.motion.session_plan import plan_session


def test_refused_pose_stops_the_session_before_anything_is_sent(tmp_path, twin):
    limits = MotionLimits.for_params(twin.nominal)
    poses = np.array([[0, 0, 0, 0, 0, 0], [0, 0, 60.0, 0, 0, 0]])
    with pytest.raises(MoveRefused, match="pose 1 .* outside the stroke: link 1"):
        plan_session(twin.nominal, [0, 1], poses, limits)
    with pytest.raises(MoveRefused, match="pose 7 .* is unreachable: link 1"):
        plan_session(twin.nominal, [0, 7], [[0] * 6, [300.0, 0, 0, 0, 0, 0]], limits)


def test_refused_pose_names_the_poses_file_and_its_line(tmp_path, twin):
    limits = MotionLimits.for_params(twin.nominal)
    source = str(tmp_path / "poses.csv")
    with open(source, "w") as f:
        f.write("pose,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n# a comment\n7,300,0,0,0,0,0\n")
    lines = read_poses(source).lines
    with pytest.raises(MoveRefused, match="pose 7 .* is unreachable") as caught:
        plan_session(twin.nominal, [0, 7], [[0] * 6, [300.0, 0, 0, 0, 0, 0]], limits,
                     source=source, lines=lines)
    assert (caught.value.file, caught.value.line) == (source, 4)
    with pytest.raises(MoveRefused, match="outside the stroke") as caught:
        plan_session(twin.nominal, [0, 7], [[0] * 6, [0, 0, 60.0, 0, 0, 0]], limits,
                     source=source, lines=lines)
    assert (caught.value.file, caught.value.line) == (source, 4)
