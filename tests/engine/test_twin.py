"""The digital twin: a truth that closes at home, SPEC-conform planes, its probe layouts."""

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.simulate.plane_corner import (PATCH_RANGE_MM, PATTERN_JITTER,
                                                               probe_pattern)
from ThreePlanesWorkbench.engine.simulate.twin import make_twin


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=7)


def test_truth_differs_by_the_papers_magnitudes_and_closes_at_home(twin):
    d = twin.truth.to_vector().reshape(6, 10) - twin.nominal.to_vector().reshape(6, 10)
    joint = np.linalg.norm(d[:, 0:6].reshape(12, 3), axis=1)
    assert 0.3 < np.median(joint) < 4.0            # mm: ~1 mm sigma per coordinate
    tilt = np.linalg.norm(d[:, 6:9], axis=1)
    assert 5e-4 < np.median(tilt) < 2e-2           # rad: a few mrad
    assert np.all(np.abs(d[:, 9]) < 3.0) and np.any(np.abs(d[:, 9]) > 0.05)
    np.testing.assert_allclose(np.linalg.norm(twin.truth.u, axis=1), 1.0, atol=1e-12)
    # SPEC: base frame = platform frame at home, so the truth closes with bTp = I.
    np.testing.assert_allclose(twin.truth.home_closure(), 0.0, atol=1e-12)
    np.testing.assert_allclose(twin.true_pose(np.zeros(6)), np.eye(4), atol=1e-12)


