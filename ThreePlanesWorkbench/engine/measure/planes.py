"""Plane fitting from CMM probe points: orthogonal least squares, flatness, uncertainty.

All coordinates are in the CMM frame {m}, mm. A plane is a point on it and its
OUTWARD unit normal (SPEC.md section 1: pointing away from the material, toward
the side the probe comes from).

- Fit: orthogonal (total) least squares. The plane passes through the centroid
  and its normal is the right singular vector of the centred points with the
  smallest singular value; exact for 3 points, best fit for more. Computed
  (vectorised over a stack of planes) as the smallest eigenvector of the centred
  scatter matrix in closed form, polished by one Gauss-Newton step on the
  points, wherever the eigen gap makes that as accurate as the SVD (see
  :func:`_scatter_eigen`); by the SVD itself for the other planes.
- Normal sign: from the probe vectors ``ijk`` when given (the normal points the
  way their sum points); otherwise from ``inside``, points known to lie in the
  material behind the plane (for faces of a convex body, e.g. the three faces
  of a convex corner, the points of the OTHER faces are such points; see
  ``campaign_planes.measured_planes``). With neither, the sign is a deterministic
  convention (largest component positive) and ``PlaneFit.oriented`` is False.
- Probe-radius compensation: uncompensated points are ball centres, one radius
  off the surface on the outward side, so the surface plane is the centre plane
  moved by ``-probe_radius * normal``.
- Flatness: least-squares flatness is max - min of the residuals to the LS
  plane; the minimum-zone flatness (the width of the thinnest slab holding all
  points, the Chebyshev plane of ISO 12781 that CMM software reports) is
  computed exactly by ``minimum_zone.minimum_zone``.
- Uncertainty: standard uncertainties of the normal and offset by first-order
  propagation of independent probe noise along the normal, with the noise
  standard deviation estimated from the residuals (n - 3 degrees of freedom)
  unless given.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from ThreePlanesWorkbench.engine.measure.minimum_zone import minimum_zone
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import COLLINEAR_ABSOLUTE, COLLINEAR_RELATIVE

#: Two points closer than this (mm) are the same point given twice.
DUPLICATE_TOLERANCE = 1e-9
#: The normal comes from the centred scatter matrix in closed form, polished on
#: the points, where lambda_max / (lambda_2 - lambda_1) <= this (then its first
#: estimate is within ~1e-10 rad and the polished normal as accurate as the
#: SVD's; tests/engine/test_planes_fast_path.py), from an SVD of the points elsewhere.
EIGEN_GAP_RATIO = 1e4
#: Stacks of fewer planes than this are all fitted by the SVD: the closed form's
#: fixed cost (a hundred or so vectorised array operations, ~0.3 ms) exceeds
#: LAPACK's ~2 us per plane below about 130 planes (measured).
SMALL_STACK = 128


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

    def unstack(self):
        """The planes of a stack of one leading axis: ``[take(0), take(1), ...]``, made
        together (a campaign has thousands)."""
        shared = {name: getattr(self, name) for name in self.__dataclass_fields__
                  if name not in self.STACKED}
        stacked = [list(np.asarray(getattr(self, name))) for name in self.STACKED]
        return [PlaneFit(**shared, **dict(zip(self.STACKED, plane)))
                for plane in zip(*stacked)]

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
        stack's shape (computed plane by plane on first access). Never more
        than the least-squares ``flatness``: the LS slab is one of the slabs
        holding all points (for coplanar points both are round-off, computed
        along normals that differ in their last bits).
        """
        if self.n_points == 0:
            return np.full(np.shape(self.flatness), np.nan)
        stack = self.xyz.reshape(-1, self.n_points, 3)
        widths = np.array([minimum_zone(p)[0] for p in stack])
        widths = np.minimum(widths, np.reshape(self.flatness, -1))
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
    count = flat.shape[0]
    # Coordinate-major copy (3, n, K): every step below then works on contiguous
    # rows of K planes, several times faster than on the interleaved (K, n, 3) layout.
    soa = np.ascontiguousarray(flat.transpose(2, 1, 0))
    _check_points(flat, soa)

    centroid = soa.mean(axis=1)                              # (3, K)
    centred = soa - centroid[:, None, :]                     # (3, n, K)
    if count >= SMALL_STACK:
        scatter, lam, normal, fast = _scatter_eigen(centred)
        slow = np.flatnonzero(~fast)
    else:
        lam, normal, slow = np.empty((3, count)), np.empty((3, count)), np.arange(count)
    if len(slow):
        # Small stacks, or too small an eigen gap for the scatter matrix (nearly
        # collinear points, very long thin patches): SVD of the centred points,
        # whose normal's round-off is eps * s_1 / (s_2 - s_3) (singular values
        # descending) rather than the scatter matrix's eps * s_1^2 / (s_2^2 - s_3^2).
        _, s, vt = np.linalg.svd(centred[:, :, slow].transpose(2, 1, 0), full_matrices=False)
        lam[:, slow] = (s ** 2)[:, ::-1].T
        normal[:, slow] = vt[:, 2].T
    extent = np.sqrt(np.maximum(lam[2], 0.0) / n)
    line_rms = np.sqrt(np.maximum(lam[1], 0.0) / n)
    bad = (line_rms < COLLINEAR_ABSOLUTE) | (line_rms < COLLINEAR_RELATIVE * extent)
    if np.any(bad):
        k = int(np.argmax(bad))
        if extent[k] < COLLINEAR_ABSOLUTE:
            raise PointSetError(f"the {n} points coincide: they define no plane", k)
        raise PointSetError(f"the {n} points are collinear (RMS distance from their line "
                            f"{line_rms[k]:.3g} mm over an extent of {extent[k]:.3g} mm): "
                            "they define no plane", k)

    oriented = True
    if ijk is not None:
        ijk = np.asarray(ijk, dtype=float).reshape((-1, n, 3))
        if not np.all(np.isfinite(ijk)):
            k, p = np.argwhere(~np.isfinite(ijk).all(axis=2))[0]
            raise PointSetError("probe vector i,j,k is not finite", int(k), int(p))
        total = ijk.sum(axis=1)
        direction = np.einsum("kj,jk->k", total, normal)
        sideways = np.abs(direction) <= 1e-9 * np.linalg.norm(total, axis=1)
        if np.any(sideways):
            raise PointSetError("the probe vectors lie in the plane (or cancel): they do not "
                                "tell its outward side", int(np.argmax(sideways)))
        sign = np.sign(direction)
    elif inside is not None:
        inside = np.asarray(inside, dtype=float).reshape((count, -1, 3))
        # Material side: the inside points are behind the plane (negative distance).
        depth = np.einsum("jk,kmj->km", normal, inside - centroid.T[:, None, :]).mean(axis=1)
        sign = np.where(depth > 0, -1.0, 1.0)
        if np.any(depth == 0):
            raise PointSetError("the inside reference points lie on the plane: its outward "
                                "side is unknown", int(np.argmax(depth == 0)))
    else:
        # Deterministic fallback: the component of largest magnitude positive.
        big = normal[np.argmax(np.abs(normal), axis=0), np.arange(count)]
        sign = np.sign(big)
        oriented = False
    normal *= sign

    radius = 0.0 if compensated else float(probe_radius)
    if radius and not oriented:
        raise InputError("uncompensated probe points need probe vectors i,j,k (or the other "
                         "planes) to know on which side the probe ball was")
    residuals = normal[0] * centred[0] + normal[1] * centred[1] + normal[2] * centred[2]
    point = centroid - radius * normal
    flatness = residuals.max(axis=0) - residuals.min(axis=0)
    squares = np.einsum("nk,nk->k", residuals, residuals)
    rms = np.sqrt(squares / n)

    if sigma is None:
        dof = n - 3
        with np.errstate(invalid="ignore", divide="ignore"):
            noise = np.sqrt(squares / dof) if dof > 0 else np.full(count, np.nan)
    else:
        noise = np.full(count, float(sigma))
    if len(slow) == count:
        unit_cov = _unit_normal_covariance_svd(s, vt)
    else:
        unit_cov = _unit_normal_covariance(scatter, lam, normal)
        if len(slow):
            unit_cov[slow] = _unit_normal_covariance_svd(s, vt)
    normal_cov = noise[:, None, None] ** 2 * unit_cov
    offset_std = noise / np.sqrt(n)

    return PlaneFit(point=np.ascontiguousarray(point.T).reshape(lead + (3,)),
                    normal=np.ascontiguousarray(normal.T).reshape(lead + (3,)),
                    residuals=np.ascontiguousarray(residuals.T).reshape(lead + (n,)),
                    flatness=flatness.reshape(lead), rms=rms.reshape(lead), n_points=n,
                    sigma=noise.reshape(lead), normal_cov=normal_cov.reshape(lead + (3, 3)),
                    unit_normal_cov=unit_cov.reshape(lead + (3, 3)),
                    offset_std=offset_std.reshape(lead), oriented=oriented, xyz=xyz,
                    probe_radius=radius)


