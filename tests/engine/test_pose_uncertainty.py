"""The propagated 6x6 pose covariance against Monte-Carlo over simulated probe noise."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure import frames, pose_uncertainty
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.poses import mean_transform
from ThreePlanesWorkbench.engine.measure.planes import fit_planes
from ThreePlanesWorkbench.engine.measure.rotations import (invert_transform, matrix_to_pose,
                                                           pose_to_matrix)
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from three_plane_corner import NORMALS, face_edges

pytestmark = pytest.mark.slow  # Monte-Carlo against the propagated covariances

SIGMA = 0.002   # mm, probe noise along the surface normal


def face_points(rng, n=5):
    """Fixed probe locations on each face of the corner, {p} coordinates."""
    out = {}
    for name in NORMALS:
        edges = face_edges(name)
        st = rng.uniform(5, 35, (n, 2))
        out[name] = st[:, :1] * edges[0] + st[:, 1:] * edges[1]
    return out


def trials(locations, mTp, rng, count):
    """Noisy measurements of one pose, count times: {plane: (count, n, 3)} in {m}."""
    out = {}
    for name, pts in locations.items():
        noise = rng.normal(0, SIGMA, (count, len(pts), 1)) * NORMALS[name]
        out[name] = (pts + noise) @ mTp[:3, :3].T + mTp[:3, 3]
    return out


def frames_of(noisy, mTp):
    fits = {name: fit_planes(xyz, np.broadcast_to(mTp[:3, :3] @ NORMALS[name], xyz.shape))
            for name, xyz in noisy.items()}
    return frames.platform_frame(*[v for name in ("alpha", "beta", "gamma")
                                   for v in (fits[name].point, fits[name].normal)])


def predicted(locations, truths, home_flags):
    """Propagated covariances from the noise-free points, with the known sigma."""
    m = Measurements()
    for pose, T in truths.items():
        for name, pts in locations.items():
            xyz = pts @ T[:3, :3].T + T[:3, 3]
            m.add(PlanePoints(pose, name, xyz, np.tile(T[:3, :3] @ NORMALS[name], (len(xyz), 1))))
    fits = measured_planes(m)
    mTp = frames_from_fits(fits)
    return pose_uncertainty.pose_covariances(fits, mTp, home_flags, sigma=SIGMA)


def assert_covariance_close(mc, prop, tolerance):
    """Whitened comparison: prop^-1/2 mc prop^-1/2 = I when the two agree.

    For S samples each element of the whitened sample covariance has a
    standard error of about sqrt(2/S) on the diagonal and sqrt(1/S) off it.
    """
    w, V = np.linalg.eigh(prop)
    inv_sqrt = V @ np.diag(w ** -0.5) @ V.T
    white = inv_sqrt @ mc @ inv_sqrt
    np.testing.assert_allclose(white, np.eye(6), atol=tolerance)


def test_single_home_covariance_matches_monte_carlo():
    rng = np.random.default_rng(21)
    locations = face_points(rng)
    mTb = pose_to_matrix([400, 300, 150, 20, -10, 75])
    truths = {0: mTb, 1: mTb @ pose_to_matrix([3, -4, 5, 6, -7, 8])}
    count = 4000
    F0 = frames_of(trials(locations, truths[0], rng, count), truths[0])
    F1 = frames_of(trials(locations, truths[1], rng, count), truths[1])
    poses = matrix_to_pose(invert_transform(F0) @ F1)
    mc = np.cov(poses.T)
    prop = predicted(locations, truths, [True, False])[1]
    # 4000 samples: standard errors 0.022 (diagonal), 0.016 (off); 0.09 is ~4-5 of them.
    assert_covariance_close(mc, prop, 0.09)
    # And plainly: standard uncertainties agree within 5 %.
    np.testing.assert_allclose(np.sqrt(np.diag(mc)), np.sqrt(np.diag(prop)), rtol=0.05)


def test_several_homes_and_a_home_pose_itself_match_monte_carlo():
    rng = np.random.default_rng(22)
    locations = face_points(rng, n=4)
    mTb = pose_to_matrix([100, -50, 80, -30, 5, 10])
    truths = {0: mTb, 1: mTb @ pose_to_matrix([-6, 2, 3, -5, 4, 9]), 2: mTb}
    count = 1500
    F = [frames_of(trials(locations, truths[p], rng, count), truths[p]) for p in truths]
    home = np.empty((count, 4, 4))
    for t in range(count):
        home[t] = mean_transform(np.stack([F[0][t], F[2][t]]))
    prop = predicted(locations, truths, [True, False, True])
    for k in (1, 2):
        poses = matrix_to_pose(invert_transform(home) @ F[k])
        # 1500 samples: standard errors 0.037 / 0.026; 0.15 is ~4-5 of them.
        assert_covariance_close(np.cov(poses.T), prop[k], 0.15)


def test_pooled_sigma_is_the_residual_estimate():
    rng = np.random.default_rng(23)
    locations = face_points(rng, n=6)
    T = pose_to_matrix([1, 2, 3, 4, 5, 6])
    noisy = trials(locations, T, rng, 1)
    m = Measurements()
    for name, xyz in noisy.items():
        m.add(PlanePoints(0, name, xyz[0], np.tile(T[:3, :3] @ NORMALS[name], (6, 1))))
    fits = measured_planes(m)
    ss = sum(float(np.sum(f.residuals ** 2)) for f in fits[0].values())
    assert pose_uncertainty.pooled_sigma(fits) == pytest.approx(np.sqrt(ss / 9), rel=1e-12)
    mTp = frames_from_fits(fits)
    cov = pose_uncertainty.pose_covariances(fits, mTp, [True], absolute=True)
    assert cov.shape == (1, 6, 6) and np.all(np.isfinite(cov))
    # The covariance scales with sigma^2.
    c1 = pose_uncertainty.pose_covariances(fits, mTp, [True], sigma=0.001, absolute=True)
    c2 = pose_uncertainty.pose_covariances(fits, mTp, [True], sigma=0.002, absolute=True)
    np.testing.assert_allclose(c2, 4 * c1, rtol=1e-12)


def test_absolute_frame_covariance_matches_monte_carlo():
    rng = np.random.default_rng(24)
    locations = face_points(rng)
    T = pose_to_matrix([10, 20, 30, 40, -50, 60])
    F = frames_of(trials(locations, T, rng, 3000), T)
    mc = np.cov(matrix_to_pose(F).T)
    prop = predicted(locations, {0: T}, [True])
    m = Measurements()
    for name, pts in locations.items():
        m.add(PlanePoints(0, name, pts @ T[:3, :3].T + T[:3, 3],
                          np.tile(T[:3, :3] @ NORMALS[name], (len(pts), 1))))
    fits = measured_planes(m)
    absolute = pose_uncertainty.pose_covariances(fits, frames_from_fits(fits), [True],
                                                 sigma=SIGMA, absolute=True)[0]
    assert_covariance_close(mc, absolute, 0.1)
    # Relative to itself a single home pose is exactly the identity: zero covariance.
    np.testing.assert_allclose(prop[0], 0, atol=1e-20)
