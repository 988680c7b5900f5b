"""The twin's own kinematics: the pose at which the true links close, the motors for a pose.

Independence: the pose for motor displacements ``h`` comes from scipy's
``least_squares`` on the link length equations (:func:`solve_pose`; all poses
at once by Newton's method, :func:`solve_poses`), pose as translation +
rotation vector with a numerical Jacobian, and the motors for a pose from
eqn 9 in closed form (:func:`closed_form_motors`). Neither uses
``engine/robot/kinematics.py``, so an error in the estimators' kinematics
cannot hide in both. mm; poses bTp in the base frame {b}.
"""

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.rotations import make_transform, pose_to_matrix

#: Residual (mm) above which the twin's own pose solver is said to have failed.
SOLVE_TOLERANCE_MM = 1e-10


def solve_pose(truth, h, T0=None):
    """The pose bTp (4, 4) at which the links of ``truth`` close for displacements ``h`` (6,).

    Solves ``|R P_i + t - h_i u_i - B_i| - l_i = 0`` with scipy's
    ``least_squares`` (translation + rotation vector, 2-point numerical
    Jacobian) from ``T0`` (default home). Raises ``RuntimeError`` if the
    links do not close within :data:`SOLVE_TOLERANCE_MM`.
    """
    h = np.asarray(h, dtype=float)
    carriage = truth.B + h[:, None] * truth.u

    def residual(x):
        R = Rotation.from_rotvec(x[3:]).as_matrix()
        return np.linalg.norm(truth.P @ R.T + x[:3] - carriage, axis=1) - truth.l

    x0 = np.zeros(6) if T0 is None else _pose_coordinates(np.asarray(T0, dtype=float))
    sol = least_squares(residual, x0, xtol=1e-15, ftol=1e-15, gtol=1e-15, method="lm")
    worst = np.max(np.abs(residual(sol.x)))
    if not worst < SOLVE_TOLERANCE_MM:
        raise RuntimeError(f"twin: the links do not close for h = {h.tolist()} "
                           f"(largest residual {worst:.3g} mm)")
    return make_transform(Rotation.from_rotvec(sol.x[3:]).as_matrix(), sol.x[:3])


#: Newton iterations of :func:`solve_poses` before a pose is left to :func:`solve_pose`.
BATCH_ITERATIONS = 30


def solve_poses(truth, h, T0=None):
    """:func:`solve_pose` of every row of ``h`` (K, 6) -> (K, 4, 4), all at once.

    The same equations and unknowns, solved by Newton's method on all poses
    together with a 2-point numerical Jacobian (one batch of residuals per
    unknown) until the steps stop shrinking (the links then close to rounding);
    a pose that does not close within :data:`SOLVE_TOLERANCE_MM` after
    :data:`BATCH_ITERATIONS` is solved again alone by :func:`solve_pose`.
    """
    h = np.atleast_2d(np.asarray(h, dtype=float))
    carriage = truth.B + h[:, :, None] * truth.u                         # (K, 6, 3)

    def residual(x):
        R = Rotation.from_rotvec(x[:, 3:]).as_matrix()                   # (K, 3, 3)
        joints = np.einsum("kij,lj->kli", R, truth.P) + x[:, None, :3]
        return np.linalg.norm(joints - carriage, axis=2) - truth.l       # (K, 6)

    x = np.zeros((len(h), 6))
    if T0 is not None:
        x[:] = _pose_coordinates(np.asarray(T0, dtype=float))
    r = residual(x)
    for _ in range(BATCH_ITERATIONS):
        # scipy's 2-point step: sqrt(eps) relative, at least sqrt(eps) absolute
        step = np.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(x))
        J = np.empty((len(h), 6, 6))
        for j in range(6):
            shifted = x.copy()
            shifted[:, j] += step[:, j]
            J[:, :, j] = (residual(shifted) - r) / step[:, j, None]
        try:
            dx = np.linalg.solve(J, -r[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            break
        x_new = x + dx
        r_new = residual(x_new)
        better = np.max(np.abs(r_new), axis=1) < np.max(np.abs(r), axis=1)
        if not np.any(better):
            break
        x[better], r[better] = x_new[better], r_new[better]
    T = np.tile(np.eye(4), (len(h), 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(x[:, 3:]).as_matrix()
    T[:, :3, 3] = x[:, :3]
    for k in np.flatnonzero(~(np.max(np.abs(r), axis=1) < SOLVE_TOLERANCE_MM)):
        T[k] = solve_pose(truth, h[k], T0)
    return T


def _pose_coordinates(T):
    """Translation and rotation vector (6,) of a transform (4, 4)."""
    return np.concatenate([T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_rotvec()])


def closed_form_motors(poses, params):
    """Motor displacements (K, 6) mm that put ``params`` at ``poses``: eqn 9 solved for h
    per link, the root on the home side of each platform joint (SPEC's branch rule);
    NaN where a link cannot reach. ``poses`` are pose vectors (K, 6) (mm, degrees)
    or transforms (K, 4, 4)."""
    T = np.asarray(poses, dtype=float)
    if T.shape[-1] == 6:
        T = pose_to_matrix(T)
    T = T.reshape(-1, 4, 4)
    joints = np.einsum("kab,ib->kia", T[:, :3, :3], params.P) + T[:, None, :3, 3]
    d = joints - params.B                                   # (K, 6, 3)
    along = np.einsum("kia,ia->ki", d, params.u)            # u . d, |u| = 1
    disc = along ** 2 - np.einsum("kia,kia->ki", d, d) + params.l ** 2
    disc = np.where(disc < 0, np.nan, disc)
    side = np.sign(np.einsum("ia,ia->i", params.P - params.B, params.u))
    return along - side * np.sqrt(disc)
