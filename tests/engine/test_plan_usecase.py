"""Planning to files (usecases/plan.py): the Drive the robot panel's plan of a nominal in
memory, and the ``plan`` command's of a nominal file, are the same plan."""
import json

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.plan import workspace
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.formats.tables import read_poses
from ThreePlanesWorkbench.usecases.plan import plan_poses_to_files, plan_to_files
from ThreePlanesWorkbench.usecases.plan_prediction_words import predicted_error_words


@pytest.mark.slow  # two plans: seconds of CPU
def test_the_plan_is_written_home_first_and_the_same_inputs_give_the_same_plan(tmp_path):
    nominal = default_nominal()
    limits = workspace.WorkspaceLimits(translation=8.0, rotation=4.0, stroke=nominal.stroke,
                                       max_condition=workspace.DEFAULT_MAX_CONDITION)
    calls = []
    first, drive = plan_poses_to_files(nominal, 12, limits, tmp_path / "a.csv", criterion="I",
                                       progress=lambda f, m: calls.append(f))
    again, _ = plan_poses_to_files(nominal, 12, limits, tmp_path / "b.csv", criterion="I")
    assert drive is None and first.random_predicted == []   # geometric; no random plans
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    numbers, poses = read_poses(str(tmp_path / "a.csv"))
    assert list(numbers) == list(range(12))
    np.testing.assert_allclose(poses[0], 0.0, atol=1e-9)  # home first
    np.testing.assert_allclose(poses, first.poses, atol=1e-6)  # as planned (file rounding)
    assert np.all(np.abs(poses[:, :3]) <= 8.0 + 1e-9)
    assert np.all(np.abs(poses[:, 3:]) <= 4.0 + 1e-9)
    assert calls and np.array_equal(first.poses, again.poses)
    text, bounded = predicted_error_words(first, 12)
    assert bounded and text.startswith("predicted post-calibration pose error ")


@pytest.mark.slow  # two plans: seconds of CPU
def test_the_command_plans_a_nominal_file_as_the_panel_plans_it_in_memory(tmp_path):
    nominal = default_nominal()
    path = tmp_path / "nominal.json"
    path.write_text(json.dumps(nominal.to_dict()))
    by_file, _ = plan_to_files(str(path), 9, str(tmp_path / "file.csv"), translation=6.0,
                               rotation=3.0, random_plans=0, criterion="D")
    limits = workspace.WorkspaceLimits(translation=6.0, rotation=3.0, stroke=nominal.stroke,
                                       max_condition=workspace.DEFAULT_MAX_CONDITION)
    in_memory, _ = plan_poses_to_files(nominal, 9, limits, tmp_path / "memory.csv",
                                       criterion="D")
    assert (tmp_path / "file.csv").read_bytes() == (tmp_path / "memory.csv").read_bytes()
    np.testing.assert_array_equal(by_file.poses, in_memory.poses)
