"""Kinematics of the six-track parallel robot (paper eqn 9, SPEC.md section 1).

Model, per link i: ``| bTp . P_i - h_i u_i - B_i | = l_i`` with P_i in the
platform frame {p}, B_i and u_i in the base frame {b}, lengths in mm.

- :func:`inverse_kinematics`: motor displacements ``h (..., 6)`` of poses
  ``T = bTp (..., 4, 4)`` in closed form (the quadratic of eqn 9 per link).
- :func:`forward_kinematics`: poses of displacements by Newton's method with
  the analytic Jacobian, batched over poses.
- :func:`kinematic_jacobian`, :func:`inverse_jacobian`,
  :func:`jacobian_condition`: the 6x6 Jacobians and their conditioning.
- :func:`link_residuals`, :func:`link_parameter_derivatives`: the model's
  residual and its derivatives, for the estimators.
- :func:`within_stroke`, :func:`outside_stroke_text`: displacements against
  the strokes, and the one wording of a displacement outside its stroke.

Twist convention (every Jacobian here): a small motion of the platform is
the 6-vector ``(dt, w)``, ``dt`` the displacement of the platform frame's
origin and ``w`` the small rotation vector (rad), both expressed in the base
frame {b}; the perturbed pose is ``bTp' = [exp([w]x) R, t + dt]``. A point
fixed on the platform at ``bTp.P`` then moves by ``dt + w x (R P)``.

Everything is vectorised over leading axes of ``T`` and ``h``; ``params`` is
one :class:`~ThreePlanesWorkbench.engine.robot.params.RobotParameters`.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS

#: Largest Newton step of forward kinematics, translation (mm) and rotation (rad).
MAX_STEP_MM = 10.0
MAX_STEP_RAD = 0.1


class UnreachablePoseError(ValueError):
    """A pose that no motor displacement reaches: eqn 9 has no real root for a link.

    Attributes
    ----------
    pose_index : int
        Index of the first unreachable pose in the flattened batch (0 for one pose).
    link : int
        1-based number of the first link that cannot reach it.
    unreachable : ndarray of bool, shape (..., 6)
        Every (pose, link) without a real root, same leading shape as the poses.
    shortfall : float
        How far (mm) the first failing link is from reaching: the distance of
        the platform joint to the track line minus the link length.
    """

    def __init__(self, pose_index, link, unreachable, shortfall):
        self.pose_index = int(pose_index)
        self.link = int(link)
        self.unreachable = unreachable
        self.shortfall = float(shortfall)
        count = int(np.count_nonzero(np.any(unreachable.reshape(-1, LINKS), axis=1)))
        more = f" ({count} unreachable poses in all)" if count > 1 else ""
        super().__init__(f"pose {self.pose_index}: link {self.link} cannot reach it: its "
                         f"platform joint is {self.shortfall:.4g} mm farther from the track "
                         f"than the link length{more}")


class ForwardKinematicsError(ValueError):
    """Newton's method did not converge for some motor displacements.

    ``pose_indices`` lists the flattened indices of the poses that failed.
    """

    def __init__(self, pose_indices, residual, iterations):
        self.pose_indices = [int(i) for i in pose_indices]
        shown = ", ".join(str(i) for i in self.pose_indices[:5])
        if len(self.pose_indices) > 5:
            shown += ", ..."
        super().__init__(f"forward kinematics did not converge for pose(s) {shown} after "
                         f"{iterations} iterations (largest link residual {residual:.3g} mm); "
                         f"the displacements may be out of reach or near a singularity")


def _cross(a, b):
    """Cross product over the last axis (np.cross is several times slower for stacks)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _rotation_from_vector(w):
    """Rodrigues: rotation matrices (n, 3, 3) of rotation vectors w (n, 3), rad."""
    theta2 = np.einsum("ni,ni->n", w, w)
    theta = np.sqrt(theta2)
    small = theta2 < 1e-12
    safe = np.where(small, 1.0, theta)
    # sin(t)/t and (1 - cos t)/t^2, with their Taylor series near t = 0.
    a = np.where(small, 1.0 - theta2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    K = np.zeros((len(w), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    return np.eye(3) + a[:, None, None] * K + b[:, None, None] * (K @ K)


def _split(T):
    T = np.asarray(T, dtype=float)
    return T[..., :3, :3], T[..., :3, 3]


def platform_joints(params, T):
    """Platform joints in {b}: ``bTp . P_i``, shape (..., 6, 3), mm."""
    R, t = _split(T)
    return np.einsum("...jk,ik->...ij", R, params.P) + t[..., None, :]


def home_branch(params):
    """The SPEC's IK branch per link: sign (+1/-1) of ``u_i . (P_i - B_i)`` at home.

    At home bTp = I and h = 0, so the carriage-to-joint vector is P_i - B_i.
    A link perpendicular to its track at home (sign 0) is a singular design;
    it is given +1 so that the choice is at least deterministic.
    """
    s = np.sign(np.einsum("ij,ij->i", params.u, params.P - params.B))
    return np.where(s == 0, 1.0, s)


def inverse_kinematics(params, T):
    """Motor displacements ``h (..., 6)`` (mm) that put the platform at ``T = bTp (..., 4, 4)``.

    With ``d = bTp.P_i - B_i``, eqn 9 reads ``|u|^2 h^2 - 2 (u.d) h + |d|^2 - l^2 = 0``.
    Of its two roots, the one kept has ``u.(d - h u)`` of the same sign as at
    home (:func:`home_branch`), i.e. ``h = (u.d - s sqrt(disc)) / |u|^2``.

    Raises :class:`UnreachablePoseError` when a discriminant is negative (or
    not a number: a pose too far away for floating point).
    """
    d = platform_joints(params, T) - params.B
    uu = np.einsum("ij,ij->i", params.u, params.u)
    ud = np.einsum("...ij,ij->...i", d, params.u)
    disc = ud ** 2 - uu * (np.einsum("...ij,...ij->...i", d, d) - params.l ** 2)
    # NaN too: a pose so far off (1e308 mm) that the arithmetic overflows reaches nothing.
    bad = ~(disc >= 0)
    if np.any(bad):
        flat = bad.reshape(-1, LINKS)
        pose = int(np.argmax(np.any(flat, axis=1)))
        link = int(np.argmax(flat[pose]))
        # Distance of the joint to the track line = sqrt(|d|^2 - (u.d)^2/|u|^2).
        d_flat = d.reshape(-1, LINKS, 3)[pose, link]
        off_axis = np.sqrt(max(d_flat @ d_flat - (d_flat @ params.u[link]) ** 2 / uu[link], 0.0))
        raise UnreachablePoseError(pose, link + 1, bad, off_axis - params.l[link])
    return (ud - home_branch(params) * np.sqrt(disc)) / uu


def link_vectors(params, T, h):
    """Carriage-to-platform joint vectors ``bTp.P_i - B_i - h_i u_i`` (..., 6, 3), mm."""
    h = np.asarray(h, dtype=float)
    return platform_joints(params, T) - params.B - h[..., :, None] * params.u


def link_residuals(params, T, h):
    """``|bTp.P_i - B_i - h_i u_i| - l_i`` (..., 6), mm: zero where the model closes."""
    return np.linalg.norm(link_vectors(params, T, h), axis=-1) - params.l


def _constraint_jacobians(params, T, h):
    """Residuals r (..., 6) and their derivatives.

    Returns ``r``, ``Jx (..., 6, 6)`` = dr/d(twist) (rows links, columns
    dt then w, see module docstring), ``jh (..., 6)`` = dr_i/dh_i (the
    h-Jacobian is diagonal), the unit link directions ``e (..., 6, 3)`` and
    the joint offsets ``rho = R P_i (..., 6, 3)``.
    """
    R, t = _split(T)
    rho = np.einsum("...jk,ik->...ij", R, params.P)
    h = np.asarray(h, dtype=float)
    v = rho + t[..., None, :] - params.B - h[..., :, None] * params.u
    length = np.linalg.norm(v, axis=-1)
    e = v / length[..., None]
    Jx = np.concatenate([e, _cross(rho, e)], axis=-1)
    jh = -np.einsum("...ij,ij->...i", e, params.u)
    return length - params.l, Jx, jh, e, rho


def inverse_jacobian(params, T, h=None):
    """``dh/d(twist)`` (..., 6, 6): rows motors, columns ``dt`` (mm) then ``w`` (rad).

    From ``dr = Jx d(twist) + diag(jh) dh = 0``. ``h`` defaults to the IK of ``T``.
    """
    if h is None:
        h = inverse_kinematics(params, T)
    _, Jx, jh, _, _ = _constraint_jacobians(params, T, h)
    return -Jx / jh[..., :, None]


def kinematic_jacobian(params, T, h=None):
    """``d(twist)/dh`` (..., 6, 6): the platform's small motion per mm of each motor.

    Rows ``dt`` (mm/mm) then ``w`` (rad/mm), columns motors 1..6; the inverse
    of :func:`inverse_jacobian`. ``h`` defaults to the IK of ``T``.
    """
    return np.linalg.inv(inverse_jacobian(params, T, h))


def characteristic_length(params):
    """RMS distance (mm) of the platform joints from the platform origin.

    Used to put rotations (rad) and translations (mm) on one scale.
    """
    return float(np.sqrt(np.mean(np.sum(params.P ** 2, axis=1))))


def jacobian_condition(params, T=None, h=None, length=None):
    """Condition number (..., ) of the scaled inverse Jacobian ``dh/d(dt, w L)``.

    Rotations are scaled by ``length`` L (mm; default
    :func:`characteristic_length`), so that a rotation w counts like the
    displacement w L of a joint; 1 is perfectly isotropic, large means close
    to a singularity. ``T`` defaults to home.
    """
    if T is None:
        T = np.eye(4)
    L = characteristic_length(params) if length is None else float(length)
    J = inverse_jacobian(params, T, h).copy()
    J[..., :, 3:] /= L
    return np.linalg.cond(J)


def link_parameter_derivatives(params, T, h):
    """``dr_i / d(params of link i)`` (..., 6, 10), order ``Px Py Pz Bx By Bz ux uy uz l``.

    ``r_i`` is :func:`link_residuals`; a link's residual depends only on its
    own ten parameters, so this is the diagonal block structure of the full
    (..., 6, 60) derivative.
    """
    R, _ = _split(T)
    h = np.asarray(h, dtype=float)
    v = link_vectors(params, T, h)
    e = v / np.linalg.norm(v, axis=-1)[..., None]
    dP = np.einsum("...ij,...jk->...ik", e, R)           # e^T R
    dl = -np.ones(e.shape[:-1] + (1,))
    return np.concatenate([dP, -e, -h[..., :, None] * e, dl], axis=-1)


def _newton(params, h, T, tol, max_iter):
    """Newton iterations in place on ``T (n, 4, 4)`` for ``h (n, 6)``.

    Returns ``(iterations (n,), residual (n,))``; a pose stops as soon as its
    largest |link residual| is below ``tol`` (mm).
    """
    n = len(h)
    iterations = np.zeros(n, dtype=int)
    residual = np.full(n, np.inf)
    active = np.arange(n)
    for it in range(max_iter + 1):
        r, Jx, _, _, _ = _constraint_jacobians(params, T[active], h[active])
        worst = np.max(np.abs(r), axis=-1)
        residual[active] = worst
        keep = ~(worst < tol)  # NaN stays active, and fails below
        active, r, Jx = active[keep], r[keep], Jx[keep]
        if active.size == 0 or it == max_iter:
            break
        try:
            step = np.linalg.solve(Jx, -r[..., None])[..., 0]
        except np.linalg.LinAlgError:
            # A singular pose in the batch: least-squares steps for all of them.
            step = np.einsum("nij,nj->ni", np.linalg.pinv(Jx), -r)
        # Far from the solution a full Newton step can jump to another
        # assembly mode; shorten steps longer than MAX_STEP_MM / MAX_STEP_RAD.
        size = np.maximum(np.linalg.norm(step[:, :3], axis=1) / MAX_STEP_MM,
                          np.linalg.norm(step[:, 3:], axis=1) / MAX_STEP_RAD)
        step /= np.maximum(size, 1.0)[:, None]
        T[active, :3, 3] += step[:, :3]
        T[active, :3, :3] = _rotation_from_vector(step[:, 3:]) @ T[active, :3, :3]
        iterations[active] += 1
    return iterations, residual


def on_home_branch(params, T, h):
    """Boolean (...,): every link on the SPEC's IK branch (:func:`home_branch`) at (T, h)."""
    side = np.sign(np.einsum("...ij,ij->...i", link_vectors(params, T, h), params.u))
    return np.all(side == home_branch(params), axis=-1)


#: Sub-steps of the continuation from home used when plain Newton fails.
CONTINUATION_STEPS = 8


def forward_kinematics(params, h, T0=None, tol=1e-9, max_iter=30, full_output=False):
    """Poses ``bTp (..., 4, 4)`` reached at motor displacements ``h (..., 6)`` (mm).

    Newton's method on the six link residuals with the analytic Jacobian,
    all poses at once; each pose stops when its largest link residual is
    below ``tol`` (mm). ``T0`` is the start (default home, the identity);
    a nearby pose (e.g. the previous solution) saves iterations.

    The solution must be the configuration the SPEC's IK branch describes
    (:func:`on_home_branch`): the robot's own, continuously connected to
    home. A pose that does not converge, or lands on another branch (seen
    only far from home, beyond ~+-30 mm / 20 deg on the default robot), is
    solved again by continuation from home: h is applied in
    :data:`CONTINUATION_STEPS` steps, each warm-started from the last.

    Without ``full_output`` a pose that still fails raises
    :class:`ForwardKinematicsError`. With ``full_output=True`` returns
    ``(T, info)`` instead, where ``info`` has ``iterations`` (..., ) int
    (Newton steps in all), ``residual`` (..., ) max |r| in mm and
    ``converged`` (..., ) bool (residual below ``tol`` and on the home branch).
    """
    h = np.asarray(h, dtype=float)
    shape = h.shape[:-1]
    hf = h.reshape(-1, LINKS)
    n = hf.shape[0]
    if T0 is None:
        T = np.tile(np.eye(4), (n, 1, 1))
    else:
        T = np.broadcast_to(np.asarray(T0, dtype=float), shape + (4, 4)).reshape(n, 4, 4).copy()
    iterations, residual = _newton(params, hf, T, tol, max_iter)
    converged = (residual < tol) & on_home_branch(params, T, hf)
    retry = np.flatnonzero(~converged & np.all(np.isfinite(hf), axis=1))
    if retry.size:
        Tr = np.tile(np.eye(4), (retry.size, 1, 1))
        for fraction in np.arange(1, CONTINUATION_STEPS + 1) / CONTINUATION_STEPS:
            steps, res = _newton(params, hf[retry] * fraction, Tr, tol, max_iter)
            iterations[retry] += steps
        residual[retry] = res
        T[retry] = Tr
        converged[retry] = (res < tol) & on_home_branch(params, Tr, hf[retry])
    if not full_output:
        if not np.all(converged):
            failed = np.flatnonzero(~converged)
            worst = np.nanmax(residual[failed]) if np.any(np.isfinite(residual[failed])) else np.nan
            raise ForwardKinematicsError(failed, worst, max_iter)
        return T.reshape(shape + (4, 4))
    info = {"iterations": iterations.reshape(shape), "residual": residual.reshape(shape),
            "converged": converged.reshape(shape)}
    return T.reshape(shape + (4, 4)), info


def within_stroke(params, h):
    """Boolean (..., 6): each displacement inside its stroke (True when strokes are unknown)."""
    h = np.asarray(h, dtype=float)
    if params.stroke is None:
        return np.ones(h.shape, dtype=bool)
    return (h >= params.stroke[:, 0]) & (h <= params.stroke[:, 1])


def outside_stroke_text(pose, link, h, stroke):
    """The one text of a displacement outside its stroke (``link`` 0-based, ``h`` and
    ``stroke`` (lo, hi) in mm): ``pose 2: h1 = 45 mm is outside its stroke [-40, 40] mm``."""
    return (f"pose {pose}: h{link + 1} = {h:g} mm is outside its stroke "
            f"[{stroke[0]:g}, {stroke[1]:g}] mm")


__all__ = ["UnreachablePoseError", "ForwardKinematicsError", "inverse_kinematics",
           "forward_kinematics", "kinematic_jacobian", "inverse_jacobian",
           "jacobian_condition", "characteristic_length", "link_residuals", "link_vectors",
           "link_parameter_derivatives", "platform_joints", "home_branch", "on_home_branch",
           "within_stroke", "outside_stroke_text"]
