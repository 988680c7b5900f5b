"""Uncertainty of measured poses: the 6x6 covariance of bTp(k) from the probe noise.

First-order (linearised) propagation, analytic at every step:

1. Each fitted plane is perturbed by a tilt ``dn`` of its unit normal
   (covariance ``PlaneFit.unit_normal_cov * sigma^2``) and a shift ``dh`` along
   the normal at its centroid (variance ``sigma^2 / n``), independent of each
   other and of the other planes (planes.py).
2. The frame mTp = (R, o) of a pose moves by a small rotation ``w`` (in {m},
   ``R' = (I + [w]x) R``) and an origin shift ``do``:
   with R = [X Y Z], Z = n_a, X = (n_b x n_a)/|n_b x n_a|, Y = Z x X,
   ``w = -(Y.dn_a) X + (X.dn_a) Y + (Y.(dn_b x n_a + n_b x dn_a)/|n_b x n_a|) Z``
   and, from N o = d (rows n_j . o = n_j . p_j), ``do = N^-1 [dn_j.(p_j - o) + dh_j]``.
3. bTp = inverse(H) mTp(k), H the mean home frame (to first order its
   perturbation is the mean of the home frames' perturbations):
   ``w_b = R_H^T (w_k - w_H)``, ``dt_b = R_H^T (do_k - do_H + (o_k - o_H) x w_H)``.
4. The pose vector's angles move by ``E^-1 w_b`` with
   ``E = [e_z, Rz(phi) e_y, Rz(phi) Ry(theta) e_x]`` (R = Rz Ry Rx; singular at
   theta = +-90 deg).

The noise ``sigma`` (mm, standard deviation of a probe point along the surface
normal) is given, or pooled over all fitted planes' residuals:
``sqrt(sum r^2 / sum (n - 3))``.
"""

import numpy as np

from ThreePlanesWorkbench.engine.measure.poses import mean_transform
from ThreePlanesWorkbench.core.points import PLANE_NAMES
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_rpy

PARAMETERS_PER_PLANE = 4          # dn (3, with a rank-2 covariance) and dh
PARAMETERS_PER_POSE = 3 * PARAMETERS_PER_PLANE


def pooled_sigma(fits):
    """Probe noise estimated from all fitted planes: sqrt(sum r^2 / sum (n - 3)), mm.

    ``fits`` is ``{pose: {label: PlaneFit}}``. NaN when no plane has more than 3 points.
    """
    ss, dof = 0.0, 0
    for planes in fits.values():
        for fit in planes.values():
            if fit.n_points > 3:
                ss += float(np.sum(np.asarray(fit.residuals) ** 2))
                dof += fit.n_points - 3
    return np.sqrt(ss / dof) if dof else np.nan


def plane_parameter_covariance(fit, sigma):
    """Covariance (4, 4) of one plane's perturbation ``[dn (3), dh]`` for probe noise sigma (mm)."""
    cov = np.zeros((4, 4))
    if fit.n_points == 0:
        return np.full((4, 4), np.nan)
    cov[:3, :3] = np.asarray(fit.unit_normal_cov) * sigma ** 2
    cov[3, 3] = sigma ** 2 / fit.n_points
    return cov


def frame_jacobian(fit_a, fit_b, fit_g, mTp):
    """d[w (3, rad), do (3, mm)] / d[dn_a, dh_a, dn_b, dh_b, dn_g, dh_g]: a (6, 12) matrix.

    ``mTp`` is the frame built from the three planes (``frames.platform_frame``).
    """
    R, o = mTp[:3, :3], mTp[:3, 3]
    X, Y = R[:, 0], R[:, 1]
    n_a, n_b, n_g = fit_a.normal, fit_b.normal, fit_g.normal
    cross_norm = np.linalg.norm(np.cross(n_b, n_a))
    J = np.zeros((6, 12))
    # Rotation, expressed in the frame's axes first: w = R [wx, wy, wz].
    dw_local = np.zeros((3, 12))
    dw_local[0, 0:3] = -Y
    dw_local[1, 0:3] = X
    # Y . (dn_b x n_a) = dn_b . (n_a x Y); Y . (n_b x dn_a) = dn_a . (Y x n_b)
    dw_local[2, 4:7] = np.cross(n_a, Y) / cross_norm
    dw_local[2, 0:3] = np.cross(Y, n_b) / cross_norm
    J[:3] = R @ dw_local
    # Origin.
    N_inv = np.linalg.inv(np.stack([n_a, n_b, n_g]))
    rows = np.zeros((3, 12))
    for j, fit in enumerate((fit_a, fit_b, fit_g)):
        rows[j, 4 * j:4 * j + 3] = fit.point - o
        rows[j, 4 * j + 3] = 1.0
    J[3:] = N_inv @ rows
    return J


