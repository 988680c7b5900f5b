"""The Drive the robot panel's plan (usecases/poses_plan.py): poses written home first, and
what they predict in words."""
import types

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.plan import workspace
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.formats.tables import read_poses
from ThreePlanesWorkbench.usecases.poses_plan import plan_poses_file, predicted_error_words


@pytest.mark.slow  # two plans: seconds of CPU
def test_the_plan_is_written_home_first_and_the_same_inputs_give_the_same_plan(tmp_path):
    nominal = default_nominal()
    limits = workspace.WorkspaceLimits(translation=8.0, rotation=4.0, stroke=nominal.stroke,
                                       max_condition=workspace.DEFAULT_MAX_CONDITION)
    calls = []
    first = plan_poses_file(nominal, 12, limits, tmp_path / "a.csv", "I",
                            progress=lambda f, m: calls.append(f))
    again = plan_poses_file(nominal, 12, limits, tmp_path / "b.csv", "I")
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


def plan_of(position_mm, identifiable=57, rank=57, unknowns=57):
    predicted = types.SimpleNamespace(position_rms_mm=position_mm,
                                      orientation_rms_rad=np.radians(0.5 / 60))
    return types.SimpleNamespace(predicted=predicted, held_out=200, identifiable=identifiable,
                                 rank=rank, unknowns=unknowns)


def test_the_three_outcomes_in_words():
    assert predicted_error_words(plan_of(0.0012), 21) == (
        "predicted post-calibration pose error 1.20 um, 0.500' (RMS per axis over 200 poses, "
        "CMM noise 1 um)", True)
    assert predicted_error_words(plan_of(np.inf, identifiable=54), 21) == (
        "predicted post-calibration pose error unbounded: poses within these limits "
        "determine only 54 of the 57 unknowns whatever their number; widen the translation "
        "or rotation", False)
    # 8 poses of rank 45: 12 missing, six a pose at most: 2 more, 10 in all
    assert predicted_error_words(plan_of(np.inf, rank=45), 8) == (
        "predicted post-calibration pose error unbounded: 8 poses determine 45 of the 57 "
        "unknowns; the calibration needs at least 10 poses (home included; each pose adds "
        "at most 6): plan 10 or more", False)