def _scatter_eigen(centred):
    """Plane normals from the centred scatter matrices, in closed form (vectorised).

    ``centred`` is (3, n, K): coordinates, points, planes. Returns ``scatter``
    (the six entries xx, yy, zz, xy, yz, xz of S = sum of outer products, each
    (K,)), ``lam`` (3, K) the eigenvalues of S in ascending order, ``normal``
    (3, K) the unit eigenvector of the smallest, and ``fast`` (K,) bool: where
    the eigen gap is large enough, lambda_max / (lambda_2 - lambda_1) <=
    :data:`EIGEN_GAP_RATIO`, for the result to be as accurate as the SVD's.

    Why this is accurate where it is used: for centred points the smallest
    eigenvector of S has a round-off error of about eps * lambda_max /
    (lambda_2 - lambda_1) (a perturbation of S of size eps * lambda_max, over
    the gap to the next eigenvalue); it does not depend on lambda_1, so noise-free
    and nearly flat patches are exact. The eigenvalues come from the
    trigonometric solution of the characteristic cubic (Smith 1961), whose
    smallest root loses accuracy as lambda_1 and lambda_2 approach each other;
    the eigenvector is therefore the largest cross product of two rows of
    S - lambda_1 I (a column of its adjugate, proportional to the eigenvector)
    computed twice, the second time with lambda_1 replaced by the Rayleigh
    quotient |centred . v|^2 of the first estimate v, which is exact to second
    order, and finally polished on the points (:func:`_polish_normal`), which
    brings its round-off down to the SVD's. Rows outside ``fast`` (NaN,
    coincident, collinear, extreme aspect ratios) are left to the caller's SVD.
    """
    x, y, z = centred
    a, b, c = (np.einsum("nk,nk->k", u, u) for u in (x, y, z))
    d, e, f = (np.einsum("nk,nk->k", u, w) for u, w in ((x, y), (y, z), (x, z)))
    q = (a + b + c) / 3.0
    aq, bq, cq = a - q, b - q, c - q
    p = np.sqrt((aq * aq + bq * bq + cq * cq + 2.0 * (d * d + e * e + f * f)) / 6.0)
    det = aq * (bq * cq - e * e) - d * (d * cq - e * f) + f * (d * e - bq * f)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        r = np.clip(det / (2.0 * p ** 3), -1.0, 1.0)
        angle = np.arccos(r) / 3.0
        largest = q + 2.0 * p * np.cos(angle)
        smallest = q + 2.0 * p * np.cos(angle + 2.0 * np.pi / 3.0)
        middle = 3.0 * q - largest - smallest
        fast = (middle - smallest) * EIGEN_GAP_RATIO >= largest
        fast &= largest > 0
        scatter = (a, b, c, d, e, f)
        normal = _eigenvector(scatter, smallest)
        residual = normal[0] * x + normal[1] * y + normal[2] * z
        smallest = np.einsum("nk,nk->k", residual, residual)
        normal = _eigenvector(scatter, smallest)
        normal = _polish_normal(centred, normal)
    return scatter, np.stack([smallest, middle, largest]), normal, fast


