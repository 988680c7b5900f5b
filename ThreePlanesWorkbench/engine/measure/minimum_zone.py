"""Minimum-zone flatness of a point set, exactly: the thinnest slab holding all its points.

The Chebyshev plane of ISO 12781 that CMM software reports, in the points'
units (mm in {m}); ``planes.PlaneFit.minimum_zone_flatness`` asks it of a fit.
"""

import numpy as np
from scipy.spatial import ConvexHull, QhullError


def minimum_zone(xyz):
    """Exact minimum-zone flatness of a point set: the thinnest slab holding all points.

    Method (Houle & Toussaint 1988, "Computing the width of a set"): the
    minimum width of a finite point set equals that of its convex hull, and
    the thinnest slab of a convex polytope touches it either with a facet on
    one side and a vertex on the other (3-1 contact) or with an edge on each
    side (2-2 contact; the two edges antipodal). All facets and all antipodal
    edge pairs of the hull are enumerated; every candidate direction's width
    is then computed exactly as the range of the points along it, so a
    candidate can never report less than a true slab width, and the optimum is
    among the candidates.

    CMM planes are nearly flat, so the hull is computed after an affine
    stretch of the LS-normal coordinate (an affine map keeps hull facets,
    edges and parallel supporting planes, not widths); widths are measured in
    the original coordinates.

    Parameters
    ----------
    xyz : array (n, 3), n >= 3, mm

    Returns
    -------
    width : float
        Minimum-zone flatness, mm.
    normal : ndarray (3,)
        Unit normal of the minimum-zone slab (sign arbitrary).
    """
    xyz = np.asarray(xyz, dtype=float)
    centred = xyz - xyz.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    local = centred @ vt.T                        # u, v in-plane, w along the LS normal
    w_range = np.ptp(local[:, 2])
    if w_range <= 1e-12 * max(s[0], 1e-300):
        return float(w_range), vt[2].copy()       # coplanar to round-off: the LS plane
    scale = np.ptp(local[:, :2], axis=0).max() / w_range
    stretched = local * np.array([1.0, 1.0, scale])
    try:
        hull = ConvexHull(stretched)
    except QhullError:
        hull = ConvexHull(stretched, qhull_options="QJ")

    # Candidate directions, in local (unstretched) coordinates. A plane
    # n_s . x = c in stretched coordinates is n . x = c with n = n_s * [1, 1, scale].
    stretch = np.array([1.0, 1.0, scale])
    facet_normals = hull.equations[:, :3] * stretch
    candidates = [facet_normals]

    # Edges of the (triangulated) hull with their two adjacent facets.
    simplices = hull.simplices
    edges = {}
    for f, tri in enumerate(simplices):
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edges.setdefault((min(a, b), max(a, b)), []).append(f)
    edge_list = np.array([key for key, fs in edges.items() if len(fs) == 2])
    adjacent = np.array([edges[tuple(e)] for e in edge_list])
    if len(edge_list) >= 2:
        d = stretched[edge_list[:, 1]] - stretched[edge_list[:, 0]]
        f1 = hull.equations[adjacent[:, 0], :3]
        f2 = hull.equations[adjacent[:, 1], :3]
        candidates.append(_antipodal_edge_directions(d, f1, f2) * stretch)

    directions = np.concatenate(candidates)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    widths = np.ptp(local @ directions.T, axis=0)
    best = int(np.argmin(widths))
    return float(widths[best]), directions[best] @ vt


def _antipodal_edge_directions(d, f1, f2):
    """Directions (in stretched coordinates) of slabs touching two hull edges.

    Edge ``a`` (direction ``d[a]``, adjacent facet normals ``f1[a]``, ``f2[a]``)
    supports the plane with outward normal ``m`` (perpendicular to ``d[a]``)
    iff ``m`` lies between ``f1[a]`` and ``f2[a]``. For a pair (a, b),
    m = +-(d[a] x d[b]); it is kept when ``m`` supports a and ``-m`` supports b.
    Every slab normal can be taken with a non-negative component along the
    LS normal (the stretched z axis), so ``a`` need only range over edges with
    an adjacent facet facing up and ``b`` over edges with one facing down. A
    slightly loose tolerance only adds candidates, whose widths are measured
    exactly afterwards. Parallel edges give no single direction; their slabs'
    extreme directions are facet normals, already candidates.
    """
    tol = 1e-9
    up = np.flatnonzero(np.maximum(f1[:, 2], f2[:, 2]) >= -tol)
    down = np.flatnonzero(np.minimum(f1[:, 2], f2[:, 2]) <= tol)
    db, f1b, f2b = d[down], f1[down], f2[down]
    chunk = max(1, 1_000_000 // max(len(down), 1))   # pairs per block: bounds the memory
    out = []
    for start in range(0, len(up), chunk):
        rows = up[start:start + chunk]
        da, f1a, f2a = d[rows], f1[rows], f2[rows]
        m = np.cross(da[:, None, :], db[None, :, :])          # (A, B, 3)
        norm = np.linalg.norm(m, axis=-1)
        ok = norm > 1e-12 * np.linalg.norm(da, axis=1)[:, None] * np.linalg.norm(db, axis=1)
        m = m / np.where(ok, norm, 1.0)[..., None]
        # Orient m outward at edge a: m must have a non-negative part along f1 + f2.
        s = np.sign(np.einsum("abk,ak->ab", m, f1a + f2a))
        m = m * np.where(s == 0, 1.0, s)[..., None]
        keep = (ok & _between(m, f1a[:, None, :], f2a[:, None, :], tol)
                & _between(-m, f1b[None, :, :], f2b[None, :, :], tol))
        out.append(m[keep])
    return np.concatenate(out) if out else np.zeros((0, 3))


def _between(m, f1, f2, tol):
    """True where unit ``m`` lies in the cone spanned by unit ``f1`` and ``f2`` (all coplanar)."""
    # m = a f1 + b f2 with a, b >= 0  <=>  m x f2 and f1 x m point along f1 x f2.
    axis = np.cross(f1, f2)
    return ((np.einsum("...k,...k->...", np.cross(f1, m), axis) >= -tol) &
            (np.einsum("...k,...k->...", np.cross(m, f2), axis) >= -tol) &
            (np.einsum("...k,...k->...", m, f1 + f2) >= -tol))
