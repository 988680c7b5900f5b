"""The platform frame of three planes (eqn 5) against closed forms and known motions."""
import warnings

import numpy as np
import pytest

from three_plane_corner import N_ALPHA, N_BETA, N_GAMMA
from ThreePlanesWorkbench.engine.measure import frames
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError


def test_platform_frame_recovers_a_known_transform_for_non_orthogonal_planes():
    T = pose_to_matrix([10, -20, 30, 10, -20, 35])
    R, o = T[:3, :3], T[:3, 3]
    # Points on each plane far from the origin: the planes are not probed where they meet.
    F = frames.platform_frame(o + R @ [25, 30, 0], R @ N_ALPHA,
                              o + R @ ([40, 0, 0] + 9 * np.cross(N_BETA, [1, 0, 0])), R @ N_BETA,
                              o + R @ (12 * np.cross(N_GAMMA, [0, 0, 1])), R @ N_GAMMA)
    np.testing.assert_allclose(F, T, atol=1e-13)


def test_platform_frame_closed_form_eqn5():
    # Paper eqn 5 written out: origin = R^-1 [n . p], X ~ n_b x n_a, Z = n_a, Y = Z x X.
    rng = np.random.default_rng(11)
    n = rng.normal(size=(3, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = rng.uniform(-100, 100, (3, 3))
    F = frames.platform_frame(p[0], n[0], p[1], n[1], p[2], n[2], check=False)
    origin = np.linalg.inv(n) @ np.einsum("ij,ij->i", n, p)
    x = np.cross(n[1], n[0])
    x /= np.linalg.norm(x)
    np.testing.assert_allclose(F[:3, 3], origin, atol=1e-11)
    np.testing.assert_allclose(F[:3, 0], x, atol=1e-14)
    np.testing.assert_allclose(F[:3, 2], n[0], atol=1e-15)
    np.testing.assert_allclose(F[:3, 1], np.cross(n[0], x), atol=1e-14)


def test_platform_frame_is_vectorised_over_poses():
    T = pose_to_matrix(np.array([[1, 2, 3, 4, 5, 6], [-5, 0, 2, 90, 45, -30.0]]))
    R, o = T[:, :3, :3], T[:, :3, 3]
    F = frames.platform_frame(o, R @ N_ALPHA, o, R @ N_BETA, o, R @ N_GAMMA)
    np.testing.assert_allclose(F, T, atol=1e-14)


def test_nearly_parallel_planes_are_refused_with_their_angles():
    tilt = np.radians(0.5)
    nb = np.array([0, np.sin(tilt), np.cos(tilt)])           # 0.5 deg from alpha
    with pytest.raises(InputError, match=r"alpha and beta are nearly parallel.*alpha-beta "
                                         r"0\.500 deg"):
        frames.platform_frame([0, 0, 0], N_ALPHA, [0, 0, 0], nb, [0, 0, 0], N_GAMMA)


def test_coplanar_normals_are_refused_with_their_angles():
    # gamma's normal 0.2 deg out of the plane of n_alpha and n_beta (the y-z plane).
    e = np.radians(0.2)
    ng = np.array([np.sin(e), np.cos(e) * np.cos(0.9), np.cos(e) * np.sin(0.9)])
    with pytest.raises(InputError, match=r"nearly coplanar.*out of the alpha-beta normal "
                                         r"plane 0\.200 deg"):
        frames.platform_frame([0, 0, 0], N_ALPHA, [0, 0, 0], N_BETA, [0, 0, 0], ng)


def test_ill_conditioned_geometry_warns_with_the_condition_number():
    e = np.radians(4.0)
    ng = np.array([np.sin(e), np.cos(e) * np.cos(0.9), np.cos(e) * np.sin(0.9)])
    with pytest.warns(ThreePlanesWarning, match=r"amplifies probe noise \(condition number"):
        frames.platform_frame([0, 0, 0], N_ALPHA, [0, 0, 0], N_BETA, [0, 0, 0], ng)
    with warnings.catch_warnings():
        warnings.simplefilter("error")               # the well-shaped corner is quiet
        frames.platform_frame([0, 0, 0], N_ALPHA, [0, 0, 0], N_BETA, [0, 0, 0], N_GAMMA)


def test_condition_number_closed_form_matches_numpy():
    rng = np.random.default_rng(18)
    n = rng.normal(size=(2000, 3, 3))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    geo = frames.frame_geometry(n[:, 0], n[:, 1], n[:, 2])
    # Closed form vs LAPACK's SVD: agree to ~1e-12 relative for the conditions of
    # random triples (up to ~1e4 here).
    np.testing.assert_allclose(geo["condition"], np.linalg.cond(n), rtol=1e-9)
    assert frames.frame_geometry(*np.eye(3))["condition"] == pytest.approx(1.0, abs=1e-15)
