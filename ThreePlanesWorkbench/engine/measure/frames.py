"""The platform frame from three planes, and relative poses (paper eqns 5 and 6).

SPEC.md section 1: origin = the common point of the planes alpha, beta, gamma;
X = direction of n_beta x n_alpha; Z = n_alpha; Y = Z x X. The normals are
outward unit normals in the CMM frame {m}; the planes need not be
perpendicular nor physically touch. ``mTp`` maps {p} coordinates to {m}.

Relative poses: bTp(k) = inverse(mTp(home)) . mTp(k), with the home frame the
rotation mean (scipy's ``Rotation.mean``, the chordal L2 mean of the
quaternions) and the arithmetic mean origin of every home measurement.
"""

from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.planes import PlaneFit, PointSetError, fit_planes
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, make_transform
from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES

#: Two planes at less than this angle (deg) are too close to parallel to intersect reliably.
MIN_PLANE_ANGLE_DEG = 1.0
#: gamma's normal less than this (deg) out of the plane of n_alpha, n_beta: the
#: three normals are (nearly) coplanar and the planes meet in no single point.
MIN_OUT_OF_PLANE_DEG = 1.0
#: Warn when the normals matrix's condition number exceeds this: the origin's
#: error is then up to that many times the planes' position errors (1 for an
#: orthogonal corner).
CONDITION_WARNING = 10.0


class DegenerateFrameError(InputError):
    """Three planes that define no frame; ``index`` is the flat index of the first bad triple."""

    def __init__(self, message, index=0):
        super().__init__(message)
        self.index = index


