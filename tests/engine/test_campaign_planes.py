"""Every plane of a campaign fitted: normal signs from the corner without probe vectors,
probe vectors pointing into the material warned of, and on the vectorised path the first
bad plane in pose order still the one reported with its file and line."""
import warnings

import numpy as np
import pytest

from three_plane_corner import (N_ALPHA, N_BETA, N_GAMMA, as_measurements, corner_points,
                                vectorised_campaign)
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError


def test_normal_signs_without_probe_vectors_come_from_the_other_faces():
    rng = np.random.default_rng(14)
    T = pose_to_matrix([5, 6, 7, 20, 30, 40])
    m = as_measurements({0: corner_points(T, rng, ijk=False)})
    fits = measured_planes(m)[0]
    # The corner's solid lies behind every face: each face's normal points away from
    # the other faces' points. For this corner that is the +normals chosen above.
    for name, nrm in (("alpha", N_ALPHA), ("beta", N_BETA), ("gamma", N_GAMMA)):
        assert fits[name].oriented
        np.testing.assert_allclose(fits[name].normal, T[:3, :3] @ nrm, atol=1e-13)
    np.testing.assert_allclose(measured_frames(m)[0], T, atol=1e-12)


def test_first_bad_plane_in_pose_order_is_reported_with_file_and_line():
    m, _ = vectorised_campaign(np.random.default_rng(2), noise=0.0)
    by = m.by_pose()
    late, early = by[200]["beta"], by[90]["gamma"]
    late.xyz[3] = late.xyz[1]                                   # given twice, later pose
    early.xyz[:] = early.xyz[0] + np.outer(np.arange(4), [1.0, 2.0, 3.0])   # collinear
    with pytest.raises(InputError) as err:
        measured_planes(m)
    assert err.value.line == early.lines[0] and "pose 90, plane gamma" in str(err.value)
    assert "collinear" in str(err.value)


def _twin_measurements(negate=False, drop=False):
    twin = make_twin(seed=4)
    m = twin.measure(twin.calibration_motors(3))
    for pp in m.planes:
        if drop:
            pp.ijk = None
        elif negate:
            pp.ijk = -pp.ijk
    return m


def test_approach_vectors_pointing_into_the_material_are_warned():
    def messages(m):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            frames = measured_frames(m)
        return frames, [str(w.message) for w in caught
                        if issubclass(w.category, ThreePlanesWarning)]

    outward, quiet = messages(_twin_measurements())
    assert not [t for t in quiet if "approach vectors" in t]
    unoriented, quiet = messages(_twin_measurements(drop=True))
    assert not [t for t in quiet if "approach vectors" in t]
    inward, loud = messages(_twin_measurements(negate=True))
    warned = [t for t in loud if "approach vectors" in t]
    assert len(warned) == 1 and "4 pose(s)" in warned[0] and "Negate i,j,k" in warned[0]
    # The warning is right: the corner rule (no vectors) agrees with the outward
    # vectors, and the inward ones give other (mirrored) frames.
    for pose in outward:
        assert np.allclose(unoriented[pose], outward[pose], atol=1e-9)
        assert not np.allclose(inward[pose][:3, :3], outward[pose][:3, :3], atol=1e-3)