def test_noise_free_points_lie_on_the_true_planes_and_define_the_spec_frame():
    twin = make_twin(seed=3, noise_um=0.0, points_per_plane=5)
    h = twin.calibration_motors(3)
    m = twin.measure(h)
    assert sorted(m.by_pose()) == [0, 1, 2, 3]
    poses = twin.true_pose(h)
    n = twin.plane_normals
    for plane in m.planes:
        mTp = twin.mTb @ poses[plane.pose]
        local = (plane.xyz - mTp[:3, 3]) @ mTp[:3, :3]         # {p}
        k = ("alpha", "beta", "gamma").index(plane.label)
        np.testing.assert_allclose(local @ n[k], 0.0, atol=1e-9)
        # Convex corner: the touched face is on the material side of the other two.
        others = [j for j in range(3) if j != k]
        assert np.all(local @ n[others].T < -1.0)
        np.testing.assert_allclose(plane.ijk, np.tile(mTp[:3, :3] @ n[k], (5, 1)), atol=1e-12)
    # The frame of SPEC section 1 built from the planes' normals is {p} itself:
    # X = n_beta x n_alpha along +x, alpha is z = 0, all three through the origin.
    x = np.cross(n[1], n[0])
    np.testing.assert_allclose(x / np.linalg.norm(x), [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(n[0], [0.0, 0.0, 1.0])
    assert abs(n[0] @ n[1]) > 0.1 and abs(n[0] @ n[2]) > 0.1   # not perpendicular


def test_noise_has_the_requested_size_and_outliers_are_mis_touches():
    twin = make_twin(seed=4, noise_um=2.0, points_per_plane=6)
    h = np.zeros((20, 6))
    clean = make_twin(seed=4, noise_um=0.0, points_per_plane=6)
    a = twin.measure(h, rng=np.random.default_rng(9))
    b = clean.measure(h, rng=np.random.default_rng(9))
    noise = np.concatenate([p.xyz - q.xyz for p, q in zip(a.planes, b.planes)])
    # 360 points x 3 coordinates: the sample std is within ~5% of 2 um.
    assert abs(noise.std() * 1000 - 2.0) < 0.2
    c = clean.measure(h, outliers=3, outlier_um=30.0, rng=np.random.default_rng(9))
    assert len(clean.injected_outliers) == 3
    for plane, other in zip(c.planes, b.planes):
        moved = np.linalg.norm(plane.xyz - other.xyz, axis=1)
        expected = [i for (pose, label, i) in clean.injected_outliers
                    if pose == plane.pose and label == plane.label]
        np.testing.assert_allclose(moved[expected], 0.030, atol=1e-12)
        assert np.all(np.delete(moved, expected) == 0.0)


def _patch_coordinates(twin, measurements, poses):
    """Each plane's points as (s0, s1) along its two corner edges, mm ({p}, noise-free twin)."""
    out = {}
    for plane in measurements.planes:
        mTp = twin.mTb @ poses[plane.pose]
        local = (plane.xyz - mTp[:3, 3]) @ mTp[:3, :3]
        k = ("alpha", "beta", "gamma").index(plane.label)
        E = twin.edges[k].T                                     # (3, 2), not orthogonal
        s, *_ = np.linalg.lstsq(E, local.T, rcond=None)
        np.testing.assert_allclose(E @ s, local.T, atol=1e-9)   # on the face
        out[(plane.pose, plane.label)] = s.T
    return out


def test_spread_layout_is_the_jittered_pattern_and_well_conditioned():
    lo, hi = PATCH_RANGE_MM
    size = hi - lo
    # Worst case of the 4-point pattern: corners at 0.15 / 0.85 of the patch, each
    # moved by up to 0.1 per coordinate. Without jitter the centred square of side
    # 0.7 has singular values 0.7; the smallest over the whole jitter box is 0.467
    # patch (at the box's corners; found by minimising over the 8 jitters from 300
    # starts). Ask for 0.4 patch (8.4 mm).
    bound = 0.4 * size
    twin = make_twin(seed=11, noise_um=0.0)
    assert twin.layout == "spread"
    h = np.zeros((30, 6))
    m = twin.measure(h)
    coords = _patch_coordinates(twin, m, twin.true_pose(h))
    pattern = lo + probe_pattern(4) * size
    smallest = []
    for (pose, label), s in coords.items():
        assert np.all((s >= lo) & (s <= hi))                  # inside the patch
        # The pattern's point j, moved by at most the jitter.
        assert np.all(np.abs(s - pattern) <= PATTERN_JITTER * size + 1e-9)
        smallest.append(np.linalg.svd(s - s.mean(axis=0), compute_uv=False)[-1])
    assert min(smallest) > bound, min(smallest)
    # In {p} the face's edges are not orthogonal: the bound shrinks by their
    # smallest singular value; the 3-D centred points' second singular value obeys it.
    for plane in m.planes:
        k = ("alpha", "beta", "gamma").index(plane.label)
        floor = bound * np.linalg.svd(twin.edges[k].T, compute_uv=False)[-1]
        sv = np.linalg.svd(plane.xyz - plane.xyz.mean(axis=0), compute_uv=False)
        assert sv[1] > floor and sv[2] < 1e-9
    # Jitter: the same plane is touched at different places at every pose.
    alpha = np.array([coords[(p, "alpha")] for p in range(30)])
    assert np.min(np.abs(alpha[1:] - alpha[:-1])) > 0.0
    assert np.all(np.std(alpha, axis=0) > 0.05 * PATTERN_JITTER * size)
    # The random layout draws anywhere on the patch, and sometimes nearly collinear
    # points: over the same 90 planes some fall below the spread layout's bound.
    loose = make_twin(seed=11, noise_um=0.0, layout="random")
    coords = _patch_coordinates(loose, loose.measure(h), loose.true_pose(h))
    smallest = [np.linalg.svd(s - s.mean(axis=0), compute_uv=False)[-1] for s in coords.values()]
    assert min(smallest) < bound


def test_both_layouts_share_the_noise_and_the_truth():
    # The layouts differ only in where the points are: the truth and the noise
    # draws (same generator, same sequence of draws) are the same.
    def noise(layout):
        noisy = make_twin(seed=6, noise_um=1.0, points_per_plane=5, layout=layout)
        clean = make_twin(seed=6, noise_um=0.0, points_per_plane=5, layout=layout)
        a = noisy.measure(h, rng=np.random.default_rng(3))
        b = clean.measure(h, rng=np.random.default_rng(3))
        return np.concatenate([p.xyz - q.xyz for p, q in zip(a.planes, b.planes)]), a

    spread = make_twin(seed=6, points_per_plane=5)
    loose = make_twin(seed=6, points_per_plane=5, layout="random")
    np.testing.assert_array_equal(spread.truth.to_vector(), loose.truth.to_vector())
    h = spread.calibration_motors(2)
    noise_spread, a = noise("spread")
    noise_random, b = noise("random")
    np.testing.assert_allclose(noise_spread, noise_random, atol=1e-12)
    assert np.std(noise_spread) > 5e-4                        # 1 um noise really there
    assert not np.allclose(a.planes[0].xyz, b.planes[0].xyz, atol=1e-3)
