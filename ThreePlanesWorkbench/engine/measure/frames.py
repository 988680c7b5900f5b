"""The platform frame from three planes (paper eqn 5): its geometry checked.

SPEC.md section 1: origin = the common point of the planes alpha, beta, gamma;
X = direction of n_beta x n_alpha; Z = n_alpha; Y = Z x X. The normals are
outward unit normals in the CMM frame {m}; the planes need not be
perpendicular nor physically touch. ``mTp`` maps {p} coordinates to {m}.
Degenerate triples (planes nearly parallel, normals nearly coplanar) are
refused, ill-conditioned ones warned of. Every pose of a campaign:
``campaign_frames``; relative poses: ``poses``.
"""

import numpy as np

from ThreePlanesWorkbench.engine.measure.rotations import make_transform
from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError

#: Two planes at less than this angle (deg) are too close to parallel to intersect reliably.
MIN_PLANE_ANGLE_DEG = 1.0
#: gamma's normal less than this (deg) out of the plane of n_alpha, n_beta: the
#: three normals are (nearly) coplanar and the planes meet in no single point.
MIN_OUT_OF_PLANE_DEG = 1.0
#: Warn when the normals matrix's condition number exceeds this: the origin's
#: error is then up to that many times the planes' position errors (1 for an
#: orthogonal corner).
NORMALS_CONDITION_WARNING = 10.0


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
                f"{name(k)}: planes {p} and {q} are nearly parallel ({angles_text(geo, k)}; "
                f"at least {MIN_PLANE_ANGLE_DEG:g} deg needed)", k)
    bad = np.atleast_1d(geo["out_of_plane"] < MIN_OUT_OF_PLANE_DEG)
    if bad.any():
        k = int(np.argmax(bad))
        raise DegenerateFrameError(
            f"{name(k)}: the three normals are nearly coplanar, so the planes have no single "
            f"common point ({angles_text(geo, k)}; at least {MIN_OUT_OF_PLANE_DEG:g} deg "
            "needed)", k)
    if warn_condition:
        poor = np.atleast_1d(geo["condition"] > NORMALS_CONDITION_WARNING)
        if poor.any():
            k = int(np.argmax(poor))
            more = f" and {int(poor.sum()) - 1} more" if poor.sum() > 1 else ""
            diagnostics.warn(f"{name(k)}{more}: the plane geometry amplifies probe noise "
                             f"(condition number {float(np.atleast_1d(geo['condition'])[k]):.1f} > "
                             f"{NORMALS_CONDITION_WARNING:g}; {angles_text(geo, k)})")
    return geo


def angles_text(geo, k):
    """The angles of triple ``k`` of a :func:`frame_geometry` dict, as message text."""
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
