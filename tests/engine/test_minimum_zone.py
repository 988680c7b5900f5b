"""Minimum-zone flatness: the hull-based exact method against brute force and closed forms."""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.minimum_zone import minimum_zone
from ThreePlanesWorkbench.engine.measure.planes import fit_plane


def brute_force_width(xyz):
    """Exact minimum width by exhaustion: every plane through 3 points (3-1 contacts)
    and every direction perpendicular to two point-pair directions (2-2 contacts);
    the width along a direction is the range of the points along it. O(n^5)."""
    xyz = np.asarray(xyz, float)
    idx = range(len(xyz))
    dirs = [np.cross(xyz[b] - xyz[a], xyz[c] - xyz[a]) for a, b, c in itertools.combinations(idx, 3)]
    pairs = [xyz[b] - xyz[a] for a, b in itertools.combinations(idx, 2)]
    dirs += [np.cross(p, q) for p, q in itertools.combinations(pairs, 2)]
    dirs = np.array(dirs)
    norms = np.linalg.norm(dirs, axis=1)
    dirs = dirs[norms > 1e-12 * norms.max()] / norms[norms > 1e-12 * norms.max(), None]
    return np.ptp(xyz @ dirs.T, axis=0).min()


def test_regular_tetrahedron_width_is_between_opposite_edges():
    # Width of a regular tetrahedron of edge a: a / sqrt(2) (two opposite edges,
    # a 2-2 contact), less than its height a sqrt(2/3) (facet-vertex).
    a = 10.0
    tet = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) * a / (2 * np.sqrt(2))
    width, normal = minimum_zone(tet)
    assert width == pytest.approx(a / np.sqrt(2), rel=1e-13)
    # Perpendicular to a pair of opposite edges: one of the coordinate axes here.
    assert np.abs(normal).max() == pytest.approx(1.0, abs=1e-12)


def test_square_with_raised_centre_closed_form():
    # Four corners at z = 0 and the centre at z = w: the thinnest slab is z = 0 .. w.
    w = 0.004
    pts = np.array([[0, 0, 0], [20, 0, 0], [20, 20, 0], [0, 20, 0], [10, 10, w]])
    assert minimum_zone(pts)[0] == pytest.approx(w, rel=1e-12)


def test_minimum_zone_is_below_least_squares_flatness_when_the_ls_plane_is_not_chebyshev():
    # A twisted square: corners +-e alternately plus a centre point at +e. The LS
    # plane is tilted by the centre and wider; the minimum zone is 2e.
    e = 0.01
    pts = np.array([[0, 0, e], [10, 0, -e], [10, 10, e], [0, 10, -e], [5, 5, e]])
    fit = fit_plane(pts)
    assert fit.minimum_zone_flatness == pytest.approx(brute_force_width(pts), rel=1e-12)
    assert fit.minimum_zone_flatness <= fit.flatness


@pytest.mark.parametrize("seed", range(6))
def test_matches_brute_force_on_random_solid_sets(seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, (8, 3)) * [3, 2, 1]
    assert minimum_zone(pts)[0] == pytest.approx(brute_force_width(pts), rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_matches_brute_force_on_noisy_planes(seed):
    rng = np.random.default_rng(100 + seed)
    n = 6 + seed
    pts = np.column_stack([rng.uniform(-20, 20, (n, 2)), rng.normal(0, 0.002, n)])
    pts = pts @ Rotation.random(random_state=seed).as_matrix().T + rng.uniform(-100, 100, 3)
    width, normal = minimum_zone(pts)
    assert width == pytest.approx(brute_force_width(pts), rel=1e-9)
    # The reported normal gives that width.
    assert np.ptp(pts @ normal) == pytest.approx(width, rel=1e-9)


def test_many_points_never_exceed_a_direct_search():
    # 400 points: brute force is out of reach; the exact width must be no more
    # than the best width any direction near the LS normal gives.
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.uniform(-30, 30, (400, 2)),
                           0.003 * np.sin(rng.uniform(0, 6, 400)) + rng.normal(0, 5e-4, 400)])
    width, normal = minimum_zone(pts)
    tilts = rng.normal(0, 2e-4, (20000, 2))
    dirs = np.column_stack([tilts, np.ones(len(tilts))])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    assert width <= np.ptp(pts @ dirs.T, axis=0).min() + 1e-15
    assert np.ptp(pts @ normal) == pytest.approx(width, rel=1e-12)


def test_exactly_coplanar_points_have_zero_zone():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.5, 0.2, 0]])
    assert minimum_zone(pts)[0] < 1e-15


coordinates = st.floats(-50, 50, allow_nan=False, width=64)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(coordinates, coordinates, st.floats(-1, 1)), min_size=4,
                max_size=7, unique=True),
       st.sampled_from([1e-3, 0.05, 50.0]), st.integers(0, 2 ** 31))
def test_property_exact_against_brute_force_and_rigid_invariant(points, thickness, seed):
    pts = np.array(points) * [1, 1, thickness]      # flat CMM-like sets and solid ones
    spread = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
    gaps = np.linalg.norm(pts[:, None] - pts[None], axis=-1)[np.triu_indices(len(pts), 1)]
    if spread[1] < 1e-3 or spread[2] < 1e-6 or gaps.min() < 1e-6:
        return                                     # collinear, flat to round-off, repeated
    width = minimum_zone(pts)[0]
    assert width == pytest.approx(brute_force_width(pts), rel=1e-9, abs=1e-12)
    R = Rotation.random(random_state=seed).as_matrix()
    moved = pts @ R.T + [10.0, -20.0, 30.0]
    assert minimum_zone(moved)[0] == pytest.approx(width, rel=1e-9, abs=1e-12)
    assert width <= fit_plane(pts).flatness + 1e-12
