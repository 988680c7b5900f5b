"""The batched plane fit's fast path (closed-form scatter eigenvector, polished on the
points) against an SVD of the centred points and a 50-digit reference, on hard cases:
long thin patches, points 1000 mm from the origin with um noise, nearly collinear points."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure import planes
from ThreePlanesWorkbench.engine.measure.planes import fit_planes

EPS = np.finfo(float).eps


def random_rotations(rng, count):
    q = rng.normal(size=(count, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)],
                    -2)


def patches(rng, count, n, length, width, noise, distance, off_line=None):
    """``count`` random planes of ``n`` points on a length x width patch (mm), noise along
    the normal, centred ``distance`` mm from the origin; with ``off_line``, n - 1 points
    on a line and the last one ``off_line`` mm from it."""
    uv = rng.uniform(-0.5, 0.5, (count, n, 2)) * [length, width]
    if off_line is not None:
        uv[:, :, 1] = 0.0
        uv[:, -1, 1] = off_line
    local = np.concatenate([uv, rng.normal(0, noise, (count, n, 1))], axis=2)
    centre = rng.normal(size=(count, 3))
    centre *= distance / np.linalg.norm(centre, axis=1, keepdims=True)
    return np.einsum("kij,knj->kni", random_rotations(rng, count), local) + centre[:, None]


def angle(u, v):
    return np.linalg.norm(np.cross(u, v), axis=-1)


def fast_mask(xyz):
    soa = np.ascontiguousarray(xyz.transpose(2, 1, 0))
    return planes._scatter_eigen(soa - soa.mean(axis=1)[:, None, :])[3]


CASES = {   # name: (patches arguments, expected share of planes on the fast path)
    "square 30 mm, 1 um noise, at the origin": ((4, 30, 30, 1e-3, 0), 0.99),
    "square 30 mm, 1 um noise, 1000 mm away": ((4, 30, 30, 1e-3, 1000), 0.99),
    "square 30 mm, noise-free, 1000 mm away": ((4, 30, 30, 0.0, 1000), 0.99),
    "3 points, 1000 mm away": ((3, 30, 30, 1e-3, 1000), 0.95),
    "long thin 100 x 3 mm, 1000 mm away": ((4, 100, 3, 1e-3, 1000), 0.8),
    "long thin 100 x 1 mm, 1000 mm away": ((4, 100, 1, 1e-3, 1000), 0.2),
    "long thin 100 x 0.01 mm (SVD)": ((4, 100, 0.01, 1e-3, 1000), 0.0),
    "3 collinear + 1 point 1 mm off": ((4, 50, 0, 0.0, 1000, 1.0), 0.9),
    "3 collinear + 1 point 1 um off (SVD)": ((4, 50, 0, 0.0, 1000, 1e-3), 0.0),
}


@pytest.mark.parametrize("name", CASES)
def test_fast_path_normal_agrees_with_the_svd_to_its_round_off(name):
    args, share = CASES[name]
    xyz = patches(np.random.default_rng(list(CASES).index(name)), 3000, *args)
    fast = fast_mask(xyz)
    assert fast.mean() >= share
    if share == 0.0:
        assert fast.mean() < 0.01          # these go to the SVD
    centroid = xyz.mean(axis=1)
    _, s, vt = np.linalg.svd(xyz - centroid[:, None], full_matrices=False)
    # Both normals carry round-off of order eps * s1 / (s2 - s3) (the SVD's
    # perturbation bound; the fast path's polish step is computed on the points
    # too), plus the centroid's rounding, eps |centroid| per point, tilting the
    # normal by ~eps |centroid| sqrt(n) / (s2 - s3). Measured maximum of the
    # ratio over 20000-plane samples of these cases: 43; 100 leaves a margin
    # and is still ~1e-13 rad or less here, 1e8 times below 1 um of probe noise.
    n = xyz.shape[1]
    bound = EPS * (s[:, 0] + np.sqrt(n) * np.linalg.norm(centroid, axis=1)) / (s[:, 1] - s[:, 2])
    error = angle(fit_planes(xyz).normal, vt[:, 2])
    assert np.all(error <= 100 * bound), float(np.max(error / bound))


def test_fast_path_is_at_least_as_accurate_as_the_svd_against_50_digits():
    import mpmath  # python3-mpmath, installed by scripts/ensure-debian-packages.sh
    mpmath.mp.dps = 50

    def reference(pts):
        m = mpmath.matrix(pts.tolist())
        centre = [mpmath.fsum(m[k, j] for k in range(len(pts))) / len(pts) for j in range(3)]
        S = mpmath.matrix(3, 3)
        for i in range(3):
            for j in range(3):
                S[i, j] = mpmath.fsum((m[k, i] - centre[i]) * (m[k, j] - centre[j])
                                      for k in range(len(pts)))
        values, vectors = mpmath.eigsy(S)
        k = min(range(3), key=lambda i: values[i])
        return np.array([float(vectors[i, k]) for i in range(3)])

    rng = np.random.default_rng(11)
    for args in ((4, 30, 30, 1e-3, 1000), (4, 100, 3, 1e-3, 1000), (4, 50, 0, 0.0, 1000, 1.0)):
        xyz = patches(rng, 2 * planes.SMALL_STACK, *args)
        xyz = xyz[fast_mask(xyz)]
        assert len(xyz) >= planes.SMALL_STACK      # a stack the fast path is used for
        fast_normal = fit_planes(xyz).normal[:15]
        xyz = xyz[:15]
        truth = np.array([reference(p) for p in xyz])
        fast_error = angle(fast_normal, truth)
        _, _, vt = np.linalg.svd(xyz - xyz.mean(axis=1, keepdims=True), full_matrices=False)
        svd_error = angle(vt[:, 2], truth)
        # Measured: fast path <= 1e-14 rad, SVD up to ~1e-14 rad; a few eps of slack
        # for planes where both are at the rounding of the unit vector itself.
        assert fast_error.max() <= svd_error.max() + 4 * EPS, (fast_error.max(), svd_error.max())


@pytest.mark.parametrize("args", [(4, 30, 30, 1e-3, 1000), (9, 30, 30, 1e-3, 0),
                                  (4, 100, 2, 1e-3, 1000), (3, 30, 30, 0.0, 500)])
def test_fast_path_normal_covariance_equals_the_svd_formula(args):
    xyz = patches(np.random.default_rng(5), 2000, *args)
    fast = fast_mask(xyz)
    fit = fit_planes(xyz[fast])
    _, s, vt = np.linalg.svd(xyz[fast] - xyz[fast].mean(axis=1, keepdims=True),
                             full_matrices=False)
    expected = planes._unit_normal_covariance_svd(s, vt)
    # The same first-order formula, sum_k lambda_k / (lambda_k - lambda_1)^2 e_k e_k^T,
    # evaluated through a 2x2 in-plane matrix instead of the in-plane eigenvectors:
    # round-off relative to its largest entry of ~eps * lambda_max / (lambda_2 - lambda_1)
    # <= 1e4 eps on the fast path.
    scale = np.abs(expected).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(fit.unit_normal_cov - expected) <= 1e-11 * scale)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", fit.unit_normal_cov, fit.normal), 0,
                               atol=1e-11 * scale.max())


def test_mixed_stack_takes_both_paths_and_keeps_plane_order():
    rng = np.random.default_rng(9)
    count = planes.SMALL_STACK
    easy = patches(rng, count, 4, 30, 30, 1e-3, 1000)
    hard = patches(rng, count, 4, 100, 0.01, 1e-3, 1000)
    xyz = np.concatenate([easy, hard])[rng.permutation(2 * count)]
    fast = fast_mask(xyz)
    assert 0 < fast.sum() < 2 * count
    batch = fit_planes(xyz)
    for k in (int(np.argmax(fast)), int(np.argmin(fast))):
        one = fit_planes(xyz[k:k + 1])           # a single plane: always the SVD
        # The SVD's round-off, ~1e-14 rad for the easy plane, ~1e-12 for the 0.01 mm strip.
        np.testing.assert_allclose(batch.normal[k], one.normal[0], rtol=0, atol=1e-11)
        np.testing.assert_allclose(batch.residuals[k], one.residuals[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.point[k], one.point[0], rtol=0, atol=1e-12)
