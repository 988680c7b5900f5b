"""measured_planes / frames_from_fits on campaigns large enough for the vectorised path
(alike planes fitted in one call, all poses built at once), against plane-by-plane fits
and pose-by-pose frames, and with the first bad input still the one reported."""
import importlib.util
import pathlib
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure import frames, planes
from ThreePlanesWorkbench.engine.measure.planes import fit_plane
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints

# The corner geometry and point generator of test_frames.py (file basenames are unique,
# so it is loaded by path rather than imported as a package module).
_spec = importlib.util.spec_from_file_location(
    "frames_test_helpers", pathlib.Path(__file__).with_name("test_frames.py"))
helpers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(helpers)

POSES = 2 * planes.SMALL_STACK      # each plane name's stack takes the closed-form path


def campaign(rng, ijk=True, noise=0.001, n_points=None):
    truth = pose_to_matrix(np.column_stack([rng.uniform(-5, 5, (POSES, 3)),
                                            rng.uniform(-8, 8, (POSES, 3))]) + [400, 300, 150, 0, 0, 30])
    points = {k: helpers.corner_points(T, rng, n=n_points(k) if n_points else 4, noise=noise,
                                       ijk=ijk) for k, T in enumerate(truth)}
    return helpers.as_measurements(points), truth


@pytest.mark.parametrize("ijk", [True, False])
def test_batched_fits_and_frames_equal_plane_by_plane(ijk):
    # Two point counts, so two groups per plane name, interleaved over the poses.
    m, _ = campaign(np.random.default_rng(1), ijk=ijk, n_points=lambda k: 4 + k % 2)
    fits = frames.measured_planes(m)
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
    batched = frames.frames_from_fits(fits, m)
    for pose in (0, 77, POSES - 1):
        by_pose = frames.frames_from_fits({pose: fits[pose]}, m)[pose]   # one pose: the loop
        np.testing.assert_array_equal(batched[pose], by_pose)


def test_first_bad_plane_in_pose_order_is_reported_with_file_and_line():
    m, _ = campaign(np.random.default_rng(2), noise=0.0)
    by = m.by_pose()
    late, early = by[200]["beta"], by[90]["gamma"]
    late.xyz[3] = late.xyz[1]                                   # given twice, later pose
    early.xyz[:] = early.xyz[0] + np.outer(np.arange(4), [1.0, 2.0, 3.0])   # collinear
    with pytest.raises(InputError) as err:
        frames.measured_planes(m)
    assert err.value.line == early.lines[0] and "pose 90, plane gamma" in str(err.value)
    assert "collinear" in str(err.value)


def test_first_missing_or_degenerate_pose_is_reported():
    m, _ = campaign(np.random.default_rng(3), noise=0.0)
    fits = frames.measured_planes(m)
    fits[150].pop("beta")
    fits[60]["gamma"] = fits[60]["alpha"]                      # parallel to alpha
    with pytest.raises(InputError, match="pose 60: planes alpha and gamma are nearly parallel"):
        frames.frames_from_fits(fits)
    fits[60] = frames.measured_planes(m)[60]
    with pytest.raises(InputError, match="pose 150: plane beta is missing"):
        frames.frames_from_fits(fits)


def test_ill_conditioned_poses_give_one_warning_naming_the_worst():
    m, _ = campaign(np.random.default_rng(4), noise=0.0)
    fits = frames.measured_planes(m)
    for pose, tilt in ((30, 0.08), (31, 0.04), (32, 0.06)):
        a, b = fits[pose]["alpha"].normal, fits[pose]["beta"].normal
        # gamma's normal close to the plane of n_alpha and n_beta: poor conditioning.
        g = (a + b) / np.linalg.norm(a + b) + tilt * np.cross(a, b) / np.linalg.norm(np.cross(a, b))
        gamma = fits[pose]["gamma"]
        fits[pose] = dict(fits[pose], gamma=planes.PlaneFit.from_feature(gamma.point, g))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frames.frames_from_fits(fits)
    messages = [str(w.message) for w in caught if issubclass(w.category, ThreePlanesWarning)]
    assert len(messages) == 1
    assert messages[0].startswith("pose 31 (and 2 more poses): the plane geometry amplifies")