def _polish_normal(centred, normal):
    """One Gauss-Newton step of the orthogonal fit from the data, not from S.

    In an orthonormal frame (t, u, normal), the points' heights w = normal . c
    are regressed on their in-plane coordinates: w = alpha t.c + beta u.c; the
    tilted normal - alpha t - beta u is the fit's normal again (the exact one
    is a fixed point: t^T S n = lambda_1 t^T n = 0), with the error of the
    estimate reduced by the factor lambda_1 / lambda_2 (eigenvalues of S
    ascending), and with the round-off of a computation on the points
    themselves, about eps * sqrt(lambda_3 / lambda_2), as small as the SVD's,
    rather than the scatter matrix's eps * lambda_3 / (lambda_2 - lambda_1).
    """
    t, u = _in_plane_basis(normal)
    x, y, z = centred
    w = normal[0] * x + normal[1] * y + normal[2] * z
    along_t = t[0] * x + t[1] * y + t[2] * z
    along_u = u[0] * x + u[1] * y + u[2] * z
    stt, suu, stu, stw, suw = (np.einsum("nk,nk->k", p, q) for p, q in (
        (along_t, along_t), (along_u, along_u), (along_t, along_u), (along_t, w),
        (along_u, w)))
    det = stt * suu - stu * stu
    alpha = (suu * stw - stu * suw) / det
    beta = (stt * suw - stu * stw) / det
    tilted = normal - alpha * np.stack(t) - beta * np.stack(u)
    return tilted / np.sqrt(np.einsum("ik,ik->k", tilted, tilted))


def _in_plane_basis(normal):
    """Two unit vectors (t, u), each a tuple of 3 (K,) arrays, completing ``normal`` (3, K)
    to an orthonormal basis, without branches (Duff et al. 2017, "Building an
    orthonormal basis, revisited")."""
    nx, ny, nz = normal
    sign = np.where(nz >= 0, 1.0, -1.0)
    h = -1.0 / (sign + nz)
    g = nx * ny * h
    return (1.0 + sign * nx * nx * h, sign * g, -sign * nx), (g, sign + ny * ny * h, -ny)