def angle_rate_matrix(angles, degrees=True):
    """E (3, 3) with w = E [dphi, dtheta, dpsi] for R = Rz(phi) Ry(theta) Rx(psi) (w in the fixed frame)."""
    phi, theta = (np.radians(angles[:2]) if degrees else np.asarray(angles[:2], dtype=float))
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[0.0, -s, c * np.cos(theta)],
                     [0.0, c, s * np.cos(theta)],
                     [1.0, 0.0, -np.sin(theta)]])


def pose_covariances(fits, frames, is_home, sigma=None, degrees=True, absolute=False):
    """Covariance (K, 6, 6) of the pose vectors x, y, z, phi, theta, psi of every pose.

    Parameters
    ----------
    fits : dict
        ``{pose: {"alpha"|"beta"|"gamma": PlaneFit}}`` (``campaign_planes.measured_planes``).
    frames : dict
        ``{pose: mTp (4, 4)}`` built from those fits (``campaign_frames.frames_from_fits``).
    is_home : array (K,) of bool
        Home measurements, in the order of ``frames``.
    sigma : float, optional
        Probe noise (mm); pooled from the residuals (:func:`pooled_sigma`) if None.
    degrees : bool
        Angles' variances in deg^2 (mm*deg covariances) instead of rad^2.
    absolute : bool
        Covariance of mTp(k) (the frame in {m}) instead of bTp(k).

    Returns
    -------
    ndarray (K, 6, 6)
        Rows/columns x, y, z (mm), phi, theta, psi (deg or rad). NaN when the
        noise is unknown (no plane with more than 3 points and no ``sigma``).
    """
    poses = list(frames)
    is_home = np.asarray(is_home, dtype=bool)
    if sigma is None:
        sigma = pooled_sigma(fits)
    # Per pose: Jacobian of (w, do) in {m} and the 12x12 covariance of its planes.
    jac, cov = [], []
    for pose in poses:
        planes = [fits[pose][name] for name in PLANE_NAMES]
        jac.append(frame_jacobian(*planes, frames[pose]))
        block = np.zeros((12, 12))
        for j, fit in enumerate(planes):
            block[4 * j:4 * j + 4, 4 * j:4 * j + 4] = plane_parameter_covariance(fit, sigma)
        cov.append(block)
    homes = np.flatnonzero(is_home)
    T = np.stack([frames[p] for p in poses])
    if absolute:
        H = np.eye(4)
    else:
        H = mean_transform(T[homes])
    R_H, o_H = H[:3, :3], H[:3, 3]
    out = np.zeros((len(poses), 6, 6))
    for k in range(len(poses)):
        # Sensitivity of the pose's [w_b, dt_b] to each involved pose's (w, do).
        involved = {k: np.eye(6)}
        if not absolute:
            shift = T[k, :3, 3] - o_H
            for h in homes:
                D = np.zeros((6, 6))
                D[:3, :3] = -np.eye(3) / len(homes)
                D[3:, 3:] = -np.eye(3) / len(homes)
                D[3:, :3] = _skew(shift) / len(homes)   # (o_k - o_H) x w_H
                involved[h] = involved.get(h, np.zeros((6, 6))) + D
        rotate = np.zeros((6, 6))
        rotate[:3, :3] = R_H.T
        rotate[3:, 3:] = R_H.T
        pose_cov = np.zeros((6, 6))
        for j, D in involved.items():
            A = rotate @ D @ jac[j]
            pose_cov += A @ cov[j] @ A.T
        # Reorder to (translation, angles) and map w_b to angle rates.
        R_k = R_H.T @ T[k, :3, :3]
        E_inv = np.linalg.inv(angle_rate_matrix(matrix_to_rpy(R_k, degrees=False), False))
        M = np.zeros((6, 6))
        M[:3, 3:] = np.eye(3)
        M[3:, :3] = E_inv * (np.degrees(1.0) if degrees else 1.0)
        out[k] = M @ pose_cov @ M.T
    return out


def _skew(v):
    """[v]x with [v]x w = v x w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def pose_standard_uncertainties(covariances):
    """Standard uncertainties (K, 6) from covariances (K, 6, 6): the square roots of the diagonals."""
    return np.sqrt(np.diagonal(covariances, axis1=-2, axis2=-1))
