"""Platform frames (eqn 5) and relative poses (eqn 6) against closed forms and known motions."""
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure import frames
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints

# A non-orthogonal corner in {p}: alpha is z = 0 (normal +z); beta contains the
# X axis and leans 17 deg off vertical, so n_beta x n_alpha = +x; gamma passes
# through the origin with a normal 20-ish deg off the X axis.
N_ALPHA = np.array([0.0, 0.0, 1.0])
N_BETA = np.array([0.0, np.cos(np.radians(17)), np.sin(np.radians(17))])
N_GAMMA = np.array([1.0, 0.25, 0.3]) / np.linalg.norm([1.0, 0.25, 0.3])


NORMALS = {"alpha": N_ALPHA, "beta": N_BETA, "gamma": N_GAMMA}


def face_edges(name):
    """The two edges of the convex corner {x : n . x <= 0 for all three n} on face ``name``."""
    others = [v for k, v in NORMALS.items() if k != name]
    edges = []
    for k, other in enumerate(others):
        e = np.cross(NORMALS[name], other)
        e /= np.linalg.norm(e)
        edges.append(-e if e @ others[1 - k] > 0 else e)   # inside the third face's half-space
    return edges


def corner_points(mTp, rng, n=4, noise=0.0, spread=20.0, offset=8.0, ijk=True):
    """Measurements of one pose: n points on each face of the convex corner, moved by mTp.

    The points lie on the faces ({x : n_i . x = 0, n_j . x <= 0}) from ``offset``
    to ``offset + spread`` mm along the face's edges, so the planes are not
    probed where they meet.
    """
    planes = {}
    for name, nrm in NORMALS.items():
        e1, e2 = face_edges(name)
        st = rng.uniform(offset, offset + spread, (n, 2))
        pts = st[:, :1] * e1 + st[:, 1:] * e2 + rng.normal(0, noise, (n, 1)) * nrm
        planes[name] = (pts @ mTp[:3, :3].T + mTp[:3, 3],
                        np.tile(mTp[:3, :3] @ nrm, (n, 1)) if ijk else None)
    return planes


def as_measurements(poses_points, source="points.csv"):
    m = Measurements()
    line = 2
    for pose, planes in poses_points.items():
        for name, (xyz, ijk) in planes.items():
            m.add(PlanePoints(pose, name, xyz, ijk, list(range(line, line + len(xyz))), source))
            line += len(xyz)
    return m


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


def test_relative_poses_are_eqn6():
    rng = np.random.default_rng(12)
    mTb = pose_to_matrix([100, 200, -50, 30, 10, -70])
    bTp = pose_to_matrix(np.column_stack([rng.uniform(-5, 5, (6, 3)), rng.uniform(-8, 8, (6, 3))]))
    bTp[0] = np.eye(4)
    mTp = mTb @ bTp
    out = frames.relative_poses(mTp, np.arange(6) == 0)
    np.testing.assert_allclose(out, bTp, atol=1e-12)


def test_several_home_measurements_are_averaged_as_rotations():
    # Two home frames rotated +-40 deg about z from the true home. Their
    # element-wise mean is no rotation (its columns shrink by cos 40 deg); the
    # rotation mean is exactly the middle.
    mTb = pose_to_matrix([10, 20, 30, 0, 0, 0])
    turn = np.stack([pose_to_matrix([1, 0, 0, 40, 0, 0]), pose_to_matrix([-1, 0, 0, -40, 0, 0])])
    homes = mTb @ turn
    move = mTb @ pose_to_matrix([3, 2, 1, 5, 6, 7])
    out = frames.relative_poses(np.concatenate([homes, move[None]]), [True, True, False])
    np.testing.assert_allclose(out[2], pose_to_matrix([3, 2, 1, 5, 6, 7]), atol=1e-12)
    np.testing.assert_allclose(out[0], turn[0], atol=1e-12)
    naive = homes[:, :3, :3].mean(axis=0)
    assert abs(np.linalg.det(naive) - 1) > 0.3          # why element-wise is wrong
    with pytest.raises(InputError, match="no home measurement"):
        frames.relative_poses(homes, [False, False])


def test_measured_frames_from_noiseless_points_recover_the_poses():
    rng = np.random.default_rng(13)
    mTb = pose_to_matrix([300, 250, 120, 15, -5, 100])
    truth = {0: np.eye(4), 1: pose_to_matrix([2, -3, 4, 3, -2, 5]),
             2: pose_to_matrix([-4, 1, -2, -6, 4, -1])}
    m = as_measurements({k: corner_points(mTb @ T, rng) for k, T in truth.items()})
    mTp = frames.measured_frames(m)
    assert list(mTp) == [0, 1, 2]
    bTp = frames.relative_poses(np.stack(list(mTp.values())),
                                frames.home_poses(list(mTp)))
    np.testing.assert_allclose(bTp, np.stack(list(truth.values())), atol=1e-11)


