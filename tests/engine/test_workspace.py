"""Workspace limits, poses checked against them and candidate poses (engine/plan/workspace.py)."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.plan import workspace
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.core.errors import InputError


# -- workspace limits and candidates ------------------------------------------------------


def test_limits_are_validated():
    stroke = default_nominal().stroke
    with pytest.raises(InputError, match="stroke"):
        workspace.WorkspaceLimits(stroke=None)
    with pytest.raises(InputError, match="contain the home"):
        workspace.WorkspaceLimits(stroke=np.tile([1.0, 5.0], (6, 1)))
    with pytest.raises(InputError, match="rotation"):
        workspace.WorkspaceLimits(rotation=95, stroke=stroke)
    with pytest.raises(InputError, match="translation"):
        workspace.WorkspaceLimits(translation=-1, stroke=stroke)
    with pytest.raises(InputError, match="both 0"):
        workspace.WorkspaceLimits(translation=0, rotation=0, stroke=stroke)


def test_check_poses_flags_each_limit():
    robot = default_nominal()
    limits = workspace.WorkspaceLimits(translation=60, rotation=30,
                                      stroke=np.tile([-10, 10], (6, 1)), max_condition=5.0)
    poses = np.array([[0, 0, 0, 0, 0, 0],        # home: fine
                      [0, 0, 5, 0, 0, 0],        # all six carriages up by 5 mm: fine
                      [0, 0, 15, 0, 0, 0],       # 15 mm up: beyond the 10 mm strokes
                      [55, 0, 0, 0, 0, 0]])      # 55 mm sideways: out of the links' reach
    check = workspace.check_poses(robot, poses, limits)
    # Pure z lifts move every carriage by exactly z (parallel vertical tracks).
    np.testing.assert_allclose(check.h[1], 5.0, atol=1e-12)
    np.testing.assert_allclose(check.h[2], 15.0, atol=1e-12)
    assert check.reachable.tolist() == [True, True, True, False]
    assert check.in_stroke.tolist() == [True, True, False, False]
    assert check.in_box.tolist() == [True] * 4
    assert check.ok.tolist() == [True, True, False, False]
    assert np.all(np.isnan(check.h[3])) and check.condition[3] == np.inf
    # The box: 5 mm up is outside +-4 mm although within the strokes.
    small = workspace.WorkspaceLimits(translation=4, rotation=30, stroke=limits.stroke)
    boxed = workspace.check_poses(robot, poses[:2], small)
    assert boxed.in_stroke.tolist() == [True, True]
    assert boxed.in_box.tolist() == [True, False] and boxed.ok.tolist() == [True, False]
    # The singularity margin: a tilt that raises the condition number above the limit.
    tilted = np.array([[0, 0, 0, 0, 25, 0]])
    c = workspace.check_poses(robot, tilted, workspace.WorkspaceLimits(
        translation=60, rotation=30, stroke=np.tile([-60, 60], (6, 1)), max_condition=1e9))
    assert c.ok[0]
    assert c.condition[0] == pytest.approx(kinematics.jacobian_condition(
        robot, pose_to_matrix(tilted[0]), c.h[0]))
    tight = workspace.WorkspaceLimits(translation=60, rotation=30,
                                     stroke=np.tile([-60, 60], (6, 1)),
                                     max_condition=0.5 * (c.condition[0] + 1.57))
    assert not workspace.check_poses(robot, tilted, tight).ok[0]


def test_candidates_respect_the_limits_and_reach_the_edge():
    robot = default_nominal()
    limits = workspace.WorkspaceLimits(translation=20, rotation=10, stroke=robot.stroke,
                                      max_condition=4.0)
    rng = np.random.default_rng(0)
    poses, h = workspace.candidate_poses(robot, limits, 300, rng)
    assert len(poses) > 250
    assert np.all(np.abs(poses) <= limits.box + 1e-9)
    # h is the nominal's IK of the poses, within the strokes, away from singularities.
    T = pose_to_matrix(poses)
    np.testing.assert_allclose(h, kinematics.inverse_kinematics(robot, T), atol=1e-12)
    assert np.all((h >= -40) & (h <= 40))
    assert np.all(kinematics.jacobian_condition(robot, T, h) <= 4.0)
    # The pushed three quarters lie on the edge: a little farther out along the ray is
    # infeasible or outside the box; and the strokes or the condition bind on some of them.
    edge = poses[300 // 4:]
    out = workspace.check_poses(robot, edge * 1.02, limits)
    assert np.all(~out.ok)
    assert np.mean(out.in_box) > 0.2


def test_impossible_limits_are_an_input_error():
    robot = default_nominal()
    limits = workspace.WorkspaceLimits(translation=20, rotation=10,
                                      stroke=np.tile([-1e-3, 1e-3], (6, 1)))
    with pytest.raises(InputError, match="reachable within the strokes"):
        workspace.random_feasible_poses(robot, limits, 5, np.random.default_rng(0), max_rounds=3)
