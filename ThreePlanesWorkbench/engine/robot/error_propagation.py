"""Pose errors predicted from a parameter covariance: the pose sensitivity at fixed motor
displacements, and the covariance propagated through it to the poses.

A pose commanded with identified parameters p_hat misses by G (p_hat - p) to
first order, G the pose sensitivity (:func:`pose_sensitivity`: d(twist)/d(60
parameters) at fixed displacements; rows dt mm then w rad, the twist of
:mod:`kinematics`). With the parameters' covariance C the RMS over poses of
the position (mm) and of the orientation (rad, the small rotation vector;
for these small errors it matches the RPY differences of :mod:`verification`)
error is :func:`predicted_pose_error`. The planner predicts a plan so
(``engine/plan/planning.py``, C from the design's information matrix by
:func:`pseudo_inverse_covariance`), and a calibration its error at new poses
(``engine/calibrate/accuracy_prediction.py``, C from the fit).
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.engine.robot import kinematics


def pseudo_inverse_covariance(M, rtol=1e-10):
    """Covariance M^+ restricted to the directions M determines (column-scaled eigen cut).

    Directions whose (scaled) eigenvalue is below ``rtol`` times the largest
    carry no information; they are gauge freedoms when the pose sensitivity
    is blind to them too, and are left out rather than blown up.
    Returns ``(C (n, n), rank)``.
    """
    M = np.asarray(M, dtype=float)
    d = np.sqrt(np.diag(M))
    d[d == 0] = 1.0
    S = M / np.outer(d, d)
    w, V = np.linalg.eigh(S)
    keep = w > rtol * w[-1]
    C = (V[:, keep] / w[keep]) @ V[:, keep].T
    return C / np.outer(d, d), int(np.count_nonzero(keep))


@dataclass
class PoseErrorPrediction:
    """Predicted RMS pose error over held-out poses (first-order, from the covariance)."""

    position_rms_mm: float      # mm, sqrt(mean over poses of E|dt|^2 / 3), per axis
    orientation_rms_rad: float  # rad, sqrt(mean over poses of E|w|^2 / 3), per axis
    per_axis: np.ndarray     # (6,) RMS of dt_x, dt_y, dt_z (mm) and w_x, w_y, w_z (rad)


def predicted_pose_error(covariance, sensitivities):
    """Propagate a parameter covariance (n, n) through pose sensitivities (J, 6, n).

    ``sensitivities[j]`` is d(twist)/d(parameters) of held-out pose j at
    fixed motor displacements: rows dt (mm) then w (rad), the twist
    convention of :mod:`kinematics`.
    """
    G = np.asarray(sensitivities, dtype=float)
    var = np.einsum("jan,nm,jam->ja", G, covariance, G)   # diag(G C G^T) per pose
    per_axis = np.sqrt(np.mean(np.maximum(var, 0.0), axis=0))
    return PoseErrorPrediction(float(np.sqrt(np.mean(per_axis[:3] ** 2))),
                               float(np.sqrt(np.mean(per_axis[3:] ** 2))), per_axis)


def pose_sensitivity(params, T, h):
    """d(twist)/d(60 parameters) (..., 6, 60) of the pose reached at fixed displacements h.

    Implicit differentiation of the link closure r(p, T, h) = 0 at fixed h:
    Jx d(twist) + (dr/dp) dp = 0, with Jx = -diag(jh) (dh/dx) and jh = dr/dh
    = -e.u (e the unit link direction), so d(twist)/dp = (dx/dh) diag(1/jh)
    (dr/dp). Rows dt (mm) then w (rad) (the twist of :mod:`kinematics`);
    columns the parameter vector of :meth:`RobotParameters.to_vector`.
    """
    T = np.asarray(T, dtype=float)
    h = np.asarray(h, dtype=float)
    v = kinematics.link_vectors(params, T, h)
    e = v / np.linalg.norm(v, axis=-1)[..., None]
    jh = -np.einsum("...ij,ij->...i", e, params.u)
    dr_dp = kinematics.link_parameter_derivatives(params, T, h)        # (..., 6, 10)
    blocks = kinematics.kinematic_jacobian(params, T, h) / jh[..., None, :]  # (..., 6, 6)
    # Link i's residual depends on link i's ten parameters only: column block i.
    G = blocks[..., :, :, None] * dr_dp[..., None, :, :]               # (..., 6, 6, 10)
    return G.reshape(T.shape[:-2] + (6, 60))
