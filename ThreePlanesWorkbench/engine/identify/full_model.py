"""The full method's model: the residual of every probe point on its plane and the
residuals' analytic Jacobian in the 57 unknowns (:mod:`.unknowns`).

Model. A probe point ``x`` (mm, in {m}) touched on plane k at pose j lies on
the plane:

    r = n_k . pTb(j) . bTm . x  - offset = 0,

with

- ``n_k`` the plane's outward unit normal in {p} (:func:`.unknowns.plane_normals`
  of the three plane angles);
- ``bTp(j)`` the forward kinematics of the robot's parameters at the
  pose's motor displacements ``h_j`` (``engine/robot/kinematics.py``, batched
  Newton, warm-started from the previous iteration);
- ``mTb`` the unknown CMM-to-base transform;
- ``offset`` the probe radius for uncompensated ball centres, else 0.

Jacobian. Analytic, by implicit differentiation through the forward
kinematics: with the link closures g(T, p) = 0 and the twist convention of
``kinematics.py`` (``(dt, w)`` in {b}, left-multiplied), the pose moves by
``d(twist)/dp = -(dg/d twist)^-1 dg/dp``; ``dg/dp`` is block diagonal (a
link's closure depends on its own eight unknowns only), which the assembly
uses. The Jacobian is m x 57 with m the number of points.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.identify.unknowns import (FRAME_UNKNOWNS, ROBOT_UNKNOWNS,
                                                           UNKNOWNS, plane_normals,
                                                           robot_from_unknowns, unknown_labels)
from ThreePlanesWorkbench.engine.robot import kinematics


#: Points per block of :func:`through_poses`: the block's gathered pose matrices
#: (block x 6 x columns) stay in the cache instead of one (m, 6, 48) array.
POINT_BLOCK = 1024


def through_poses(A, D, pose):
    """Rows ``A[i] @ D[pose[i]]`` (m, c): per point, its twist row ``A`` (m, 6) times its
    pose's derivative ``D`` (K, 6, c), in blocks of :data:`POINT_BLOCK` points (linear
    in m, the same numbers as one einsum over all points)."""
    out = np.empty((len(A), D.shape[2]))
    for start in range(0, len(A), POINT_BLOCK):
        block = slice(start, start + POINT_BLOCK)
        np.einsum("ma,mac->mc", A[block], D[pose[block]], out=out[block])
    return out


class FullModel:
    """Residuals and analytic Jacobian of the full method for fixed data.

    ``h`` (K, 6) motor displacements; ``data`` a :class:`.point_data.PointData`;
    ``dominant``, ``free``, ``signs`` the track parametrisation;
    ``stroke`` carried into the parameters.
    """

    def __init__(self, h, data, dominant, free, signs, stroke=None):
        self.h = np.asarray(h, dtype=float)
        self.data = data
        self.dominant, self.free, self.signs = dominant, free, signs
        self.stroke = stroke

    def params(self, x):
        return robot_from_unknowns(x, self.dominant, self.free, self.signs, self.stroke)

    def poses(self, x, T0=None):
        """bTp (K, 4, 4) of every pose by the forward kinematics (warm start ``T0``)."""
        return kinematics.forward_kinematics(self.params(x), self.h, T0=T0, tol=1e-12)

    def evaluate(self, x, mTb, T, jacobian=True):
        """Residuals (m,) mm and, with ``jacobian``, the Jacobian (m, 57) at poses ``T``.

        ``T`` must be the forward kinematics of ``x`` (see :meth:`poses`).
        Columns: the robot unknowns, the CMM frame ``(dt, w)``, the plane angles.
        """
        d = self.data
        _, dn = plane_normals(x[ROBOT_UNKNOWNS + FRAME_UNKNOWNS:UNKNOWNS])
        y, R, Rn, q = self._point_geometry(x, mTb, T)
        r = np.einsum("ma,ma->m", Rn, q) - d.offset
        if not jacobian:
            return r
        J = np.zeros((len(r), UNKNOWNS))
        A = self._twist_rows(Rn, q)
        J[:, :ROBOT_UNKNOWNS] = through_poses(A, self.pose_derivatives(x, T), d.pose)
        # CMM frame moved by (dt, w) in {b}: y -> y - dt - w x y.
        c = ROBOT_UNKNOWNS
        J[:, c:c + 3] = -Rn
        J[:, c + 3:c + 6] = -np.cross(y, Rn)
        # Plane angles: only the points of that plane depend on them.
        c += FRAME_UNKNOWNS
        for column, (plane, derivative) in enumerate(((1, dn[0]), (2, dn[1]), (2, dn[2]))):
            on = d.plane == plane
            J[on, c + column] = np.einsum("ma,ma->m", R[on] @ derivative, q[on])
        return r, J

    def _point_geometry(self, x, mTb, T):
        """Per point, in {b}: the point ``y`` (m, 3), its pose's rotation ``R`` (m, 3, 3),
        its plane's normal ``Rn`` (m, 3) and ``q = y - t`` (m, 3), mm."""
        d = self.data
        n, _ = plane_normals(x[ROBOT_UNKNOWNS + FRAME_UNKNOWNS:UNKNOWNS])
        bTm = np.linalg.inv(mTb)
        y = d.x @ bTm[:3, :3].T + bTm[:3, 3]
        R, t = T[d.pose, :3, :3], T[d.pose, :3, 3]
        Rn = np.einsum("mab,mb->ma", R, n[d.plane])
        return y, R, Rn, y - t

    @staticmethod
    def _twist_rows(Rn, q):
        """d r / d(pose twist) (m, 6) of each point: dt -> -Rn, w -> Rn x (y - t)."""
        return np.concatenate([-Rn, np.cross(Rn, q)], axis=1)

    def _closures(self, params, T):
        """Link directions e (K, 6, 3) (unit, from the track joint to the platform
        joint) and M = (dg/d twist)^-1 (K, 6 twist, 6 links) at poses T."""
        R, t = T[:, :3, :3], T[:, :3, 3]
        rho = np.einsum("kab,ib->kia", R, params.P)               # R P_i, (K, 6, 3)
        v = rho + t[:, None, :] - params.B - self.h[:, :, None] * params.u
        e = v / np.linalg.norm(v, axis=-1, keepdims=True)
        Jx = np.concatenate([e, np.cross(rho, e)], axis=-1)       # dg/d twist (K, 6, 6)
        return e, np.linalg.inv(Jx)

    def motor_scale_jacobian(self, x, mTb, T):
        """d r / d s (m, 6): residuals against a scale error s_i of each motor's
        displacements (the motor really moves (1 + s_i) h_i), at s = 0.

        Not an unknown of the geometric model (SPEC's 60 parameters); used to
        test whether the data show one (:func:`.motor_scale.motor_scale_test`).
        Link i's closure g_i = |v_i| - l_i has dg_i/dh_i = -e_i . u_i, so the
        pose moves by d twist/d s_i = M[:, :, i] (e_i . u_i) h_i.
        """
        params = self.params(x)
        e, M = self._closures(params, T)
        along = np.einsum("kia,ia->ki", e, params.u) * self.h            # (K, 6)
        D = M * along[:, None, :]                                        # (K, 6 twist, 6)
        _, _, Rn, q = self._point_geometry(x, mTb, T)
        return through_poses(self._twist_rows(Rn, q), D, self.data.pose)

    def pose_derivatives(self, x, T):
        """d(twist)/d(robot unknowns) (K, 6, 48) of every pose at fixed h, by implicit
        differentiation of the link closures."""
        params = self.params(x)
        R = T[:, :3, :3]
        e, M = self._closures(params, T)
        # dg_i / d(link i unknowns) with l_i = |P_i - B_i| eliminated.
        c = (params.P - params.B) / params.l[:, None]
        G = np.empty(e.shape[:2] + (8,))
        G[..., 0:3] = np.einsum("kia,kab->kib", e, R) - c
        G[..., 3:6] = c - e
        # u = (free components a, b; dominant m = s sqrt(1 - a^2 - b^2)).
        rows = np.arange(LINKS)
        um = params.u[rows, self.dominant]
        for slot in range(2):
            a = self.free[:, slot]
            du_e = e[:, rows, a] - (params.u[rows, a] / um) * e[:, rows, self.dominant]
            G[..., 6 + slot] = -self.h * du_e
        D = -M[:, :, :, None] * G[:, None, :, :]                   # (K, 6, 6, 8)
        return D.reshape(len(T), 6, ROBOT_UNKNOWNS)


def model_of_points(h, data, dominant, free, signs, stroke, x, extension=None):
    """The model of ``data``'s points at displacements ``h`` (mm), with its unknowns.

    ``dominant``, ``free``, ``signs`` are the tracks' parametrisation
    (:func:`.unknowns.track_parametrisation`), ``x`` the 57 unknowns' start values.
    An ``extension`` (:mod:`.models`) puts its further unknowns after the 57: its model
    replaces :class:`FullModel`, and its start values and names follow. Returns
    ``(model, x, labels)``: ``x`` and ``labels`` with the extension's entries, if any.
    """
    labels = unknown_labels(free)
    if extension is None:
        return FullModel(h, data, dominant, free, signs, stroke), x, labels
    model = extension.model(h, data, dominant, free, signs, stroke)
    return (model, np.concatenate([x, extension.start()]), labels + extension.labels())


__all__ = ["FullModel", "model_of_points", "through_poses"]
