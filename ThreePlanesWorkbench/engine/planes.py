"""Plane fitting from CMM probe points: orthogonal least squares, flatness, uncertainty.

All coordinates are in the CMM frame {m}, mm. A plane is a point on it and its
OUTWARD unit normal (SPEC.md section 1: pointing away from the material, toward
the side the probe comes from).

- Fit: orthogonal (total) least squares. The plane passes through the centroid
  and its normal is the right singular vector of the centred points with the
  smallest singular value; exact for 3 points, best fit for more.
- Normal sign: from the probe vectors ``ijk`` when given (the normal points the
  way their sum points); otherwise from ``inside``, points known to lie in the
  material behind the plane (for faces of a convex body, e.g. the three faces
  of a convex corner, the points of the OTHER faces are such points; see
  ``frames.measured_frames``). With neither, the sign is a deterministic
  convention (largest component positive) and ``PlaneFit.oriented`` is False.
- Probe-radius compensation: uncompensated points are ball centres, one radius
  off the surface on the outward side, so the surface plane is the centre plane
  moved by ``-probe_radius * normal``.
- Flatness: least-squares flatness is max - min of the residuals to the LS
  plane; the minimum-zone flatness (the width of the thinnest slab holding all
  points, the Chebyshev plane of ISO 12781 that CMM software reports) is
  computed exactly by :func:`minimum_zone`.
- Uncertainty: standard uncertainties of the normal and offset by first-order
  propagation of independent probe noise along the normal, with the noise
  standard deviation estimated from the residuals (n - 3 degrees of freedom)
  unless given.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from ThreePlanesWorkbench.errors import InputError

#: Two points closer than this (mm) are the same point given twice.
DUPLICATE_TOLERANCE = 1e-9
#: Points whose RMS distance from their best-fit line is below this (mm), or
#: below this fraction of their extent, are collinear: they define no plane.
COLLINEAR_ABSOLUTE = 1e-7
COLLINEAR_RELATIVE = 1e-9


@dataclass
class PlaneFit:
    """A fitted plane, or a stack of them (leading axes ``S``, e.g. ``(N,)``).

    Attributes
    ----------
    point : ndarray (S..., 3)
        Point on the surface plane in {m}, mm (the centroid of the points,
        probe-radius compensated).
    normal : ndarray (S..., 3)
        Outward unit normal.
    residuals : ndarray (S..., n)
        Signed distances of the points from the plane, mm (positive outward).
    flatness : ndarray (S...)
        Least-squares flatness, max - min residual, mm.
    rms : ndarray (S...)
        RMS residual, mm.
    n_points : int
        Points per plane (0 for a plane given as a fitted feature).
    sigma : ndarray (S...)
        Probe noise standard deviation used for the uncertainties, mm (given,
        or estimated as sqrt(sum r^2 / (n - 3)); NaN when n = 3 and not given).
    normal_cov : ndarray (S..., 3, 3)
        Covariance of the unit normal (rad^2; rank 2, orthogonal to the normal).
    unit_normal_cov : ndarray (S..., 3, 3)
        ``normal_cov`` for a noise of 1 mm (the geometry's part, mm^-2), to
        rescale with another noise estimate (e.g. one pooled over all planes).
    offset_std : ndarray (S...)
        Standard uncertainty of the plane's position along its normal at
        ``point``, mm (uncorrelated with the normal at the centroid).
    oriented : bool
        True when the normal sign came from probe vectors or inside points.
    xyz : ndarray (S..., n, 3)
        The points fitted (as given; ball centres when uncompensated).
    probe_radius : float
        Offset applied along ``-normal`` (0 for compensated points), mm.
    """

    point: np.ndarray
    normal: np.ndarray
    residuals: np.ndarray
    flatness: np.ndarray
    rms: np.ndarray
    n_points: int
    sigma: np.ndarray
    normal_cov: np.ndarray
    unit_normal_cov: np.ndarray
    offset_std: np.ndarray
    oriented: bool
    xyz: np.ndarray
    probe_radius: float = 0.0

    #: Fields holding one entry per plane of a stack (the others are shared).
    STACKED = ("point", "normal", "residuals", "flatness", "rms", "sigma", "normal_cov",
               "unit_normal_cov", "offset_std", "xyz")

    def take(self, index):
        """Plane ``index`` of a stack (an int or a tuple for several leading axes)."""
        values = {name: getattr(self, name) for name in self.__dataclass_fields__}
        for name in self.STACKED:
            values[name] = np.asarray(values[name])[index]
        return PlaneFit(**values)

    @property
    def normal_std(self):
        """RMS angular uncertainty of the normal, rad: sqrt(trace(normal_cov))."""
        return np.sqrt(np.trace(self.normal_cov, axis1=-2, axis2=-1))

    @property
    def offset(self):
        """Signed distance of the plane from the origin of {m}: normal . point, mm."""
        return np.einsum("...i,...i->...", self.normal, self.point)

    @cached_property
    def minimum_zone_flatness(self):
        """Minimum-zone (Chebyshev) flatness, mm, computed exactly (see :func:`minimum_zone`).

        NaN for a plane given without points. For a stack, an array of the
        stack's shape (computed plane by plane on first access).
        """
        if self.n_points == 0:
            return np.full(np.shape(self.flatness), np.nan)
        stack = self.xyz.reshape(-1, self.n_points, 3)
        widths = np.array([minimum_zone(p)[0] for p in stack])
        return widths.reshape(np.shape(self.flatness)) if np.ndim(self.flatness) else widths[0]

    @classmethod
    def from_feature(cls, point, normal):
        """A plane the CMM already fitted (point + outward normal), without points.

        Flatness, residuals and uncertainties are unknown (NaN / empty).
        """
        point = np.asarray(point, dtype=float).reshape(3)
        normal = np.asarray(normal, dtype=float).reshape(3)
        if not (np.all(np.isfinite(point)) and np.all(np.isfinite(normal))):
            raise InputError("the fitted plane's point or normal is not finite")
        length = np.linalg.norm(normal)
        if length < 1e-12:
            raise InputError("the fitted plane's normal is a zero vector")
        nan = np.float64(np.nan)
        unknown = np.full((3, 3), np.nan)
        return cls(point=point, normal=normal / length, residuals=np.zeros(0), flatness=nan,
                   rms=nan, n_points=0, sigma=nan, normal_cov=unknown, unit_normal_cov=unknown,
                   offset_std=nan, oriented=True, xyz=np.zeros((0, 3)))


def fit_plane(xyz, ijk=None, probe_radius=0.0, compensated=True, inside=None, sigma=None):
    """Fit one plane to probe points.

    Parameters
    ----------
    xyz : array (n, 3)
        Points in {m}, mm, n >= 3, not collinear.
    ijk : array (n, 3), optional
        Probe vectors / outward normals of the points; they set the normal sign.
    probe_radius : float
        Probe ball radius, mm, used when ``compensated`` is False.
    compensated : bool
        False when ``xyz`` are ball centres (then the plane is moved by
        ``-probe_radius`` along the outward normal).
    inside : array (m, 3), optional
        Points known to lie in the material behind the plane (normal sign
        fallback when ``ijk`` is None).
    sigma : float, optional
        Probe noise standard deviation, mm; estimated from the residuals if None.

    Returns
    -------
    PlaneFit
        Unstacked (``point`` (3,), ``normal`` (3,), ...).

    Raises
    ------
    InputError
        Fewer than 3 points, non-finite values, a point given twice, collinear
        or coincident points, or uncompensated points whose outward side is unknown.
    """
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim != 2 or xyz.shape[-1] != 3:
        raise InputError(f"points must be an (n, 3) array, got shape {xyz.shape}")
    fit = fit_planes(xyz[None], None if ijk is None else np.asarray(ijk, dtype=float)[None],
                     probe_radius=probe_radius, compensated=compensated,
                     inside=None if inside is None else np.asarray(inside, dtype=float)[None],
                     sigma=sigma)
    return fit.take(0)


class PointSetError(InputError):
    """Bad points of one plane of a stack; ``index`` is the plane's index, ``point`` the point's."""

    def __init__(self, message, index, point=None):
        super().__init__(message)
        self.index = index
        self.point = point


def fit_planes(xyz, ijk=None, probe_radius=0.0, compensated=True, inside=None, sigma=None):
    """Fit a stack of planes at once (vectorised).

    Parameters
    ----------
    xyz : array (S..., n, 3)
        ``n`` points per plane in {m}, mm.
    ijk : array (S..., n, 3), optional
        Probe vectors, as in :func:`fit_plane`.
    probe_radius, compensated, sigma
        As in :func:`fit_plane` (one value for the whole stack).
    inside : array (S..., m, 3), optional
        Points behind each plane, as in :func:`fit_plane`.

    Returns
    -------
    PlaneFit
        Stacked: ``point`` (S..., 3), ``normal`` (S..., 3), ``residuals`` (S..., n), ...

    Raises
    ------
    PointSetError
        (an :class:`InputError`) naming the flat index of the first bad plane
        and, where it applies, the point.
    """
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim < 2 or xyz.shape[-1] != 3:
        raise InputError(f"points must be an (..., n, 3) array, got shape {xyz.shape}")
    n = xyz.shape[-2]
    lead = xyz.shape[:-2]
    flat = xyz.reshape((-1, n, 3))
    _check_points(flat)

    centroid = flat.mean(axis=1)
    centred = flat - centroid[:, None, :]
    # SVD of the points themselves (not an eigen-decomposition of their scatter
    # matrix, which squares the condition): the normal stays exact to round-off
    # for long, thin patches.
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    extent = s[:, 0] / np.sqrt(n)
    line_rms = s[:, 1] / np.sqrt(n)
    bad = (line_rms < COLLINEAR_ABSOLUTE) | (line_rms < COLLINEAR_RELATIVE * extent)
    if np.any(bad):
        k = int(np.argmax(bad))
        if extent[k] < COLLINEAR_ABSOLUTE:
            raise PointSetError(f"the {n} points coincide: they define no plane", k)
        raise PointSetError(f"the {n} points are collinear (RMS distance from their line "
                            f"{line_rms[k]:.3g} mm over an extent of {extent[k]:.3g} mm): "
                            "they define no plane", k)
    normal = vt[:, 2, :].copy()

    oriented = True
    if ijk is not None:
        ijk = np.asarray(ijk, dtype=float).reshape((-1, n, 3))
        if not np.all(np.isfinite(ijk)):
            k, p = np.argwhere(~np.isfinite(ijk).all(axis=2))[0]
            raise PointSetError("probe vector i,j,k is not finite", int(k), int(p))
        total = ijk.sum(axis=1)
        direction = np.einsum("kj,kj->k", normal, total)
        sideways = np.abs(direction) <= 1e-9 * np.linalg.norm(total, axis=1)
        if np.any(sideways):
            raise PointSetError("the probe vectors lie in the plane (or cancel): they do not "
                                "tell its outward side", int(np.argmax(sideways)))
        sign = np.sign(direction)
    elif inside is not None:
        inside = np.asarray(inside, dtype=float).reshape((flat.shape[0], -1, 3))
        # Material side: the inside points are behind the plane (negative distance).
        depth = np.einsum("kj,kmj->km", normal, inside - centroid[:, None, :]).mean(axis=1)
        sign = np.where(depth > 0, -1.0, 1.0)
        if np.any(depth == 0):
            raise PointSetError("the inside reference points lie on the plane: its outward "
                                "side is unknown", int(np.argmax(depth == 0)))
    else:
        # Deterministic fallback: the component of largest magnitude positive.
        big = np.take_along_axis(normal, np.argmax(np.abs(normal), axis=1)[:, None], 1)[:, 0]
        sign = np.sign(big)
        oriented = False
    normal *= sign[:, None]

    radius = 0.0 if compensated else float(probe_radius)
    if radius and not oriented:
        raise InputError("uncompensated probe points need probe vectors i,j,k (or the other "
                         "planes) to know on which side the probe ball was")
    residuals = np.einsum("kni,ki->kn", centred, normal)
    point = centroid - radius * normal
    flatness = residuals.max(axis=1) - residuals.min(axis=1)
    rms = np.sqrt(np.mean(residuals ** 2, axis=1))

    if sigma is None:
        dof = n - 3
        with np.errstate(invalid="ignore", divide="ignore"):
            noise = np.sqrt(np.sum(residuals ** 2, axis=1) / dof) if dof > 0 else \
                np.full(flat.shape[0], np.nan)
    else:
        noise = np.full(flat.shape[0], float(sigma))
    # First-order propagation of noise sigma along the normal: the normal tilts
    # toward in-plane direction e_k with variance sigma^2 lambda_k / (lambda_k - lambda_3)^2,
    # lambda = squared singular values (perturbation of the smallest eigenvector).
    lam = s ** 2
    with np.errstate(divide="ignore"):
        weight = lam[:, :2] / (lam[:, :2] - lam[:, 2:3]) ** 2
    e1, e2 = vt[:, 0], vt[:, 1]
    unit_cov = (weight[:, 0, None, None] * e1[:, :, None] * e1[:, None, :]
                + weight[:, 1, None, None] * e2[:, :, None] * e2[:, None, :])
    normal_cov = noise[:, None, None] ** 2 * unit_cov
    offset_std = noise / np.sqrt(n)

    return PlaneFit(point=point.reshape(lead + (3,)), normal=normal.reshape(lead + (3,)),
                    residuals=residuals.reshape(lead + (n,)), flatness=flatness.reshape(lead),
                    rms=rms.reshape(lead), n_points=n, sigma=noise.reshape(lead),
                    normal_cov=normal_cov.reshape(lead + (3, 3)),
                    unit_normal_cov=unit_cov.reshape(lead + (3, 3)),
                    offset_std=offset_std.reshape(lead), oriented=oriented, xyz=xyz,
                    probe_radius=radius)


def _check_points(flat):
    """Raise :class:`PointSetError` for too few, non-finite or repeated points (K, n, 3)."""
    n = flat.shape[1]
    if n < 3:
        raise PointSetError(f"a plane needs at least 3 points, got {n}", 0)
    finite = np.isfinite(flat).all(axis=2)
    if not finite.all():
        k, p = np.argwhere(~finite)[0]
        raise PointSetError("point coordinates are not finite (NaN or inf)", int(k), int(p))
    if n <= 64:
        # Squared distances of every pair, in chunks of planes to bound the memory.
        first, second = np.triu_indices(n, 1)
        step = max(1, 2_000_000 // len(first))
        for start in range(0, len(flat), step):
            block = flat[start:start + step]
            diff = block[:, first] - block[:, second]
            same = np.einsum("kpi,kpi->kp", diff, diff) < DUPLICATE_TOLERANCE ** 2
            if same.any():
                k, pair = np.argwhere(same)[0]
                a, b = first[pair], second[pair]
                raise PointSetError(f"point {b + 1} repeats point {a + 1} (given twice)",
                                    start + int(k), int(b))
    else:
        for k, pts in enumerate(flat):
            pairs = cKDTree(pts).query_pairs(DUPLICATE_TOLERANCE, output_type="ndarray")
            if len(pairs):
                a, b = np.sort(pairs[np.argmin(pairs.max(axis=1))])
                raise PointSetError(f"point {b + 1} repeats point {a + 1} (given twice)",
                                    k, int(b))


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
