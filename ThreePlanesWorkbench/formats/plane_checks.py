"""Checks every reader applies to a plane it read: enough points, a real plane, sane vectors.

Errors (:class:`InputError`): no points and no fitted plane, fewer than three
points, points on a line, zero vectors. Diagnostics (``core.diagnostics``): probe
vectors or a fitted normal that are not unit vectors (they are normalised),
and probe vectors or a fitted normal that disagree with the normal of the
points by more than :data:`NORMAL_TOLERANCE_DEG`.

The points' normal here is a plain SVD (total least squares) normal: the
check needs only a direction, not the full fit of ``engine/measure/planes.py``, and the
formats layer stays free of the engine.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import COLLINEAR_ABSOLUTE, COLLINEAR_RELATIVE
from ThreePlanesWorkbench.core.units import MAX_PLAUSIBLE_MM

#: A vector whose length differs from 1 by more than this is "not a unit vector".
#: CMM files print 4 to 6 decimals; rounding then changes the length by < 1e-4.
UNIT_TOLERANCE = 1e-3
#: Probe vectors and normals this far (degrees) from the points' normal are reported.
#: Hand-guided probing tilts the approach by a degree or two; more means a wrong
#: vector, a wrong feature or a sign convention mix-up.
NORMAL_TOLERANCE_DEG = 5.0
#: Points of one plane that all lie within this (mm, a micrometre) of each other are no
#: plane a CMM measures (its probe's own ball is a millimetre or more): a scale or unit
#: mix-up, named as such rather than as points "on a line" (the line test's absolute
#: floor is below the spread of such points).
MIN_PLANE_EXTENT = 1e-3


def normalise_vectors(ijk, what, source=None, lines=None, element=None, diagnostics=None):
    """Unit vectors from ``ijk (n, 3)``; warn once about those that were not unit length.

    ``what`` names them in messages: a plural ("probe vectors of plane A") for
    several, a singular ("the normal of the fitted plane A") for one.
    Raises :class:`InputError` for a zero vector (no direction at all).
    """
    diagnostics = collector(diagnostics)
    ijk = np.asarray(ijk, dtype=float).reshape(-1, 3)
    several = len(ijk) > 1
    length = np.linalg.norm(ijk, axis=1)
    zero = np.flatnonzero(length < 1e-12)
    if zero.size:
        k = int(zero[0])
        raise InputError(f"{'one of the ' if several else ''}{what} is a zero vector",
                         file=source, line=_line(lines, k), element=element)
    off = np.flatnonzero(np.abs(length - 1.0) > UNIT_TOLERANCE)
    if off.size:
        k = int(off[np.argmax(np.abs(length[off] - 1.0))])
        verb = (f"{off.size} of {len(ijk)} {what} are not unit vectors" if several
                else f"{what} is not a unit vector")
        diagnostics.warn(f"{verb} (length {length[k]:.6g}); normalised",
                         file=source, line=_line(lines, k), element=element)
    return ijk / length[:, None]


def check_plane(plane, element=None, fitted_line=None, diagnostics=None):
    """Validate a ``core.points.PlanePoints`` just read; normalise its vectors; warn on oddities.

    ``plane.xyz`` must then hold three or more points not on a line, or be
    empty with ``plane.fitted`` set. One or two points next to a fitted plane
    are dropped with a warning (no plane can be fitted to them; the CMM's one is
    used). ``fitted_line`` is the line of the fitted plane, for messages.
    Returns ``plane``.
    """
    diagnostics = collector(diagnostics)
    name, source = plane.label, plane.source
    where = dict(file=source, element=element)
    coordinates = [plane.xyz] + ([np.asarray(plane.fitted[0], dtype=float)] if plane.fitted
                                 is not None else [])
    for values in coordinates:
        beyond = np.flatnonzero(~(np.abs(values.reshape(-1, 3)) <= MAX_PLAUSIBLE_MM).all(axis=1))
        if beyond.size:
            line = fitted_line if values is not plane.xyz else _line(plane.lines, beyond[0])
            raise InputError(f"plane {name}: a coordinate beyond {MAX_PLAUSIBLE_MM:g} mm",
                             line=line, **where)
    if plane.fitted is not None:
        point, normal = plane.fitted
        normal = normalise_vectors(normal, f"the normal of the fitted plane {name}",
                                   source, [fitted_line], element, diagnostics)[0]
        plane.fitted = (np.asarray(point, dtype=float).reshape(3), normal)
    n = len(plane.xyz)
    if n == 0:
        if plane.fitted is None:
            raise InputError(f"plane {name} has no points and no fitted plane", **where)
        return plane
    if n < 3:
        if plane.fitted is None:
            raise InputError(f"plane {name} has {n} point{'s' if n > 1 else ''}: fewer than "
                             "three", line=_line(plane.lines, 0), **where)
        diagnostics.warn(f"plane {name} has only {n} point{'s' if n > 1 else ''}: the CMM's fitted plane "
                         "is used", line=_line(plane.lines, 0), **where)
        plane.xyz, plane.ijk, plane.lines = np.zeros((0, 3)), None, []
        return plane
    centred = plane.xyz - plane.xyz.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    off_line = np.hypot(s[1], s[2]) / np.sqrt(n)
    extent = np.ptp(plane.xyz, axis=0).max()
    if COLLINEAR_RELATIVE * extent < off_line and extent < MIN_PLANE_EXTENT:
        raise InputError(f"the {n} points of plane {name} all lie within {extent:.3g} mm of "
                         f"each other: too small for a measured plane (check the file's "
                         f"units or scale)", line=_line(plane.lines, 0), **where)
    if off_line <= COLLINEAR_ABSOLUTE + COLLINEAR_RELATIVE * extent:
        raise InputError(f"the {n} points of plane {name} lie on a line (or coincide): they "
                         "define no plane", line=_line(plane.lines, 0), **where)
    normal = vt[2]
    if plane.ijk is not None:
        plane.ijk = normalise_vectors(plane.ijk, f"probe vectors of plane {name}",
                                      source, plane.lines, element, diagnostics)
        if plane.ijk.sum(axis=0) @ normal < 0:
            normal = -normal
        angles = np.degrees(np.arccos(np.clip(plane.ijk @ normal, -1.0, 1.0)))
        bad = np.flatnonzero(angles > NORMAL_TOLERANCE_DEG)
        if bad.size:
            k = int(bad[np.argmax(angles[bad])])
            diagnostics.warn(f"{bad.size} of {n} probe vectors of plane {name} differ from the normal of "
                             f"its points by more than {NORMAL_TOLERANCE_DEG:g} deg (worst "
                             f"{angles[k]:.1f} deg)", line=_line(plane.lines, k), **where)
    if plane.fitted is not None:
        fitted_normal = plane.fitted[1]
        cosine = fitted_normal @ normal
        if plane.ijk is None:
            cosine = abs(cosine)  # the points alone do not tell the outward side
        angle = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
        if angle > NORMAL_TOLERANCE_DEG:
            diagnostics.warn(f"the fitted normal of plane {name} differs from the normal of its points "
                             f"by {angle:.1f} deg", line=fitted_line, **where)
    return plane


def silent_planes(planes):
    """``{index: normalised ijk or None}`` of the ``planes`` that :func:`check_plane`
    passes with nothing to report, all checked at once.

    Those are the planes of three or more points without a fitted plane whose
    coordinates, spread and unit probe vectors near the points' normal pass
    every check: nearly all of a file. They are checked together, one stacked
    SVD per number of points, with the arithmetic of :func:`check_plane`; a
    reader gives every other plane to :func:`check_plane` in its turn, so the
    errors and diagnostics, and their order, are those of checking one plane at
    a time.
    """
    clean = {}
    by_shape = {}
    for k, plane in enumerate(planes):
        if plane.fitted is None and len(plane.xyz) >= 3:
            by_shape.setdefault((len(plane.xyz), plane.ijk is not None), []).append(k)
    for (n, with_ijk), alike in by_shape.items():
        for start in range(0, len(alike), SILENT_BATCH):
            _check_alike(planes, alike[start:start + SILENT_BATCH], n, with_ijk, clean)
    return clean


#: Planes checked in one stack by :func:`silent_planes`: its dozen arrays of 24 bytes a
#: point take a few megabytes however large the campaign.
SILENT_BATCH = 8192


def _check_alike(planes, members, n, with_ijk, clean):
    """:func:`silent_planes` of the planes ``members`` of ``n`` points each."""
    xyz = np.stack([planes[k].xyz for k in members])                  # (G, n, 3)
    good = (np.abs(xyz) <= MAX_PLAUSIBLE_MM).all(axis=(1, 2))
    centred = xyz - xyz.mean(axis=1, keepdims=True)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    off_line = np.hypot(s[:, 1], s[:, 2]) / np.sqrt(n)
    extent = np.ptp(xyz, axis=1).max(axis=1)
    good &= ~(off_line <= COLLINEAR_ABSOLUTE + COLLINEAR_RELATIVE * extent)
    good &= extent >= MIN_PLANE_EXTENT
    ijk = None
    if with_ijk:
        raw = np.stack([np.asarray(planes[k].ijk, dtype=float).reshape(-1, 3)
                        for k in members])
        length = np.linalg.norm(raw, axis=2)
        good &= (length >= 1e-12).all(axis=1) & \
            ~(np.abs(length - 1.0) > UNIT_TOLERANCE).any(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ijk = raw / length[:, :, None]
        normal = vt[:, 2]
        flip = np.einsum("ga,ga->g", ijk.sum(axis=1), normal) < 0
        normal = np.where(flip[:, None], -normal, normal)
        angles = np.degrees(np.arccos(np.clip(np.einsum("gna,ga->gn", ijk, normal),
                                              -1.0, 1.0)))
        good &= ~(angles > NORMAL_TOLERANCE_DEG).any(axis=1)
    for g in np.flatnonzero(good):
        clean[members[g]] = None if ijk is None else ijk[g]


def _line(lines, k):
    return lines[k] if lines and k < len(lines) else None