def test_normal_signs_without_probe_vectors_come_from_the_other_faces():
    rng = np.random.default_rng(14)
    T = pose_to_matrix([5, 6, 7, 20, 30, 40])
    m = as_measurements({0: corner_points(T, rng, ijk=False)})
    fits = frames.measured_planes(m)[0]
    # The corner's solid lies behind every face: each face's normal points away from
    # the other faces' points. For this corner that is the +normals chosen above.
    for name, nrm in (("alpha", N_ALPHA), ("beta", N_BETA), ("gamma", N_GAMMA)):
        assert fits[name].oriented
        np.testing.assert_allclose(fits[name].normal, T[:3, :3] @ nrm, atol=1e-13)
    np.testing.assert_allclose(frames.measured_frames(m)[0], T, atol=1e-12)


def test_bad_points_are_reported_with_file_and_line():
    rng = np.random.default_rng(15)
    pts = {0: corner_points(np.eye(4), rng)}
    xyz, ijk = pts[0]["beta"]
    xyz[2] = xyz[0]
    m = as_measurements(pts, source="run.csv")
    with pytest.raises(InputError) as info:
        frames.measured_frames(m)
    # alpha takes lines 2-5, beta 6-9: its third point is line 8.
    assert str(info.value).startswith("run.csv:8: pose 0, plane beta: point 3 repeats point 1")


def test_missing_plane_and_degenerate_pose_are_reported():
    rng = np.random.default_rng(16)
    pts = corner_points(np.eye(4), rng)
    m = as_measurements({4: {"alpha": pts["alpha"], "beta": pts["beta"]}}, source="a.csv")
    with pytest.raises(InputError, match="a.csv: pose 4: plane gamma is missing"):
        frames.measured_frames(m)
    m = as_measurements({4: {"alpha": pts["alpha"], "beta": pts["beta"], "gamma": pts["alpha"]}},
                        source="a.csv")
    with pytest.raises(InputError, match="a.csv: pose 4: planes alpha and gamma are nearly "
                                         "parallel"):
        frames.measured_frames(m)


def test_fitted_features_without_points_make_a_frame():
    T = pose_to_matrix([1, 2, 3, 4, 5, 6])
    m = Measurements()
    for name, nrm in (("alpha", N_ALPHA), ("beta", N_BETA), ("gamma", N_GAMMA)):
        m.add(PlanePoints(7, name, np.zeros((0, 3)), source="x.dmo",
                          fitted=(T[:3, 3], T[:3, :3] @ nrm)))
    np.testing.assert_allclose(frames.measured_frames(m)[7], T, atol=1e-14)


def test_home_poses_are_pose_zero_and_zero_displacements():
    motors = {0: np.zeros(6), 1: np.ones(6), 2: np.zeros(6)}
    assert frames.home_poses([0, 1, 2, 3]).tolist() == [True, False, False, False]
    assert frames.home_poses([0, 1, 2, 3], motors).tolist() == [True, False, True, False]


def test_mean_transform_is_invariant_and_orthonormal():
    rng = np.random.default_rng(17)
    R = Rotation.from_rotvec(rng.normal(0, 0.01, (5, 3))).as_matrix()
    T = np.zeros((5, 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R, rng.normal(size=(5, 3)), 1
    M = frames.mean_transform(T)
    np.testing.assert_allclose(M[:3, :3] @ M[:3, :3].T, np.eye(3), atol=1e-14)
    G = pose_to_matrix([0, 0, 0, 30, 20, 10])
    MG = frames.mean_transform(G @ T)                  # a common motion moves the mean with it
    np.testing.assert_allclose(MG, G @ M, atol=1e-12)
    np.testing.assert_allclose(invert_transform(M) @ M, np.eye(4), atol=1e-14)


def test_condition_number_closed_form_matches_numpy():
    rng = np.random.default_rng(18)
    n = rng.normal(size=(2000, 3, 3))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    geo = frames.frame_geometry(n[:, 0], n[:, 1], n[:, 2])
    # Closed form vs LAPACK's SVD: agree to ~1e-12 relative for the conditions of
    # random triples (up to ~1e4 here).
    np.testing.assert_allclose(geo["condition"], np.linalg.cond(n), rtol=1e-9)
    assert frames.frame_geometry(*np.eye(3))["condition"] == pytest.approx(1.0, abs=1e-15)


def test_single_home_is_exactly_the_identity():
    T = pose_to_matrix(np.array([[10, 20, 30, 40, 50, 60], [1, 2, 3, 4, 5, 6.0]]))
    out = frames.relative_poses(T, [True, False])
    assert np.array_equal(out[0], np.eye(4))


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
        frames.measured_frames(m)
    assert len(record) == 1
    assert "(and 2 more poses)" in str(record[0].message)
    assert "condition number" in str(record[0].message)


def _twin_measurements(negate=False, drop=False):
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    twin = make_twin(seed=4)
    m = twin.measure(twin.calibration_motors(3))
    for pp in m.planes:
        if drop:
            pp.ijk = None
        elif negate:
            pp.ijk = -pp.ijk
    return m


def test_approach_vectors_pointing_into_the_material_are_warned():
    import warnings
    from ThreePlanesWorkbench.engine.measure.frames import measured_frames
    from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning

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
