"""Every plane of a campaign fitted, its normals' orientation checked across poses and planes.

``Measurements`` (probe points in the CMM frame {m}, mm, labels mapped to
alpha/beta/gamma) -> ``{pose: {label: PlaneFit}}``: alike planes fitted in one
vectorised call (``planes.fit_planes``), a plane whose normal is reversed at a
few poses turned back with a warning, probe vectors pointing into the material
warned of; errors name the file and line of the points.
"""

from dataclasses import replace

import numpy as np

from ThreePlanesWorkbench.engine.measure.planes import PlaneFit, PointSetError, fit_planes
from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError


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
