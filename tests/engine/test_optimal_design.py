"""The D- and I-optimal exchanges (engine/plan/optimal_design.py) against designs known
in closed form and by brute force."""
import itertools

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.plan import optimal_design


def polynomial_blocks(x, degree):
    """One-row blocks of polynomial regression y = sum c_j x^j, for the classic designs."""
    return np.stack([x ** j for j in range(degree + 1)], axis=1)[:, None, :]


# -- the exchange against designs known in closed form ------------------------------------


def test_exchange_finds_the_cubic_d_optimal_design():
    # Exact D-optimal 4-point design of the cubic on [-1, 1]: -1, -1/sqrt5, 1/sqrt5, 1
    # (the roots of (1 - x^2) P3'(x)); the grid step 0.01 bounds how close we can get.
    x = np.linspace(-1, 1, 201)
    design = optimal_design.d_optimal_exchange(polynomial_blocks(x, 3), 4)
    chosen = np.sort(x[design.indices])
    s = 1 / np.sqrt(5)
    np.testing.assert_allclose(chosen, [-1, -s, s, 1], atol=0.006)


def test_exchange_improves_a_bad_greedy_start_to_the_quadratic_design():
    # Quadratic: the D-optimal design puts equal weight on -1, 0, 1. Without repeats on a
    # grid of step 0.05 the 9 points are the three nearest grid points of each support point.
    x = np.linspace(-1, 1, 41)
    design = optimal_design.d_optimal_exchange(polynomial_blocks(x, 2), 9)
    chosen = np.sort(x[design.indices])
    np.testing.assert_allclose(chosen, [-1, -0.95, -0.9, -0.05, 0, 0.05, 0.9, 0.95, 1],
                               atol=1e-12)


def test_ds_optimality_targets_the_parameters_of_interest():
    # D_s for the quadratic coefficient alone puts weights 1/4, 1/2, 1/4 on -1, 0, 1,
    # whereas D puts 1/3 each: with 8 points, 4 (not 2 or 3) near the centre.
    x = np.linspace(-1, 1, 81)
    blocks = polynomial_blocks(x, 2)
    ds = optimal_design.d_optimal_exchange(blocks, 8, interest=[2])
    d = optimal_design.d_optimal_exchange(blocks, 8)
    near_centre = lambda idx: int(np.sum(np.abs(x[idx]) < 0.5))
    assert near_centre(ds.indices) == 4
    assert near_centre(d.indices) in (2, 3)
    assert sorted(ds.indices.tolist()) != sorted(d.indices.tolist())


def test_exchange_keeps_fixed_blocks_and_beats_random_designs():
    rng = np.random.default_rng(3)
    blocks = rng.normal(size=(300, 3, 8)) * rng.uniform(0.1, 3.0, (300, 1, 1))
    fixed = rng.normal(size=(1, 3, 8))
    design = optimal_design.d_optimal_exchange(blocks, 6, fixed=fixed)
    assert len(set(design.indices.tolist())) == 6

    def logdet(idx):
        A = np.concatenate([fixed, blocks[idx]])
        return np.linalg.slogdet(np.einsum("kin,kim->nm", A, A))[1]

    best = logdet(design.indices)
    # The exchange starts from the greedy design (no passes) and only improves on it.
    greedy = optimal_design.d_optimal_exchange(blocks, 6, fixed=fixed, max_passes=0)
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
    np.testing.assert_allclose(optimal_design._block_trace_gains(blocks, np.linalg.inv(M), A),
                               direct, rtol=1e-10)


def test_i_exchange_moves_the_quadratic_design_to_the_i_optimal_weights():
    # I-optimal for the quadratic averaged uniformly over [-1, 1]: weights 1/4, 1/2, 1/4 on
    # -1, 0, 1 (Atkinson & Donev), where D puts 1/3 each: with 8 grid points, 4 near 0.
    x = np.linspace(-1, 1, 41)
    blocks = polynomial_blocks(x, 2)
    average = np.einsum("ki,kj->ij", blocks[:, 0], blocks[:, 0]) / len(x)
    d = optimal_design.d_optimal_exchange(blocks, 8)
    i = optimal_design.i_optimal_exchange(blocks, d.indices, average)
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
    start = optimal_design.d_optimal_exchange(blocks, 6).indices
    design = optimal_design.i_optimal_exchange(blocks, start, average)
    assert variance(design.indices) == pytest.approx(best, rel=1e-9)
    assert variance(design.indices) < variance(start)
    with pytest.raises(ValueError):
        optimal_design.i_optimal_exchange(blocks, [1, 1], average)


def test_exchange_refuses_more_points_than_candidates():
    with pytest.raises(ValueError):
        optimal_design.d_optimal_exchange(np.ones((3, 1, 2)), 4)