def frame_geometry(n_a, n_b, n_g):
    """Angles and conditioning of plane triples (vectorised over leading axes).

    Returns a dict of arrays: ``angle_ab``, ``angle_ag``, ``angle_bg`` (the
    angles between the planes, deg, in [0, 90]), ``out_of_plane`` (angle of
    n_gamma out of the plane spanned by n_alpha and n_beta, deg, in [0, 90])
    and ``condition`` (2-norm condition number of the matrix of the normals).
    """
    n_a, n_b, n_g = (np.asarray(v, dtype=float) for v in (n_a, n_b, n_g))

    def plane_angle(u, v):
        c = np.abs(np.einsum("...i,...i->...", u, v))
        s = np.linalg.norm(np.cross(u, v), axis=-1)
        return np.degrees(np.arctan2(s, c))

    ab = np.cross(n_a, n_b)
    ab_norm = np.linalg.norm(ab, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_out = np.abs(np.einsum("...i,...i->...", ab, n_g)) / ab_norm
    out_of_plane = np.degrees(np.arcsin(np.clip(np.nan_to_num(sin_out), 0.0, 1.0)))
    condition = _condition_of_unit_rows(n_a, n_b, n_g)
    return {"angle_ab": plane_angle(n_a, n_b), "angle_ag": plane_angle(n_a, n_g),
            "angle_bg": plane_angle(n_b, n_g), "out_of_plane": out_of_plane,
            "condition": condition}


def _condition_of_unit_rows(n_a, n_b, n_g):
    """2-norm condition number of the matrix with unit rows n_a, n_b, n_g, in closed form.

    Its Gram matrix G = N N^T has a unit diagonal; the largest eigenvalue comes
    from the trigonometric formula (Smith 1961), the smallest from
    det G = det(N)^2 and the trace without cancellation.
    """
    ab = np.einsum("...i,...i->...", n_a, n_b)
    ag = np.einsum("...i,...i->...", n_a, n_g)
    bg = np.einsum("...i,...i->...", n_b, n_g)
    det_n = np.einsum("...i,...i->...", n_a, np.cross(n_b, n_g))
    p = np.sqrt((ab ** 2 + ag ** 2 + bg ** 2) / 3.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.clip(np.where(p > 0, ab * ag * bg / np.where(p > 0, p, 1.0) ** 3, 0.0), -1, 1)
        largest = 1.0 + 2.0 * p * np.cos(np.arccos(r) / 3.0)
        rest = 3.0 - largest                              # sum of the two others
        product = det_n ** 2 / largest                    # product of the two others
        smallest = 2.0 * product / (rest + np.sqrt(np.maximum(rest ** 2 - 4.0 * product, 0)))
        return np.sqrt(largest / smallest)


def check_frame_geometry(n_a, n_b, n_g, warn_condition=True, where=None, diagnostics=None):
    """Raise :class:`DegenerateFrameError` for degenerate triples; warn when ill-conditioned.

    ``where`` (callable index -> str) names a triple in messages (e.g. its pose).
    Returns the :func:`frame_geometry` dict.
    """
    diagnostics = collector(diagnostics)
    geo = frame_geometry(n_a, n_b, n_g)
    name = where or (lambda k: f"plane triple {k}" if np.ndim(geo["condition"]) else "the planes")
    pairs = (("alpha", "beta", "angle_ab"), ("alpha", "gamma", "angle_ag"),
             ("beta", "gamma", "angle_bg"))
    for p, q, key in pairs:
        bad = np.atleast_1d(geo[key] < MIN_PLANE_ANGLE_DEG)
        if bad.any():
            k = int(np.argmax(bad))
            raise DegenerateFrameError(
                f"{name(k)}: planes {p} and {q} are nearly parallel ({_angles_text(geo, k)}; "
                f"at least {MIN_PLANE_ANGLE_DEG:g} deg needed)", k)
    bad = np.atleast_1d(geo["out_of_plane"] < MIN_OUT_OF_PLANE_DEG)
    if bad.any():
        k = int(np.argmax(bad))
        raise DegenerateFrameError(
            f"{name(k)}: the three normals are nearly coplanar, so the planes have no single "
            f"common point ({_angles_text(geo, k)}; at least {MIN_OUT_OF_PLANE_DEG:g} deg "
            "needed)", k)
    if warn_condition:
        poor = np.atleast_1d(geo["condition"] > CONDITION_WARNING)
        if poor.any():
            k = int(np.argmax(poor))
            more = f" and {int(poor.sum()) - 1} more" if poor.sum() > 1 else ""
            diagnostics.warn(f"{name(k)}{more}: the plane geometry amplifies probe noise "
                             f"(condition number {float(np.atleast_1d(geo['condition'])[k]):.1f} > "
                             f"{CONDITION_WARNING:g}; {_angles_text(geo, k)})")
    return geo


def _angles_text(geo, k):
    pick = {key: float(np.atleast_1d(v)[k]) for key, v in geo.items()}
    return (f"alpha-beta {pick['angle_ab']:.3f} deg, alpha-gamma {pick['angle_ag']:.3f} deg, "
            f"beta-gamma {pick['angle_bg']:.3f} deg, gamma out of the alpha-beta normal plane "
            f"{pick['out_of_plane']:.3f} deg")


def platform_frame(point_a, n_a, point_b, n_b, point_g, n_g, check=True, diagnostics=None):
    """The platform frame mTp from the planes alpha, beta, gamma (paper eqn 5, SPEC section 1).

    Parameters
    ----------
    point_a, n_a, point_b, n_b, point_g, n_g : arrays (..., 3)
        A point (mm, {m}) and the outward unit normal of each plane.
    check : bool
        Refuse degenerate triples and warn on poor conditioning
        (:func:`check_frame_geometry`).

    Returns
    -------
    ndarray (..., 4, 4)
        mTp: columns X, Y, Z of {p} and its origin, in {m}.
    """
    p_a, n_a, p_b, n_b, p_g, n_g = (np.asarray(v, dtype=float)
                                    for v in (point_a, n_a, point_b, n_b, point_g, n_g))
    n_a, n_b, n_g = (v / np.linalg.norm(v, axis=-1, keepdims=True) for v in (n_a, n_b, n_g))
    if check:
        check_frame_geometry(n_a, n_b, n_g, diagnostics=diagnostics)
    N = np.stack(np.broadcast_arrays(n_a, n_b, n_g), axis=-2)
    d = np.stack([np.einsum("...i,...i->...", n, p)
                  for n, p in ((n_a, p_a), (n_b, p_b), (n_g, p_g))], axis=-1)
    origin = np.linalg.solve(N, d[..., None])[..., 0]
    x = np.cross(n_b, n_a)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    z = np.broadcast_to(n_a, x.shape)
    y = np.cross(z, x)
    R = np.stack([x, y, z], axis=-1)
    return make_transform(R, origin)


def mean_transform(T):
    """Mean of rigid transforms (K, 4, 4): rotation mean (as rotations) and mean translation."""
    T = np.asarray(T, dtype=float)
    if len(T) == 1:
        return T[0].copy()          # no quaternion round trip for a single frame
    R = Rotation.from_matrix(T[:, :3, :3]).mean().as_matrix()
    return make_transform(R, T[:, :3, 3].mean(axis=0))


def relative_poses(mTp, is_home):
    """Relative poses bTp(k) = inverse(mTp(home)) . mTp(k) (paper eqn 6, bTp(home) = I).

    Parameters
    ----------
    mTp : array (K, 4, 4)
        Measured platform frames in {m}.
    is_home : array (K,) of bool
        The home measurements (zero motor displacements); several are
        averaged as rotations (``Rotation.mean``) and translations.

    Returns
    -------
    ndarray (K, 4, 4)
        bTp(k), with the base frame {b} = the mean home platform frame.
    """
    mTp = np.asarray(mTp, dtype=float)
    is_home = np.asarray(is_home, dtype=bool)
    if is_home.shape != mTp.shape[:1]:
        raise ValueError(f"is_home has shape {is_home.shape}, expected ({len(mTp)},)")
    if not is_home.any():
        raise InputError("no home measurement (a pose at zero motor displacements, e.g. pose 0)")
    home = mean_transform(mTp[is_home])
    out = invert_transform(home) @ mTp
    if is_home.sum() == 1:
        out[is_home] = np.eye(4)    # exactly, not R^T R to round-off
    return out


def measured_planes(measurements, sigma=None, diagnostics=None):
    """Fit every plane of every pose: ``{pose: {label: PlaneFit}}``.

    Planes given only as a fitted feature (``PlanePoints.fitted``, no points)
    become :meth:`PlaneFit.from_feature`. When a plane has no probe vectors, its
    normal sign comes from the other planes of its pose (their points lie in
    the material behind it, true for faces of a convex corner); a pose with a
    single plane and no probe vectors keeps the deterministic fallback sign.
    Errors are :class:`InputError` naming the file and line of the points.

    Planes alike (same number of points, of inside points, probe vectors or
    not, compensation) are fitted in one vectorised :func:`fit_planes` call;
    when any input is bad, the planes are fitted one by one instead, so that the
    error is the first bad plane's in pose order, exactly as a plane-by-plane fit.
    """
    by_pose = measurements.by_pose()
    try:
        fits = _measured_planes_batched(by_pose, sigma)
    except InputError:
        fits = _measured_planes_one_by_one(by_pose, sigma)
    diagnostics = collector(diagnostics)
    _make_normals_agree(by_pose, fits, diagnostics)
    _check_probe_vectors(by_pose, fits, diagnostics)
    return fits


#: Pose-plane reversals named one by one in :func:`_make_normals_agree`'s warning.
REVERSALS_NAMED = 10


def _make_normals_agree(by_pose, fits, diagnostics):
    """Reverse, with a warning naming pose and plane, a plane whose normal is opposite to
    the same plane's at most other poses; refuse a plane whose poses split evenly.

    The platform turns by degrees between poses, so a plane's normal in {m} keeps its
    direction within a few degrees; one more than 90 degrees from the others' is a
    reversed orientation (probe vectors i,j,k reversed on that plane alone), which
    would turn that pose's frame by 180 degrees. Reversal on every plane of every
    pose (approach vectors: mirrored frames) agrees with itself and is
    :func:`_check_probe_vectors`' to find.
    """
    labels = sorted({label for planes in fits.values() for label in planes})
    reversed_planes = []
    for label in labels:
        # an unoriented plane's sign is arbitrary anyway (a lone plane without i,j,k)
        poses = [pose for pose in fits if fits[pose].get(label) is not None
                 and fits[pose][label].oriented]
        if len(poses) < 2:
            continue
        normals = np.array([fits[pose][label].normal for pose in poses], dtype=float)
        axis = np.linalg.eigh(normals.T @ normals)[1][:, -1]  # the normals' common line
        along = normals @ axis
        if np.count_nonzero(along < 0) > np.count_nonzero(along > 0):
            along = -along
        opposite = [pose for pose, a in zip(poses, along) if a < 0]
        if not opposite:
            continue
        agreeing = len(poses) - len(opposite)
        if len(opposite) == agreeing:
            first = [pose for pose, a in zip(poses, along) if a > 0][0]
            raise InputError(f"plane {label}: its normal at pose(s) "
                             f"{', '.join(map(str, opposite[:REVERSALS_NAMED]))} is opposite "
                             f"to its normal at {agreeing} other pose(s) (e.g. pose {first}), "
                             f"and as many poses say each: the probe vectors i,j,k of one "
                             f"side are reversed; correct them",
                             file=by_pose[opposite[0]][label].where(0)[0],
                             line=by_pose[opposite[0]][label].where(0)[1])
        for pose in opposite:
            fits[pose][label] = _reversed(fits[pose][label])
            reversed_planes.append((pose, label))
        consensus = len(poses) - len(opposite)
        for pose in opposite[:REVERSALS_NAMED]:
            source, line = by_pose[pose][label].where(0)
            diagnostics.warn(f"pose {pose}, plane {label}: its normal is opposite to the same "
                             f"plane's at {consensus} other pose(s) (probe vectors i,j,k "
                             f"reversed on this plane?): reversed to agree with them",
                             file=source, line=line)
        if len(opposite) > REVERSALS_NAMED:
            diagnostics.warn(f"plane {label}: {len(opposite) - REVERSALS_NAMED} more poses' "
                             f"normals reversed likewise")
    return reversed_planes


def _reversed(fit):
    """``fit`` with its normal reversed: the probe-radius offset, applied along the wrong
    normal, moves to the other side (2 r), and the signed residuals change sign."""
    return replace(fit, normal=-fit.normal,
                   point=fit.point + 2.0 * fit.probe_radius * fit.normal,
                   residuals=-fit.residuals)


#: Poses whose probe vectors :func:`_check_probe_vectors` compares with the corner.
PROBE_VECTOR_CHECK_POSES = 10


def _check_probe_vectors(by_pose, fits, diagnostics):
    """Warn when the probe vectors i,j,k point into the material.

    SPEC section 1 orients each plane's normal by its points' i,j,k (outward).
    A CMM export with approach vectors instead (pointing into the part) gives
    mirrored frames without any other sign. The three planes are faces of
    the end-effector's corner, so the other faces' points lie behind each
    face's outward normal; when, on the first :data:`PROBE_VECTOR_CHECK_POSES`
    poses with probe vectors, EVERY such point of every checked plane lies in
    front of it, the vectors are reversed (a concave arrangement of faces
    would give mixed signs, and no warning).
    """
    checked = 0
    for pose, planes in by_pose.items():
        if checked >= PROBE_VECTOR_CHECK_POSES:
            break
        with_vectors = [label for label, pp in planes.items()
                        if pp.ijk is not None and len(pp.xyz) and label in fits[pose]]
        if len(planes) < 2 or not with_vectors:
            continue
        for label in with_vectors:
            fit = fits[pose][label]
            inside = _inside_points(planes, label)
            if inside is None or not len(inside):
                continue
            if np.any((inside - fit.point) @ fit.normal <= 0.0):
                return              # some point behind a face: the vectors are outward
        checked += 1
    if checked:
        first = next(iter(by_pose.values()))
        source = next(iter(first.values())).where(0)[0]
        diagnostics.warn(f"the probe vectors i,j,k point into the material on every plane of the first "
                         f"{checked} pose(s) (the other faces' points lie in front of each face): they "
                         f"look like approach vectors; SPEC's i,j,k are outward normals, and the frames "
                         f"come out mirrored. Negate i,j,k (or leave them out: the corner orients the "
                         f"planes)", file=source)


def _inside_points(planes, label):
    """Points of the other planes of a pose (behind ``label``'s plane for a convex corner)."""
    others = [q for name, q in planes.items() if name != label]
    if not others:
        return None
    return np.concatenate([q.xyz if len(q.xyz) else np.asarray(q.fitted[0], dtype=float)
                           .reshape(1, 3) for q in others])


def _measured_planes_batched(by_pose, sigma):
    fits, groups = {}, {}
    for pose, planes in by_pose.items():
        fits[pose] = dict.fromkeys(planes)        # keeps the labels' order
        for label, pp in planes.items():
            if len(pp.xyz) == 0:
                if pp.fitted is None:
                    raise InputError("no points")
                fits[pose][label] = PlaneFit.from_feature(*pp.fitted)
                continue
            inside = _inside_points(planes, label) if pp.ijk is None else None
            key = (np.shape(pp.xyz), None if pp.ijk is None else np.shape(pp.ijk),
                   None if inside is None else inside.shape, bool(pp.compensated),
                   float(pp.probe_radius))
            groups.setdefault(key, []).append((pose, label, pp, inside))
    for (_, ijk_shape, inside_shape, compensated, radius), members in groups.items():
        batch = fit_planes(np.stack([pp.xyz for _, _, pp, _ in members]),
                           None if ijk_shape is None else
                           np.stack([pp.ijk for _, _, pp, _ in members]),
                           probe_radius=radius, compensated=compensated, sigma=sigma,
                           inside=None if inside_shape is None else
                           np.stack([inside for _, _, _, inside in members]))
        for (pose, label, _, _), fit in zip(members, batch.unstack()):
            fits[pose][label] = fit
    return fits


def _measured_planes_one_by_one(by_pose, sigma):
    fits = {}
    for pose, planes in by_pose.items():
        fits[pose] = {}
        for label, pp in planes.items():
            source, line = pp.where(0)
            if len(pp.xyz) == 0:
                if pp.fitted is None:
                    raise InputError(f"pose {pose}, plane {label}: no points", file=source,
                                     line=line)
                try:
                    fits[pose][label] = PlaneFit.from_feature(*pp.fitted)
                except InputError as exc:
                    raise exc.located(file=source, line=line) from None
                continue
            inside = _inside_points(planes, label) if pp.ijk is None else None
            try:
                fits[pose][label] = fit_planes(
                    pp.xyz[None], None if pp.ijk is None else pp.ijk[None],
                    probe_radius=pp.probe_radius, compensated=pp.compensated,
                    inside=None if inside is None else inside[None], sigma=sigma)
            except PointSetError as exc:
                point = exc.point if exc.point is not None else 0
                src, ln = pp.where(point)
                raise InputError(f"pose {pose}, plane {label}: {exc.message}", file=src,
                                 line=ln) from None
            except InputError as exc:
                raise InputError(f"pose {pose}, plane {label}: {exc.message}",
                                 file=source, line=line) from None
            fits[pose][label] = fits[pose][label].take(0)
    return fits


def frames_from_fits(fits, measurements=None, diagnostics=None):
    """``{pose: mTp}`` from ``{pose: {alpha|beta|gamma: PlaneFit}}``, checking each triple.

    Degenerate triples raise :class:`InputError`; ill-conditioned ones give
    one warning for the whole campaign (the worst pose and how many). All
    poses are checked and built at once (vectorised); when a plane is missing
    or a triple degenerate, pose by pose, to report the first such pose.
    """
    diagnostics = collector(diagnostics)
    poses = list(fits)
    if not poses or any(name not in fits[pose] for pose in poses for name in PLANE_NAMES):
        return _frames_pose_by_pose(fits, measurements, diagnostics)
    planes = [[fits[pose][name] for pose in poses] for name in PLANE_NAMES]
    points = [np.stack([fit.point for fit in plane]) for plane in planes]
    normals = [np.stack([fit.normal for fit in plane]) for plane in planes]
    try:
        geo = check_frame_geometry(*normals, warn_condition=False)
    except DegenerateFrameError:
        return _frames_pose_by_pose(fits, measurements, diagnostics)
    mTp = platform_frame(points[0], normals[0], points[1], normals[1], points[2], normals[2],
                         check=False)
    poor = geo["condition"] > CONDITION_WARNING
    if poor.any():
        k = int(np.argmax(np.where(poor, geo["condition"], -np.inf)))
        more = f" (and {int(poor.sum()) - 1} more poses)" if poor.sum() > 1 else ""
        diagnostics.warn(f"pose {poses[k]}{more}: the plane geometry amplifies probe noise (condition "
                         f"number {float(geo['condition'][k]):.1f} > {CONDITION_WARNING:g}; "
                         f"{_angles_text(geo, k)})", file=_sources(measurements, poses[k]))
    return dict(zip(poses, mTp))


def _frames_pose_by_pose(fits, measurements, diagnostics):
    frames, poor = {}, []
    for pose, planes in fits.items():
        missing = [name for name in PLANE_NAMES if name not in planes]
        if missing:
            raise InputError(f"pose {pose}: plane {missing[0]} is missing (found "
                             f"{', '.join(sorted(planes))})", file=_sources(measurements, pose))
        a, b, g = (planes[name] for name in PLANE_NAMES)
        try:
            geo = check_frame_geometry(a.normal, b.normal, g.normal, warn_condition=False,
                                       where=lambda k: f"pose {pose}")
        except DegenerateFrameError as exc:
            raise InputError(exc.message, file=_sources(measurements, pose)) from None
        if geo["condition"] > CONDITION_WARNING:
            poor.append((float(geo["condition"]), pose, geo))
        frames[pose] = platform_frame(a.point, a.normal, b.point, b.normal, g.point, g.normal,
                                      check=False)
    if poor:
        condition, pose, geo = max(poor, key=lambda item: item[0])
        more = f" (and {len(poor) - 1} more poses)" if len(poor) > 1 else ""
        diagnostics.warn(f"pose {pose}{more}: the plane geometry amplifies probe noise (condition number "
                         f"{condition:.1f} > {CONDITION_WARNING:g}; {_angles_text(geo, 0)})",
                         file=_sources(measurements, pose))
    return frames


def _sources(measurements, pose):
    if measurements is None:
        return None
    files = sorted({p.source for p in measurements.planes if p.pose == pose and p.source})
    return ", ".join(files) or None


def measured_frames(measurements, sigma=None, diagnostics=None):
    """``{pose: mTp (4, 4)}``: the platform frame of every pose, from its three fitted planes.

    ``measurements`` must have its labels mapped to alpha/beta/gamma
    (``Measurements.mapped``). Raises :class:`InputError` (file and line) for
    bad points, a missing plane or a degenerate triple; tells ``diagnostics``
    (``core.diagnostics``) when a triple is ill-conditioned or the probe vectors
    look reversed.
    """
    return frames_from_fits(measured_planes(measurements, sigma=sigma, diagnostics=diagnostics),
                            measurements, diagnostics)


def home_poses(poses, motors=None, zero_tolerance=0.0):
    """Which of ``poses`` are home measurements: pose 0, and every pose whose motor
    displacements are all zero (``motors`` = ``{pose: h (6,)}``, mm) when given."""
    poses = list(poses)
    is_home = np.array([p == 0 for p in poses])
    if motors is not None:
        for k, p in enumerate(poses):
            if p in motors and np.all(np.abs(np.asarray(motors[p])) <= zero_tolerance):
                is_home[k] = True
    return is_home


def measured_relative_poses(measurements, poses, is_home, diagnostics=None):
    """bTp(k) (K, 4, 4) of ``poses`` by the three-planes method (eqns 5 and 6)."""
    return relative_poses(measured_frames_of(measurements, poses, diagnostics), is_home)


def measured_frames_of(measurements, poses, diagnostics=None):
    """mTp(k) (K, 4, 4) of ``poses``, the platform frames in the CMM frame (eqn 5)."""
    frames = measured_frames(measurements, diagnostics=diagnostics)
    return np.array([frames[p] for p in poses])
