"""Pose planning (issue 9): limits, candidates, the D- and I-optimal exchanges, prediction."""
import itertools

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.plan import planning
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin_kinematics import solve_pose
from ThreePlanesWorkbench.core.errors import InputError


def polynomial_blocks(x, degree):
    """One-row blocks of polynomial regression y = sum c_j x^j, for the classic designs."""
    return np.stack([x ** j for j in range(degree + 1)], axis=1)[:, None, :]


# -- the exchange against designs known in closed form ------------------------------------


def test_exchange_finds_the_cubic_d_optimal_design():
    # Exact D-optimal 4-point design of the cubic on [-1, 1]: -1, -1/sqrt5, 1/sqrt5, 1
    # (the roots of (1 - x^2) P3'(x)); the grid step 0.01 bounds how close we can get.
    x = np.linspace(-1, 1, 201)
    design = planning.d_optimal_exchange(polynomial_blocks(x, 3), 4)
    chosen = np.sort(x[design.indices])
    s = 1 / np.sqrt(5)
    np.testing.assert_allclose(chosen, [-1, -s, s, 1], atol=0.006)


def test_exchange_improves_a_bad_greedy_start_to_the_quadratic_design():
    # Quadratic: the D-optimal design puts equal weight on -1, 0, 1. Without repeats on a
    # grid of step 0.05 the 9 points are the three nearest grid points of each support point.
    x = np.linspace(-1, 1, 41)
    design = planning.d_optimal_exchange(polynomial_blocks(x, 2), 9)
    chosen = np.sort(x[design.indices])
    np.testing.assert_allclose(chosen, [-1, -0.95, -0.9, -0.05, 0, 0.05, 0.9, 0.95, 1],
                               atol=1e-12)


def test_ds_optimality_targets_the_parameters_of_interest():
    # D_s for the quadratic coefficient alone puts weights 1/4, 1/2, 1/4 on -1, 0, 1,
    # whereas D puts 1/3 each: with 8 points, 4 (not 2 or 3) near the centre.
    x = np.linspace(-1, 1, 81)
    blocks = polynomial_blocks(x, 2)
    ds = planning.d_optimal_exchange(blocks, 8, interest=[2])
    d = planning.d_optimal_exchange(blocks, 8)
    near_centre = lambda idx: int(np.sum(np.abs(x[idx]) < 0.5))
    assert near_centre(ds.indices) == 4
    assert near_centre(d.indices) in (2, 3)
    assert sorted(ds.indices.tolist()) != sorted(d.indices.tolist())


def test_exchange_keeps_fixed_blocks_and_beats_random_designs():
    rng = np.random.default_rng(3)
    blocks = rng.normal(size=(300, 3, 8)) * rng.uniform(0.1, 3.0, (300, 1, 1))
    fixed = rng.normal(size=(1, 3, 8))
    design = planning.d_optimal_exchange(blocks, 6, fixed=fixed)
    assert len(set(design.indices.tolist())) == 6

    def logdet(idx):
        A = np.concatenate([fixed, blocks[idx]])
        return np.linalg.slogdet(np.einsum("kin,kim->nm", A, A))[1]

    best = logdet(design.indices)
    # The exchange starts from the greedy design (no passes) and only improves on it.
    greedy = planning.d_optimal_exchange(blocks, 6, fixed=fixed, max_passes=0)
    assert greedy.passes == 0 and design.exchanges > 0
    assert design.criterion > greedy.criterion
    # The criterion is log det of the column-scaled M: differences between designs are
    # those of the unscaled log det (D is scale invariant; the 1e-9 ridge is negligible).
    assert design.criterion - greedy.criterion == pytest.approx(
        best - logdet(greedy.indices), abs=1e-6)
    randoms = [logdet(rng.choice(300, 6, replace=False)) for _ in range(200)]
    assert best > max(randoms)
    # A local optimum of the exchange: no single swap improves it.
    for slot in range(6):
        for c in rng.choice(300, 40, replace=False):
            if c in design.indices:
                continue
            trial = design.indices.copy()
            trial[slot] = c
            assert logdet(trial) <= best + 1e-9


