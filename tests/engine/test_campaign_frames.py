"""The platform frame of every pose of a campaign: from noiseless points, bad and missing
planes named with file and line, one warning for ill-conditioned poses; the vectorised
path (all poses built at once) against pose-by-pose frames, with the first bad pose still
the one reported."""
import warnings

import numpy as np
import pytest

from three_plane_corner import (N_ALPHA, N_BETA, N_GAMMA, POSES, as_measurements, corner_points,
                                vectorised_campaign)
from ThreePlanesWorkbench.engine.measure import campaign_frames, poses
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.planes import PlaneFit, fit_plane
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints


def test_measured_frames_from_noiseless_points_recover_the_poses():
    rng = np.random.default_rng(13)
    mTb = pose_to_matrix([300, 250, 120, 15, -5, 100])
    truth = {0: np.eye(4), 1: pose_to_matrix([2, -3, 4, 3, -2, 5]),
             2: pose_to_matrix([-4, 1, -2, -6, 4, -1])}
    m = as_measurements({k: corner_points(mTb @ T, rng) for k, T in truth.items()})
    mTp = campaign_frames.measured_frames(m)
    assert list(mTp) == [0, 1, 2]
    bTp = poses.relative_poses(np.stack(list(mTp.values())),
                                poses.home_poses(list(mTp)))
    np.testing.assert_allclose(bTp, np.stack(list(truth.values())), atol=1e-11)


def test_bad_points_are_reported_with_file_and_line():
    rng = np.random.default_rng(15)
    pts = {0: corner_points(np.eye(4), rng)}
    xyz, ijk = pts[0]["beta"]
    xyz[2] = xyz[0]
    m = as_measurements(pts, source="run.csv")
    with pytest.raises(InputError) as info:
        campaign_frames.measured_frames(m)
    # alpha takes lines 2-5, beta 6-9: its third point is line 8.
    assert str(info.value).startswith("run.csv:8: pose 0, plane beta: point 3 repeats point 1")


def test_missing_plane_and_degenerate_pose_are_reported():
    rng = np.random.default_rng(16)
    pts = corner_points(np.eye(4), rng)
    m = as_measurements({4: {"alpha": pts["alpha"], "beta": pts["beta"]}}, source="a.csv")
    with pytest.raises(InputError, match="a.csv: pose 4: plane gamma is missing"):
        campaign_frames.measured_frames(m)
    m = as_measurements({4: {"alpha": pts["alpha"], "beta": pts["beta"], "gamma": pts["alpha"]}},
                        source="a.csv")
    with pytest.raises(InputError, match="a.csv: pose 4: planes alpha and gamma are nearly "
                                         "parallel"):
        campaign_frames.measured_frames(m)


def test_fitted_features_without_points_make_a_frame():
    T = pose_to_matrix([1, 2, 3, 4, 5, 6])
    m = Measurements()
    for name, nrm in (("alpha", N_ALPHA), ("beta", N_BETA), ("gamma", N_GAMMA)):
        m.add(PlanePoints(7, name, np.zeros((0, 3)), source="x.dmo",
                          fitted=(T[:3, 3], T[:3, :3] @ nrm)))
    np.testing.assert_allclose(campaign_frames.measured_frames(m)[7], T, atol=1e-14)


def test_ill_conditioned_campaign_warns_once_with_the_worst_pose():
    # gamma only 4 deg out of the alpha-beta normal plane: condition number > 10.
    e = np.radians(4.0)
    ng = np.array([np.sin(e), np.cos(e) * np.cos(0.9), np.cos(e) * np.sin(0.9)])
    rng = np.random.default_rng(19)
    m = Measurements()
    for pose in range(3):
        for name, nrm in (("alpha", N_ALPHA), ("beta", N_BETA), ("gamma", ng)):
            u, v = np.linalg.svd(nrm[None])[2][1:]
            xyz = rng.uniform(-10, 10, (4, 1)) * u + rng.uniform(-10, 10, (4, 1)) * v
            m.add(PlanePoints(pose, name, xyz, np.tile(nrm, (4, 1)), [1, 2, 3, 4], "c.csv"))
    with pytest.warns(ThreePlanesWarning) as record:
        campaign_frames.measured_frames(m)
    assert len(record) == 1
    assert "(and 2 more poses)" in str(record[0].message)
    assert "condition number" in str(record[0].message)


@pytest.mark.parametrize("ijk", [True, False])
def test_batched_fits_and_frames_equal_plane_by_plane(ijk):
    # Two point counts, so two groups per plane name, interleaved over the poses.
    m, _ = vectorised_campaign(np.random.default_rng(1), ijk=ijk, n_points=lambda k: 4 + k % 2)
    fits = measured_planes(m)
    assert list(fits) == list(range(POSES))
    for pose in (0, 1, 77, POSES - 1):
        planes_of_pose = m.by_pose()[pose]
        assert list(fits[pose]) == list(planes_of_pose)          # label order kept
        for label, pp in planes_of_pose.items():
            inside = None if ijk else np.concatenate(
                [q.xyz for name, q in planes_of_pose.items() if name != label])
            one = fit_plane(pp.xyz, pp.ijk, inside=inside)          # the SVD path
            # Round-off of either fit: ~1e-14 rad and ~1e-13 mm for 40 mm patches
            # ~500 mm from the origin.
            np.testing.assert_allclose(fits[pose][label].normal, one.normal, atol=1e-12)
            np.testing.assert_allclose(fits[pose][label].point, one.point, atol=1e-10)
            np.testing.assert_allclose(fits[pose][label].residuals, one.residuals, atol=1e-11)
            np.testing.assert_allclose(fits[pose][label].normal_std, one.normal_std, rtol=1e-9)
    batched = campaign_frames.frames_from_fits(fits, m)
    for pose in (0, 77, POSES - 1):
        # one pose: the pose-by-pose loop
        by_pose = campaign_frames.frames_from_fits({pose: fits[pose]}, m)[pose]
        np.testing.assert_array_equal(batched[pose], by_pose)


def test_first_missing_or_degenerate_pose_is_reported():
    m, _ = vectorised_campaign(np.random.default_rng(3), noise=0.0)
    fits = measured_planes(m)
    fits[150].pop("beta")
    fits[60]["gamma"] = fits[60]["alpha"]                      # parallel to alpha
    with pytest.raises(InputError, match="pose 60: planes alpha and gamma are nearly parallel"):
        campaign_frames.frames_from_fits(fits)
    fits[60] = measured_planes(m)[60]
    with pytest.raises(InputError, match="pose 150: plane beta is missing"):
        campaign_frames.frames_from_fits(fits)


def test_ill_conditioned_poses_give_one_warning_naming_the_worst():
    m, _ = vectorised_campaign(np.random.default_rng(4), noise=0.0)
    fits = measured_planes(m)
    for pose, tilt in ((30, 0.08), (31, 0.04), (32, 0.06)):
        a, b = fits[pose]["alpha"].normal, fits[pose]["beta"].normal
        # gamma's normal close to the plane of n_alpha and n_beta: poor conditioning.
        g = (a + b) / np.linalg.norm(a + b) + tilt * np.cross(a, b) / np.linalg.norm(np.cross(a, b))
        gamma = fits[pose]["gamma"]
        fits[pose] = dict(fits[pose], gamma=PlaneFit.from_feature(gamma.point, g))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        campaign_frames.frames_from_fits(fits)
    messages = [str(w.message) for w in caught if issubclass(w.category, ThreePlanesWarning)]
    assert len(messages) == 1
    assert messages[0].startswith("pose 31 (and 2 more poses): the plane geometry amplifies")
