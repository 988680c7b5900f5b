"""Plane fitting: closed forms, input errors, sign rules, compensation, batch = single."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.planes import PlaneFit, fit_plane, fit_planes
from ThreePlanesWorkbench.core.errors import InputError


def plane_points(normal, point, n, rng, noise=0.0, size=40.0):
    """n points on the plane (point, normal), spread over a size x size patch, noise along normal."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    helper = np.eye(3)[np.argmin(np.abs(normal))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    ab = rng.uniform(-size / 2, size / 2, (n, 2))
    pts = np.asarray(point, float) + ab[:, :1] * u + ab[:, 1:] * v
    return pts + rng.normal(0, noise, (n, 1)) * normal if noise else pts


def test_three_points_are_fitted_exactly():
    pts = np.array([[0.0, 0, 5], [10, 0, 5 + 1], [0, 10, 5 + 2]])   # z = 5 + x/10 + y/5
    fit = fit_plane(pts, ijk=[[0, 0, 1]] * 3)
    expected = np.array([-0.1, -0.2, 1.0]) / np.linalg.norm([-0.1, -0.2, 1.0])
    np.testing.assert_allclose(fit.normal, expected, atol=1e-15)
    np.testing.assert_allclose(fit.residuals, 0, atol=1e-14)
    assert fit.flatness < 1e-14 and fit.rms < 1e-14
    np.testing.assert_allclose(fit.point, pts.mean(axis=0), atol=1e-14)
    assert np.isnan(fit.sigma)                     # no degrees of freedom left for noise
    assert fit.n_points == 3 and fit.oriented


def test_least_squares_flatness_and_rms_of_a_known_offset_pattern():
    # Four corners of a square, alternately +-e off z = 0: the LS plane is z = 0
    # by symmetry, residuals +-e, LS flatness 2e, rms e.
    e = 0.003
    pts = np.array([[0, 0, e], [10, 0, -e], [10, 10, e], [0, 10, -e]])
    fit = fit_plane(pts, ijk=[[0, 0, 1]] * 4)
    np.testing.assert_allclose(fit.normal, [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(fit.residuals, [e, -e, e, -e], atol=1e-15)
    assert fit.flatness == pytest.approx(2 * e, abs=1e-15)
    assert fit.rms == pytest.approx(e, abs=1e-15)
    assert fit.sigma == pytest.approx(np.sqrt(4 * e * e / 1), rel=1e-12)  # n - 3 = 1 dof


def test_normal_sign_from_probe_vectors_then_inside_points_then_convention():
    rng = np.random.default_rng(3)
    pts = plane_points([1, 2, 2], [1, 1, 1], 6, rng)
    n = np.array([1, 2, 2]) / 3.0
    # Probe vectors give the sign, even when each is only roughly along the normal.
    assert fit_plane(pts, ijk=np.tile(-n + [0.3, 0, 0], (6, 1))).normal @ n < -0.999999
    assert fit_plane(pts, ijk=np.tile(n, (6, 1))).normal @ n > 0.999999
    # Material points behind the plane (negative side) give the outward side.
    assert fit_plane(pts, inside=[[1, 1, 1] - 5 * n]).normal @ n > 0.999999
    assert fit_plane(pts, inside=[[1, 1, 1] + 5 * n]).normal @ n < -0.999999
    fallback = fit_plane(pts)
    assert not fallback.oriented
    assert fallback.normal[np.argmax(np.abs(fallback.normal))] > 0


def test_probe_radius_compensation_moves_the_plane_inward():
    rng = np.random.default_rng(4)
    n = np.array([0.0, -0.6, 0.8])
    surface = plane_points(n, [3, 4, 5], 8, rng)
    centres = surface + 2.5 * n                       # ball centres, outward of the surface
    fit = fit_plane(centres, ijk=np.tile(n, (8, 1)), probe_radius=2.5, compensated=False)
    assert fit.normal @ n > 1 - 1e-14
    assert abs(n @ (fit.point - [3, 4, 5])) < 1e-12   # on the surface plane
    # Uncompensated points without a way to tell the outside are refused.
    with pytest.raises(InputError, match="side"):
        fit_plane(centres, probe_radius=2.5, compensated=False)


@pytest.mark.parametrize("pts, message", [
    ([[0, 0, 0], [1, 0, 0]], "at least 3 points"),
    ([[0, 0, 0], [1, 0, 0], [np.nan, 0, 1]], "not finite"),
    ([[0, 0, 0], [1, 0, 0], [np.inf, 0, 1]], "not finite"),
    ([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]], "collinear"),
    ([[1, 2, 3]] * 1 + [[1, 2, 3 + 1e-12]] + [[1 + 1e-12, 2, 3]], "repeats|coincide"),
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]], "point 4 repeats point 2"),
])
def test_bad_point_sets_are_refused_clearly(pts, message):
    with pytest.raises(InputError, match=message):
        fit_plane(np.array(pts, dtype=float))