def test_trace_gains_are_the_decrease_of_the_weighted_variance():
    # Woodbury against the plain inverses: tr(A M^-1) - tr(A (M + B^T B)^-1).
    rng = np.random.default_rng(4)
    L = rng.normal(size=(7, 7))
    M = L @ L.T + np.eye(7)
    G = rng.normal(size=(5, 7))
    A = G.T @ G
    blocks = rng.normal(size=(9, 3, 7))
    direct = [np.trace(A @ np.linalg.inv(M)) - np.trace(A @ np.linalg.inv(M + b.T @ b))
              for b in blocks]
    np.testing.assert_allclose(planning._block_trace_gains(blocks, np.linalg.inv(M), A),
                               direct, rtol=1e-10)


def test_i_exchange_moves_the_quadratic_design_to_the_i_optimal_weights():
    # I-optimal for the quadratic averaged uniformly over [-1, 1]: weights 1/4, 1/2, 1/4 on
    # -1, 0, 1 (Atkinson & Donev), where D puts 1/3 each: with 8 grid points, 4 near 0.
    x = np.linspace(-1, 1, 41)
    blocks = polynomial_blocks(x, 2)
    average = np.einsum("ki,kj->ij", blocks[:, 0], blocks[:, 0]) / len(x)
    d = planning.d_optimal_exchange(blocks, 8)
    i = planning.i_optimal_exchange(blocks, d.indices, average)
    near_centre = lambda idx: int(np.sum(np.abs(x[idx]) < 0.5))
    assert near_centre(d.indices) == 3 and near_centre(i.indices) == 4
    assert np.sum(x[i.indices] < -0.5) == np.sum(x[i.indices] > 0.5) == 2
    variance = lambda idx: np.trace(average @ np.linalg.inv(
        np.einsum("kin,kim->nm", blocks[idx], blocks[idx])))
    assert i.criterion == pytest.approx(-variance(i.indices), rel=1e-6)
    assert variance(i.indices) < variance(d.indices)


def test_i_exchange_reaches_the_best_subset_of_a_small_grid():
    # Brute force over all C(11, 6) = 462 designs of the quadratic on 11 grid points.
    x = np.linspace(-1, 1, 11)
    blocks = polynomial_blocks(x, 2)
    average = np.einsum("ki,kj->ij", blocks[:, 0], blocks[:, 0]) / len(x)

    def variance(idx):
        return np.trace(average @ np.linalg.inv(np.einsum("kin,kim->nm", blocks[list(idx)],
                                                          blocks[list(idx)])))

    best = min(variance(c) for c in itertools.combinations(range(11), 6))
    start = planning.d_optimal_exchange(blocks, 6).indices
    design = planning.i_optimal_exchange(blocks, start, average)
    assert variance(design.indices) == pytest.approx(best, rel=1e-9)
    assert variance(design.indices) < variance(start)
    with pytest.raises(ValueError):
        planning.i_optimal_exchange(blocks, [1, 1], average)


def test_exchange_refuses_more_points_than_candidates():
    with pytest.raises(ValueError):
        planning.d_optimal_exchange(np.ones((3, 1, 2)), 4)


# -- workspace limits and candidates ------------------------------------------------------


def test_limits_are_validated():
    stroke = default_nominal().stroke
    with pytest.raises(InputError, match="stroke"):
        planning.WorkspaceLimits(stroke=None)
    with pytest.raises(InputError, match="contain the home"):
        planning.WorkspaceLimits(stroke=np.tile([1.0, 5.0], (6, 1)))
    with pytest.raises(InputError, match="rotation"):
        planning.WorkspaceLimits(rotation=95, stroke=stroke)
    with pytest.raises(InputError, match="translation"):
        planning.WorkspaceLimits(translation=-1, stroke=stroke)
    with pytest.raises(InputError, match="both 0"):
        planning.WorkspaceLimits(translation=0, rotation=0, stroke=stroke)


