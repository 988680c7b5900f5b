"""Pose planning: the planner on the full method and the digital twin."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.plan import planning, workspace


# -- the planner on the full method and the digital twin -----------------------------------


@pytest.mark.slow
def test_a_plan_calibrates_the_twin_better_than_random_poses_as_predicted():
    from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    from ThreePlanesWorkbench.engine.verify.verification import verify

    twin = make_twin(seed=11)
    limits = workspace.WorkspaceLimits(stroke=twin.nominal.stroke)
    rng = np.random.default_rng(11)
    fractions = []
    plan = planning.plan_poses(twin.nominal, 20, limits, rng=rng, candidates=300,
                               random_plans=3, held_out=60,
                               progress=lambda f, message: fractions.append(f))
    assert fractions[0] == 0.0 and fractions[-1] == 1.0 and fractions == sorted(fractions)
    assert np.all(plan.poses[0] == 0) and np.all(plan.h[0] == 0)
    assert len(plan.poses) == 20 and np.all(workspace.check_poses(twin.nominal, plan.poses,
                                                                 limits).ok)
    assert plan.rank == plan.identifiable == 57      # 48 robot + 6 CMM frame + 3 planes
    assert plan.criterion == "I"
    predicted_random = np.median([p.position_rms_mm for p in plan.random_predicted])
    assert plan.predicted.position_rms_mm < predicted_random / 1.5

    desired = twin.random_poses(30, rng=rng)

    def error(h):
        result = calibrate(twin.nominal, twin.measure(h), (np.arange(len(h)), h))
        rms = verify(result.params, desired, twin.true_pose).statistics["rms"]
        return np.sqrt(np.mean(rms[:3] ** 2)) * 1e-3          # mm

    _, h_random = workspace.random_feasible_poses(twin.nominal, limits, 19, rng)
    planned = error(plan.h)
    random = error(np.vstack([np.zeros((1, 6)), h_random]))
    assert planned < random
    # One calibration's error is one draw around the prediction (a quadratic form of a
    # 48-dimensional Gaussian over 30 poses, ~25 % spread; the benchmark averages many):
    # within a factor 2 it is the prediction of the same thing.
    assert 0.5 < planned / plan.predicted.position_rms_mm < 2.0