def test_coincident_points_are_named_as_such():
    pts = np.array([[1, 2, 3], [1, 2, 3 + 1e-8], [1 + 1e-8, 2, 3]])
    with pytest.raises(InputError, match="coincide"):
        fit_plane(pts)


def test_repeated_point_in_a_large_set_is_found():
    rng = np.random.default_rng(5)
    pts = plane_points([0, 0, 1], [0, 0, 0], 100, rng, noise=0.001)
    pts[70] = pts[12]
    with pytest.raises(InputError, match="point 71 repeats point 13"):
        fit_plane(pts)


def test_batch_fit_equals_single_fits_and_names_the_bad_plane():
    rng = np.random.default_rng(6)
    normals = rng.normal(size=(5, 3))
    stack = np.stack([plane_points(nv, rng.uniform(-50, 50, 3), 7, rng, noise=0.002)
                      for nv in normals])
    ijk = np.repeat(normals[:, None, :], 7, axis=1)
    batch = fit_planes(stack, ijk)
    for k in range(5):
        one = fit_plane(stack[k], ijk[k])
        np.testing.assert_allclose(batch.normal[k], one.normal, atol=1e-15)
        np.testing.assert_allclose(batch.point[k], one.point, atol=1e-12)
        np.testing.assert_allclose(batch.normal_cov[k], one.normal_cov, rtol=1e-9)
        assert batch.flatness[k] == pytest.approx(one.flatness, abs=1e-15)
        assert batch.minimum_zone_flatness[k] == pytest.approx(one.minimum_zone_flatness,
                                                               abs=1e-15)
    stack[3, 2] = stack[3, 1]
    with pytest.raises(InputError) as info:
        fit_planes(stack)
    assert info.value.index == 3 and info.value.point == 2


def test_plane_given_as_a_fitted_feature():
    fit = PlaneFit.from_feature([1, 2, 3], [0, 0, 2])
    np.testing.assert_allclose(fit.normal, [0, 0, 1])
    assert fit.n_points == 0 and np.isnan(fit.flatness) and np.isnan(fit.minimum_zone_flatness)
    with pytest.raises(InputError, match="zero vector"):
        PlaneFit.from_feature([1, 2, 3], [0, 0, 0])


@pytest.mark.slow
def test_propagated_plane_uncertainty_matches_monte_carlo():
    # 2000 noisy repetitions of 9 points on a 30 mm square, sigma 2 um along the
    # normal. With 2000 samples a standard deviation is known to about
    # 1/sqrt(2 * 2000) = 1.6 %; 6 % is about 4 of those.
    rng = np.random.default_rng(7)
    grid = np.stack(np.meshgrid([-15, 0, 15], [-15, 0, 15]), -1).reshape(-1, 2)
    base = np.column_stack([grid * [1.0, 0.5], np.zeros(9)]) + [5, 5, 5]   # 30 x 15 mm
    sigma = 0.002
    noisy = base + np.column_stack([np.zeros((2000, 9, 2)).reshape(-1, 2),
                                    rng.normal(0, sigma, 2000 * 9)]).reshape(2000, 9, 3)
    fits = fit_planes(noisy, np.tile([0.0, 0, 1], (2000, 9, 1)))
    predicted = fit_planes(base[None], np.tile([0.0, 0, 1], (1, 9, 1)), sigma=sigma)
    tilt = fits.normal[:, :2]                       # small tilts about y and x
    np.testing.assert_allclose(np.sqrt(np.diag(np.cov(tilt.T))),
                               np.sqrt(np.diag(predicted.normal_cov[0])[:2]), rtol=0.06)
    np.testing.assert_allclose(np.std(fits.point[:, 2]), predicted.offset_std[0], rtol=0.06)
    # The residual-based sigma estimate is unbiased in variance.
    assert np.mean(fits.sigma ** 2) == pytest.approx(sigma ** 2, rel=0.06)