def test_check_poses_flags_each_limit():
    robot = default_nominal()
    limits = planning.WorkspaceLimits(translation=60, rotation=30,
                                      stroke=np.tile([-10, 10], (6, 1)), max_condition=5.0)
    poses = np.array([[0, 0, 0, 0, 0, 0],        # home: fine
                      [0, 0, 5, 0, 0, 0],        # all six carriages up by 5 mm: fine
                      [0, 0, 15, 0, 0, 0],       # 15 mm up: beyond the 10 mm strokes
                      [55, 0, 0, 0, 0, 0]])      # 55 mm sideways: out of the links' reach
    check = planning.check_poses(robot, poses, limits)
    # Pure z lifts move every carriage by exactly z (parallel vertical tracks).
    np.testing.assert_allclose(check.h[1], 5.0, atol=1e-12)
    np.testing.assert_allclose(check.h[2], 15.0, atol=1e-12)
    assert check.reachable.tolist() == [True, True, True, False]
    assert check.in_stroke.tolist() == [True, True, False, False]
    assert check.in_box.tolist() == [True] * 4
    assert check.ok.tolist() == [True, True, False, False]
    assert np.all(np.isnan(check.h[3])) and check.condition[3] == np.inf
    # The box: 5 mm up is outside +-4 mm although within the strokes.
    small = planning.WorkspaceLimits(translation=4, rotation=30, stroke=limits.stroke)
    boxed = planning.check_poses(robot, poses[:2], small)
    assert boxed.in_stroke.tolist() == [True, True]
    assert boxed.in_box.tolist() == [True, False] and boxed.ok.tolist() == [True, False]
    # The singularity margin: a tilt that raises the condition number above the limit.
    tilted = np.array([[0, 0, 0, 0, 25, 0]])
    c = planning.check_poses(robot, tilted, planning.WorkspaceLimits(
        translation=60, rotation=30, stroke=np.tile([-60, 60], (6, 1)), max_condition=1e9))
    assert c.ok[0]
    assert c.condition[0] == pytest.approx(kinematics.jacobian_condition(
        robot, pose_to_matrix(tilted[0]), c.h[0]))
    tight = planning.WorkspaceLimits(translation=60, rotation=30,
                                     stroke=np.tile([-60, 60], (6, 1)),
                                     max_condition=0.5 * (c.condition[0] + 1.57))
    assert not planning.check_poses(robot, tilted, tight).ok[0]


def test_candidates_respect_the_limits_and_reach_the_edge():
    robot = default_nominal()
    limits = planning.WorkspaceLimits(translation=20, rotation=10, stroke=robot.stroke,
                                      max_condition=4.0)
    rng = np.random.default_rng(0)
    poses, h = planning.candidate_poses(robot, limits, 300, rng)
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
    out = planning.check_poses(robot, edge * 1.02, limits)
    assert np.all(~out.ok)
    assert np.mean(out.in_box) > 0.2


def test_impossible_limits_are_an_input_error():
    robot = default_nominal()
    limits = planning.WorkspaceLimits(translation=20, rotation=10,
                                      stroke=np.tile([-1e-3, 1e-3], (6, 1)))
    with pytest.raises(InputError, match="reachable within the strokes"):
        planning.random_feasible_poses(robot, limits, 5, np.random.default_rng(0), max_rounds=3)


# -- prediction ---------------------------------------------------------------------------