def _eigenvector(scatter, lam):
    """Unit eigenvector (3, K) of the symmetric S (six entries) for its simple eigenvalue ``lam``.

    The cross products of pairs of rows of S - lam I are the columns of its
    adjugate, all proportional to the eigenvector; the largest is the best conditioned.
    """
    a, b, c, d, e, f = scatter
    al, bl, cl = a - lam, b - lam, c - lam
    # Rows (al, d, f), (d, bl, e), (f, e, cl).
    crosses = ((d * e - f * bl, f * d - al * e, al * bl - d * d),
               (d * cl - f * e, f * f - al * cl, al * e - d * f),
               (bl * cl - e * e, e * f - d * cl, d * e - bl * f))
    best = crosses[0]
    size = best[0] ** 2 + best[1] ** 2 + best[2] ** 2
    for other in crosses[1:]:
        other_size = other[0] ** 2 + other[1] ** 2 + other[2] ** 2
        larger = other_size > size
        best = [np.where(larger, o, v) for o, v in zip(other, best)]
        size = np.where(larger, other_size, size)
    return np.stack(best) / np.sqrt(size)


def _unit_normal_covariance(scatter, lam, normal):
    """Covariance (K, 3, 3) of the unit normal for a probe noise of 1 mm (closed form).

    First-order perturbation of the smallest eigenvector: the normal tilts toward
    in-plane eigenvector e_k with variance lambda_k / (lambda_k - lambda_1)^2.
    That is the matrix function F = G^-1 + lambda_1 G^-2 of G = S - lambda_1 I
    restricted to the plane, computed in an in-plane orthonormal basis (t, u)
    as a 2x2 matrix, so that no in-plane eigenvector is needed (they are
    ill-defined for square patches, lambda_2 = lambda_3).
    """
    a, b, c, d, e, f = scatter
    t, u = _in_plane_basis(normal)

    def s_times(v):
        return (a * v[0] + d * v[1] + f * v[2], d * v[0] + b * v[1] + e * v[2],
                f * v[0] + e * v[1] + c * v[2])

    st, su = s_times(t), s_times(u)
    lam1 = lam[0]
    g11 = t[0] * st[0] + t[1] * st[1] + t[2] * st[2] - lam1
    g12 = t[0] * su[0] + t[1] * su[1] + t[2] * su[2]
    g22 = u[0] * su[0] + u[1] * su[1] + u[2] * su[2] - lam1
    out = np.empty((len(a), 3, 3))
    # (Planes the caller fits by SVD may be degenerate here; their rows are replaced.)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        det = g11 * g22 - g12 * g12
        i11, i12, i22 = g22 / det, -g12 / det, g11 / det
        f11 = i11 + lam1 * (i11 * i11 + i12 * i12)
        f12 = i12 + lam1 * i12 * (i11 + i22)
        f22 = i22 + lam1 * (i12 * i12 + i22 * i22)
        for i in range(3):
            for j in range(i, 3):
                out[:, i, j] = out[:, j, i] = (f11 * t[i] * t[j] + f22 * u[i] * u[j]
                                               + f12 * (t[i] * u[j] + u[i] * t[j]))
    return out


def _unit_normal_covariance_svd(s, vt):
    """As :func:`_unit_normal_covariance`, from an SVD of the centred points (K, 3, 3)."""
    lam = s ** 2
    with np.errstate(divide="ignore"):
        weight = lam[:, :2] / (lam[:, :2] - lam[:, 2:3]) ** 2
    e1, e2 = vt[:, 0], vt[:, 1]
    return (weight[:, 0, None, None] * e1[:, :, None] * e1[:, None, :]
            + weight[:, 1, None, None] * e2[:, :, None] * e2[:, None, :])


def _check_points(flat, soa):
    """Raise :class:`PointSetError` for too few, non-finite or repeated points.

    ``flat`` is (K, n, 3), ``soa`` the same points as (3, n, K).
    """
    n = flat.shape[1]
    if n < 3:
        raise PointSetError(f"a plane needs at least 3 points, got {n}", 0)
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.sum(soa)            # finite unless a NaN/inf (or a huge overflowing sum)
    if not np.isfinite(total):
        finite = np.isfinite(flat).all(axis=2)
        if not finite.all():
            k, p = np.argwhere(~finite)[0]
            raise PointSetError("point coordinates are not finite (NaN or inf)", int(k), int(p))
    if n <= 64:
        # Squared distances of every pair, in chunks of planes to bound the memory.
        first, second = np.triu_indices(n, 1)
        step = max(1, 2_000_000 // len(first))
        for start in range(0, flat.shape[0], step):
            block = soa[:, :, start:start + step]
            diff = block[:, first] - block[:, second]         # (3, pairs, planes)
            same = np.einsum("ipk,ipk->kp", diff, diff) < DUPLICATE_TOLERANCE ** 2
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