def test_pose_sensitivity_matches_the_twins_independent_solver():
    # Finite differences of the twin's own pose solver (scipy least_squares, not
    # kinematics.py) at fixed h; central differences with a 1e-4 step and a solver that
    # closes the links to 1e-10 mm are good to ~1e-5 relative.
    robot = default_nominal()
    pose = np.array([3.0, -2.0, 4.0, 2.0, -1.5, 3.0])
    T = pose_to_matrix(pose)
    h = kinematics.inverse_kinematics(robot, T)
    G = planning.pose_sensitivity(robot, T, h)
    v = robot.to_vector()
    step = 1e-4
    for j in (0, 4, 7, 9, 23, 38, 59):   # P, B, u and l of several links
        pair = []
        for sign in (1, -1):
            w = v.copy()
            w[j] += sign * step
            pair.append(solve_pose(RobotParameters.from_vector(w), h, T0=T))
        Tp, Tm = pair
        dt = (Tp[:3, 3] - Tm[:3, 3]) / (2 * step)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * step) @ T[:3, :3].T
        dw = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        np.testing.assert_allclose(G[:, j], np.r_[dt, dw], atol=2e-5 * np.abs(G).max())


def test_predicted_pose_error_is_the_propagated_covariance():
    rng = np.random.default_rng(1)
    G = rng.normal(size=(50, 6, 4))
    L = rng.normal(size=(4, 4))
    C = L @ L.T
    pred = planning.predicted_pose_error(C, G)
    # Monte Carlo of the same linear map: errors G p with p ~ N(0, C).
    p = rng.multivariate_normal(np.zeros(4), C, size=4000)
    e = np.einsum("jan,sn->sja", G, p)
    mc = np.sqrt(np.mean(e ** 2, axis=(0, 1)))
    np.testing.assert_allclose(pred.per_axis, mc, rtol=0.06)  # 4000*50 samples: ~2% noise
    assert pred.position_rms_mm == pytest.approx(np.sqrt(np.mean(pred.per_axis[:3] ** 2)))


def test_pseudo_inverse_leaves_out_gauge_directions():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(30, 5))
    A[:, 4] = A[:, 0] + 2 * A[:, 1]          # column 4 duplicates a combination: rank 4
    A[:, 2] *= 1000.0                        # badly scaled but determined
    C, rank = planning.pseudo_inverse_covariance(A.T @ A)
    assert rank == 4
    # On the determined columns alone the covariance is the plain inverse.
    # Parameters 2 and 3 are estimable (the null vector (1, 2, 0, 0, -1) has no part in
    # them): any generalised inverse gives them the covariance of the problem without
    # the duplicate column.
    B = A[:, :4]
    np.testing.assert_allclose(C[np.ix_([2, 3], [2, 3])], np.linalg.inv(B.T @ B)[2:, 2:],
                               rtol=1e-6)


# -- the planner on the full method and the digital twin -----------------------------------


@pytest.mark.slow
def test_a_plan_calibrates_the_twin_better_than_random_poses_as_predicted():
    from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    from ThreePlanesWorkbench.engine.verify.verification import verify

    twin = make_twin(seed=11)
    limits = planning.WorkspaceLimits(stroke=twin.nominal.stroke)
    rng = np.random.default_rng(11)
    fractions = []
    plan = planning.plan_poses(twin.nominal, 20, limits, rng=rng, candidates=300,
                               random_plans=3, held_out=60,
                               progress=lambda f, message: fractions.append(f))
    assert fractions[0] == 0.0 and fractions[-1] == 1.0 and fractions == sorted(fractions)
    assert np.all(plan.poses[0] == 0) and np.all(plan.h[0] == 0)
    assert len(plan.poses) == 20 and np.all(planning.check_poses(twin.nominal, plan.poses,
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

    _, h_random = planning.random_feasible_poses(twin.nominal, limits, 19, rng)
    planned = error(plan.h)
    random = error(np.vstack([np.zeros((1, 6)), h_random]))
    assert planned < random
    # One calibration's error is one draw around the prediction (a quadratic form of a
    # 48-dimensional Gaussian over 30 poses, ~25 % spread; the benchmark averages many):
    # within a factor 2 it is the prediction of the same thing.
    assert 0.5 < planned / plan.predicted.position_rms_mm < 2.0
