"""The statistically efficient identification (``--method full``): all probe points at once.

Model. A probe point ``x`` (mm, in {m}) touched on plane k at pose j lies on
the plane:

    r = n_k . pTb(j) . bTm . x  - offset = 0,

with

- ``n_k`` the plane's outward unit normal in {p}; all three planes pass
  through the origin of {p}, and the frame's definition by the planes
  (SPEC.md section 1) leaves three numbers free: alpha is z = 0
  (``n = (0, 0, 1)``), beta contains the x axis (``n = (0, cos b, sin b)``,
  one angle: its *tilt*), gamma passes through the origin (two angles,
  azimuth and elevation of its normal);
- ``bTp(j)`` the forward kinematics of the robot's parameters at the
  pose's motor displacements ``h_j`` (``engine/robot/kinematics.py``, batched
  Newton, warm-started from the previous iteration);
- ``mTb`` the unknown CMM-to-base transform;
- ``offset`` the probe radius for uncompensated ball centres, else 0.

Unknowns (57): per link P_i (3), B_i (3) and the two smaller components of
u_i (the third from |u_i| = 1, eqn 7, with the sign of the nominal), the link
length being eliminated by the home closure l_i = |P_i - B_i| (SPEC: the base
frame is the platform frame at home, so FK(h = 0) = I exactly); the CMM frame
(six: a small motion ``(dt, w)`` of the base frame in {b},
``mTb' = mTb . [exp(w), dt]``); the three plane angles. The noise of every
point, home included, is treated as noise: no measured pose is taken as
truth.

Jacobian. Analytic, by implicit differentiation through the forward
kinematics: with the link closures g(T, p) = 0 and the twist convention of
``kinematics.py`` (``(dt, w)`` in {b}, left-multiplied), the pose moves by
``d(twist)/dp = -(dg/d twist)^-1 dg/dp``; ``dg/dp`` is block diagonal (a
link's closure depends on its own eight unknowns only), which the assembly
uses. The solver is Levenberg-Marquardt on column-scaled normal equations
(57 unknowns; the Jacobian is m x 57 with m the number of points).

Robustness. After a fit, each residual is standardised by a robust scale
(1.4826 x the median absolute standardised residual) and its leverage
(``r_i / (s sqrt(1 - h_ii))``); points beyond ``reject_sigma`` are dropped
and the fit is repeated from where it stopped, re-admitting points that fit
again, until the set stops changing. The default threshold grows with the
number of points m (:func:`rejection_threshold`, Chauvenet's criterion with a
Bonferroni bound): m P(|z| > t) = :data:`FALSE_REJECTIONS`, never below
:data:`REJECT_SIGMA`, so that clean data lose no genuine point (expected
false rejections <= 0.01 per calibration; a fixed 4 sigma drops 1.5 of the
24,012 points of 2,001 poses) while a mis-touch of 10 um with 1 um noise is
still caught (t is 5.1 sigma at 24,012 points, 5.8 at 1.3 million).
The rejected points are reported with their file and line.

Uncertainty. ``sigma^2 = SSR / (m - n)`` over the points kept (n the rank);
covariance ``sigma^2 (J^T J)^-1``; propagated to the 60-vector (u's third
component and l through their constraints).
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation
from scipy.special import ndtri

from ThreePlanesWorkbench.engine.identify.calibration_result import CalibrationResult
from ThreePlanesWorkbench.engine.identify.identifiability import RANK_RTOL, analyse
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.params import LINK_PARAMETER_NAMES, LINKS, RobotParameters
from ThreePlanesWorkbench.core.diagnostics import collector, gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements

ROBOT_UNKNOWNS = 8 * LINKS          # Px Py Pz Bx By Bz and u's two free components, per link
FRAME_UNKNOWNS = 6                  # the CMM frame: dt (mm), w (rad) of the base frame in {b}
PLANE_UNKNOWNS = 3                  # beta tilt, gamma azimuth, gamma elevation (rad)
UNKNOWNS = ROBOT_UNKNOWNS + FRAME_UNKNOWNS + PLANE_UNKNOWNS
AXES = "xyz"
#: The least rejection threshold, in robust standard deviations (small point sets).
REJECT_SIGMA = 4.0
#: Expected number of genuine points rejected on clean (Gaussian) data, whatever
#: their number: the default threshold is chosen for it (:func:`rejection_threshold`).
FALSE_REJECTIONS = 0.01
#: Before the first fit, points this many robust deviations off the nominal's
#: prediction are set aside (a swapped plane label, a gross mis-touch) so that
#: they cannot drag the first fit away; they come back if they fit at the end.
PRESCREEN_SIGMA = 10.0
#: No geometric calibration explains the points this badly (RMS, mm): the
#: data do not belong together (pose numbers, motors file, plane labels). A
#: robot's unmodelled errors (deformation, backlash) leave micrometres (a 2 %
#: motor gain error: ~6 um); two swapped rows of the motors file ~0.5 mm.
MAX_RESIDUAL_RMS_MM = 0.1
#: Residuals below this (mm, 1 nm: under any CMM's resolution, above the forward
#: kinematics' 1e-12 mm) are numerical noise: noise-free data (a twin at 0 um)
#: converge there, and no point is rejected or warned about for deviating by less.
RESIDUAL_FLOOR_MM = 1e-6
#: Warn when the model's residual exceeds this multiple of the planes' own
#: flatness noise: errors the geometric model does not have (deformation...).
MODEL_NOISE_RATIO_WARNING = 3.0
#: Refuse the data when more than this fraction of the points would be rejected:
#: then the data, not a few mis-touches, is wrong (plane map, motors file).
MAX_REJECTED_FRACTION = 0.1
#: Warn when a motor's scale error (:func:`motor_scale_test`) is this many standard
#: deviations from zero: clean data give such a value with probability about 1e-6
#: per motor (t distribution of ~200 degrees of freedom). On the twin (20 poses +
#: home, 4 points per plane, 1 um) a 1 % error on one motor gave 3.6-11.8 standard
#: deviations (median 8.6) over 25 twins x 6 motors: 2 of the 150 stayed below 5,
#: designs in which the geometry absorbs all but 2-3 % of that motor's scale.
MOTOR_SCALE_SIGMA = 5.0
#: A motor's scale column with less than this fraction of its norm outside the
#: span of the geometric unknowns' columns is absorbed by the geometry: undetermined.
MOTOR_SCALE_SEPARABLE = 1e-6
#: Predicted relative decrease of the sum of squares below which the fit has converged.
CONVERGED_DECREASE = 1e-16
#: ... or below this when rounding stops every step: the unknowns are then
#: within ~1e-3 of their standard deviations of the optimum.
FLOOR_DECREASE = 1e-8


def unknown_labels(free_axes):
    """Names of the 57 unknowns in words, e.g. ``"link 3 B_z"``, ``"CMM frame x"``.

    ``free_axes`` (6, 2): indices of u's free components per link.
    """
    labels = []
    for i in range(LINKS):
        labels += [f"link {i + 1} {n[0]}_{n[1]}" for n in ("Px", "Py", "Pz", "Bx", "By", "Bz")]
        labels += [f"link {i + 1} u_{AXES[a]}" for a in free_axes[i]]
    labels += [f"CMM frame {a}" for a in ("x", "y", "z")]
    labels += [f"CMM frame rotation about {a}" for a in ("x", "y", "z")]
    labels += ["beta tilt", "gamma azimuth", "gamma elevation"]
    return labels


# -- parametrisation -------------------------------------------------------------------

def track_axes(u):
    """Per link: the index of u's largest component (dependent) and the two free ones."""
    dominant = np.argmax(np.abs(u), axis=1)
    free = np.array([[a for a in range(3) if a != m] for m in dominant])
    return dominant, free


def robot_from_unknowns(x, dominant, free, signs, stroke=None):
    """RobotParameters from the 48 robot unknowns (l from the home closure)."""
    v = np.asarray(x[:ROBOT_UNKNOWNS], dtype=float).reshape(LINKS, 8)
    P, B = v[:, 0:3], v[:, 3:6]
    u = np.zeros((LINKS, 3))
    rows = np.arange(LINKS)
    u[rows[:, None], free] = v[:, 6:8]
    # Free components beyond the unit circle make no unit vector: NaN, which the
    # solver treats as a failed step.
    with np.errstate(invalid="ignore"):
        u[rows, dominant] = signs * np.sqrt(1.0 - np.sum(v[:, 6:8] ** 2, axis=1))
    return RobotParameters(P, B, u, np.linalg.norm(P - B, axis=1), stroke=stroke)


def unknowns_from_robot(params, free):
    """The 48 robot unknowns of ``params`` (u normalised, l ignored)."""
    u = params.u / np.linalg.norm(params.u, axis=1, keepdims=True)
    rows = np.arange(LINKS)[:, None]
    return np.hstack([params.P, params.B, u[rows, free]]).ravel()


def plane_normals(angles):
    """Normals (3, 3) of alpha, beta, gamma in {p} and their derivatives (3, 3):
    d n_beta / d tilt, d n_gamma / d azimuth, d n_gamma / d elevation."""
    tilt, az, el = angles
    n = np.array([[0.0, 0.0, 1.0],
                  [0.0, np.cos(tilt), np.sin(tilt)],
                  [np.cos(az) * np.cos(el), np.sin(az) * np.cos(el), np.sin(el)]])
    d = np.array([[0.0, -np.sin(tilt), np.cos(tilt)],
                  [-np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), 0.0],
                  [-np.cos(az) * np.sin(el), -np.sin(az) * np.sin(el), np.cos(el)]])
    return n, d


def plane_angles(normals):
    """The three plane angles of normals in {p} (alpha's and beta's x ignored)."""
    nb, ng = normals[1], normals[2] / np.linalg.norm(normals[2])
    return np.array([np.arctan2(nb[2], nb[1]), np.arctan2(ng[1], ng[0]),
                     np.arcsin(np.clip(ng[2], -1.0, 1.0))])


# -- the model -------------------------------------------------------------------------

@dataclass
class PointData:
    """All probe points, flattened: ``x`` (m, 3) in {m}; ``pose`` (m,) index into the
    pose list; ``plane`` (m,) 0/1/2; ``offset`` (m,) mm; bookkeeping for messages."""

    x: np.ndarray
    pose: np.ndarray
    plane: np.ndarray
    offset: np.ndarray
    pose_number: np.ndarray
    index: np.ndarray
    source: list
    line: list


def _gather_points(measurements, poses):
    row_of = {p: k for k, p in enumerate(poses)}
    xs, pose, plane, offset, number, index, source, line = [], [], [], [], [], [], [], []
    for pp in measurements.planes:
        if pp.pose not in row_of:
            continue
        label = pp.label.lower()
        if label not in PLANE_NAMES:
            raise InputError(f"pose {pp.pose}: plane label {pp.label!r} is not alpha, beta or "
                             f"gamma (map the CMM's labels with --planes)", *pp.where(0))
        n = len(pp.xyz)
        if n == 0:
            raise InputError(f"pose {pp.pose}, plane {label}: the full method needs the probe "
                             f"points, not only a fitted plane (use --method seed)",
                             *pp.where(0))
        xs.append(pp.xyz)
        pose += [row_of[pp.pose]] * n
        plane += [PLANE_NAMES.index(label)] * n
        offset += [0.0 if pp.compensated else float(pp.probe_radius)] * n
        number += [pp.pose] * n
        index += list(range(n))
        source += [pp.source] * n
        known = list((pp.lines or [])[:n])     # as pp.where(q): None past the known lines
        line += known + [None] * (n - len(known))
    return PointData(np.concatenate(xs), np.array(pose), np.array(plane), np.array(offset),
                     np.array(number), np.array(index), source, line)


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

    ``h`` (K, 6) motor displacements; ``data`` a :class:`PointData`;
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
        test whether the data show one (:func:`motor_scale_test`). Link i's
        closure g_i = |v_i| - l_i has dg_i/dh_i = -e_i . u_i, so the pose moves
        by d twist/d s_i = M[:, :, i] (e_i . u_i) h_i.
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


def to_parameter_vector_map(params, dominant, free):
    """d(60-vector)/d(48 robot unknowns) (60, 48) at ``params``."""
    L = np.zeros((LINKS, 10, LINKS, 8))
    c = (params.P - params.B) / params.l[:, None]
    for i in range(LINKS):
        L[i, 0:3, i, 0:3] = np.eye(3)
        L[i, 3:6, i, 3:6] = np.eye(3)
        um = params.u[i, dominant[i]]
        for slot, a in enumerate(free[i]):
            L[i, 6 + a, i, 6 + slot] = 1.0
            L[i, 6 + dominant[i], i, 6 + slot] = -params.u[i, a] / um
        L[i, 9, i, 0:3] = c[i]
        L[i, 9, i, 3:6] = -c[i]
    return L.reshape(60, ROBOT_UNKNOWNS)


# -- the fit ------------------------------------------------------------------------------

@dataclass
class FullFit:
    """What the full method found (see the module docstring for frames and units).

    ``params`` the identified robot; ``std`` (60,) and ``covariance`` (60, 60)
    in the 60-vector order; ``unknown_covariance`` (57, 57) and
    ``labels`` of the unknowns; ``mTb`` (4, 4) and ``mTb_std`` (6,) (dt in mm,
    w in rad, in {b}); ``plane_normals`` (3, 3) in {p} and ``plane_std`` (3,)
    rad; ``poses`` (K, 4, 4) FK at every measured pose; ``residuals`` (m,) mm of
    every point (rejected ones included) and ``kept`` (m,) bool; ``sigma`` mm,
    ``rms`` mm of the kept points, ``dof`` = m - rank; ``outliers`` dicts;
    ``jacobian`` (m_kept, 57) at the solution; ``iterations``; ``rounds`` of
    rejection; ``unknowns`` the 57-vector's robot and plane entries (the CMM
    frame entries are zero: it is kept as ``mTb``); ``flatness_sigma`` mm
    (:func:`plane_noise`, None when the planes have too few points);
    ``motor_scale`` the :class:`MotorScaleTest` of the fit; ``jacobian_svd``
    ``(s, Vt)`` of ``jacobian`` with each column over its 2-norm (columns of zeros
    left as they are): the identifiability report's, computed once; ``span``
    (m_kept, rank) the left singular vectors of the same SVD above its rank cut (an
    orthonormal basis of the span of the scaled Jacobian's columns); ``points`` the
    :class:`PointData` fitted (every point, in the order of ``residuals``).
    """

    params: RobotParameters
    std: np.ndarray
    covariance: np.ndarray
    unknown_covariance: np.ndarray
    labels: list
    mTb: np.ndarray
    mTb_std: np.ndarray
    plane_normals: np.ndarray
    plane_std: np.ndarray
    poses: np.ndarray
    residuals: np.ndarray
    kept: np.ndarray
    sigma: float
    rms: float
    dof: int
    rank: int
    outliers: list
    jacobian: np.ndarray
    iterations: int
    rounds: int
    unknowns: np.ndarray
    flatness_sigma: float = None
    motor_scale: "MotorScaleTest" = None
    jacobian_svd: tuple = None
    span: np.ndarray = None
    points: PointData = None


def plane_noise(data, min_dof=10):
    """Pooled noise (mm) of the points about each plane's own best fit, or None.

    Independent of the robot model: sum over (pose, plane) of the TLS fit's
    SSR (smallest singular value squared of the centred points), over the sum
    of n - 3, when that is at least ``min_dof`` (outliers included, so it is
    an upper bound when there are mis-touches).
    """
    key = data.pose * 3 + data.plane
    order = np.argsort(key, kind="stable")      # each plane's points in their file order
    keys, first, counts = np.unique(key[order], return_index=True, return_counts=True)
    ssr_of = np.zeros(len(keys))
    # one stacked SVD per plane size: (planes, n, 3) centred
    for n in np.unique(counts[counts > 3]):
        groups = np.flatnonzero(counts == n)
        pts = data.x[order[first[groups, None] + np.arange(n)]]
        s = np.linalg.svd(pts - pts.mean(axis=1, keepdims=True), compute_uv=False)
        ssr_of[groups] = s[:, -1] ** 2
    ssr = 0.0
    for value in ssr_of[counts > 3].tolist():   # summed in the order of the planes' keys
        ssr += value
    dof = int(np.sum(counts[counts > 3] - 3))
    return float(np.sqrt(ssr / dof)) if dof >= min_dof else None


def _start_values(measurements, poses, h, nominal, diagnostics):
    """mTb and the plane angles from the frame of the pose nearest home (issue 3's fits)."""
    nearest = int(np.argmin(np.abs(h).sum(axis=1)))
    pose = poses[nearest]
    sub = Measurements([p for p in measurements.planes if p.pose == pose])
    fits = measured_planes(sub, diagnostics=diagnostics)
    mTp = frames_from_fits(fits, sub, diagnostics)[pose]
    normals_p = np.array([mTp[:3, :3].T @ fits[pose][name].normal for name in PLANE_NAMES])
    T = kinematics.forward_kinematics(nominal, h[nearest])
    return mTp @ np.linalg.inv(T), plane_angles(normals_p)


def _apply_step(x, mTb, step):
    """The state moved by a step in the local coordinates of the unknowns."""
    c = ROBOT_UNKNOWNS
    x_new = x.copy()
    x_new[:c] += step[:c]
    x_new[c + FRAME_UNKNOWNS:] += step[c + FRAME_UNKNOWNS:]
    motion = np.eye(4)
    motion[:3, :3] = Rotation.from_rotvec(step[c + 3:c + 6]).as_matrix()
    motion[:3, 3] = step[c:c + 3]
    return x_new, mTb @ motion


def _solve_normal(H, g):
    """``H^-1 g``, or the least-norm solution when ``H`` is singular: poses that leave
    whole columns of the Jacobian at zero (the rank warning then says so)."""
    try:
        return np.linalg.solve(H, g)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(H, g, rcond=None)[0]


def _solve(model, x, mTb, T, kept, progress, max_iterations, fraction0, fraction1):
    """Levenberg-Marquardt on the kept points from (x, mTb, T).

    Returns ``(x, mTb, T, r, J, iterations, converged)`` with the residuals and
    the Jacobian of all points at the solution. Converged when the
    Gauss-Newton step would lower the sum of squares by less than
    :data:`CONVERGED_DECREASE` of it (the unknowns then move by less than
    ~1e-6 of their standard deviations).
    """
    r, J = model.evaluate(x, mTb, T)
    cost = float(r[kept] @ r[kept])
    lam = 0.0
    for it in range(max_iterations):
        if cost <= kept.sum() * RESIDUAL_FLOOR_MM ** 2:
            return x, mTb, T, r, J, it, True
        if progress is not None:
            # A fit converges in a handful of iterations: each takes half of the rest.
            progress(fraction0 + (fraction1 - fraction0) * (1.0 - 0.5 ** it),
                     f"full method: iteration {it + 1}, RMS "
                     f"{np.sqrt(cost / kept.sum()) * 1e3:.3f} um")
        Jk, rk = J[kept], r[kept]
        scale = np.linalg.norm(Jk, axis=0)
        scale[scale == 0] = 1.0
        Js = Jk / scale
        H = Js.T @ Js
        g = Js.T @ rk
        # The Gauss-Newton decrease, to judge a stop where no step lowers the sum
        # (the forward kinematics' 1e-12 mm precision is then the floor).
        gauss_newton = g @ _solve_normal(H, g)
        while True:
            scaled_step = -_solve_normal(H + lam * np.diag(np.diag(H) + 1e-12), g)
            # Decrease the linearised model predicts for this step.
            predicted = -(g @ scaled_step)
            if predicted <= CONVERGED_DECREASE * cost:
                return x, mTb, T, r, J, it, True
            x_new, mTb_new = _apply_step(x, mTb, scaled_step / scale)
            try:
                T_new = model.poses(x_new, T0=T)
                r_new = model.evaluate(x_new, mTb_new, T_new, jacobian=False)
                cost_new = float(r_new[kept] @ r_new[kept])
            except (kinematics.ForwardKinematicsError, ValueError):
                cost_new = np.inf
            if cost_new <= cost:  # False for NaN: an impossible geometry
                break
            lam = max(10.0 * lam, 1e-6)
            if lam > 1e10:
                return x, mTb, T, r, J, it, gauss_newton <= FLOOR_DECREASE * cost
        x, mTb, T, cost = x_new, mTb_new, T_new, cost_new
        lam = lam / 10.0 if lam > 1e-9 else 0.0
        r, J = model.evaluate(x, mTb, T)
    return x, mTb, T, r, J, max_iterations, False


def _standardised(r, J, kept):
    """Residuals over their standard deviation in units of sigma, the rank, and the
    SVD ``(U, s, Vt)`` of the kept rows of J column-scaled (as in :func:`fit_full`),
    which the covariance reuses when the set of kept points stays.

    A kept point's residual has variance sigma^2 (1 - h_ii) (h_ii its leverage
    in the fit); a left-out point's, sigma^2 (1 + h) with h = J_i (J^T J)^-1 J_i^T
    (it did not pull the fit toward itself).
    """
    Jk = J[kept]
    scale = np.linalg.norm(Jk, axis=0)
    scale[scale == 0] = 1.0
    U, s, Vt = np.linalg.svd(Jk / scale, full_matrices=False)
    rank = int(np.count_nonzero(s > RANK_RTOL * s[0]))
    variance = np.empty(len(r))
    variance[kept] = 1.0 - np.sum(U[:, :rank] ** 2, axis=1)
    if not kept.all():
        # (J_i V_r / s_r)^2 summed: J_i (J^T J)^+ J_i^T of each left-out point.
        projected = (J[~kept] / scale) @ Vt[:rank].T / s[:rank]
        variance[~kept] = 1.0 + np.sum(projected ** 2, axis=1)
    return r / np.sqrt(np.maximum(variance, 1e-12)), rank, (U, s, Vt)


def _covariance_scaled(Js, svd=None):
    """``((Js^T Js)^+, rank, U, (s, Vt))`` by SVD with the rank cut of :data:`RANK_RTOL`;
    ``U`` (m, rank) is an orthonormal basis of the columns' span, ``s`` and ``Vt`` the
    singular values and right vectors of ``Js``. ``svd``: the ``(U, s, Vt)`` of ``Js``
    when already computed."""
    U, s, Vt = np.linalg.svd(Js, full_matrices=False) if svd is None else svd
    good = s > RANK_RTOL * s[0]
    return ((Vt[good].T / s[good] ** 2) @ Vt[good], int(np.count_nonzero(good)), U[:, good],
            (s, Vt))


def _outlier_place(outlier):
    """``file:line: `` of a rejected point, or '' when its file is not known."""
    where = str(InputError("", file=outlier["file"], line=outlier["line"]))
    return where if outlier["file"] else ""


@dataclass
class MotorScaleTest:
    """Scale errors of the motors the data show beyond the geometric model.

    ``estimate`` (6,) and ``std`` (6,): s_i with the motor moving (1 + s_i) h_i
    (a fraction: 0.01 is 1 %), NaN for a motor whose scale the data cannot
    tell from the geometry (it never moved, or the geometry absorbs it);
    ``z`` (6,) = |estimate| / std; ``visible`` (6,): the fraction (0-1) of the
    scale error's effect on the residuals that the geometric parameters cannot
    absorb (|Zp_i| / |Z_i|, see :func:`motor_scale_test`): the smaller, the
    less of a scale error the data show, and the less of it the calibration
    leaves in the pose errors.
    """

    estimate: np.ndarray
    std: np.ndarray
    z: np.ndarray
    visible: np.ndarray


def motor_scale_test(Z, U, r, sigma2):
    """Score test of the motors' scale errors at the geometric fit (Gauss-Newton step).

    ``Z`` (m, 6) = d r / d s (:meth:`FullModel.motor_scale_jacobian`), ``U``
    (m, rank) an orthonormal basis of the span of the fit's Jacobian and ``r``
    (m,) its residuals (mm) on the kept points, ``sigma2`` the fit's noise
    variance (mm^2). The scale columns are
    projected out of the span of the geometric unknowns' (the geometry
    absorbs that part, so only the rest is evidence); the one-step estimate
    of the joint fit is ``s = -(Zp^T Zp)^-1 Zp^T r`` with covariance
    ``sigma2 (Zp^T Zp)^-1``. ``sigma2`` of the fit without scales is inflated
    by a real scale error, which only makes the test conservative.
    """
    Zp = Z - U @ (U.T @ Z)
    with np.errstate(invalid="ignore", divide="ignore"):
        visible = np.linalg.norm(Zp, axis=0) / np.linalg.norm(Z, axis=0)
    separable = visible > MOTOR_SCALE_SEPARABLE     # False for NaN: a motor that never moved
    estimate = np.full(Z.shape[1], np.nan)
    std = np.full(Z.shape[1], np.nan)
    if separable.any():
        Zs = Zp[:, separable]
        C = np.linalg.pinv(Zs.T @ Zs)
        estimate[separable] = -C @ (Zs.T @ r)
        std[separable] = np.sqrt(sigma2 * np.maximum(np.diag(C), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.abs(estimate) / std
    return MotorScaleTest(estimate=estimate, std=std, z=z, visible=visible)


def rejection_threshold(points, false_rejections=FALSE_REJECTIONS):
    """Rejection threshold (robust standard deviations) for ``points`` residuals.

    Chauvenet's criterion with a Bonferroni bound: the t with ``points`` x
    P(|z| > t) = ``false_rejections`` for standard normal z, so that clean data
    lose that many genuine points on average whatever their number; never below
    :data:`REJECT_SIGMA`.
    """
    return max(REJECT_SIGMA, float(-ndtri(false_rejections / (2.0 * max(points, 1)))))


def identify_full(nominal, measurements, poses, h, measured_poses=None, progress=None,
                  reject_sigma=None, max_iterations=50, max_rounds=6,
                  motors_source=None, motors_lines=None, extension=None, diagnostics=None):
    """Identify the robot from the probe points directly (module docstring).

    Parameters
    ----------
    nominal : RobotParameters
        Start values; the sign of each track's dominant component is kept.
    measurements : Measurements
        Probe points in {m}, labels alpha/beta/gamma.
    poses : list of int
        Pose numbers to use, in the order of ``h``.
    h : ndarray (K, 6)
        Motor displacements, mm.
    measured_poses : ndarray (K, 4, 4), optional
        bTp(k) by the three-planes method: only a warm start of the forward
        kinematics (the fit predicts every pose from the parameters).
    progress : callable(fraction, message), optional
        Called every iteration; it may raise to cancel.
    reject_sigma : float, optional
        Rejection threshold in robust standard deviations (``inf``: keep all;
        default :func:`rejection_threshold` of the number of points).
    motors_source : str, optional
        File of ``h``: displacements the points do not fit are reported there,
        at the line of the pose that fits worst (``motors_lines``: ``{pose: line}``).
    extension : engine.identify.models.ModelTerms, optional
        Unknowns beyond the geometry (drive model, compliance, drift), appended
        after the 57; None: the geometric model.
    diagnostics : core.diagnostics.Diagnostics, optional
        Also given what the fit finds odd (rejected points, a fit that did not
        converge, a rank short of the unknowns...).

    Returns a :class:`~ThreePlanesWorkbench.engine.identify.calibration_result.CalibrationResult`
    with ``details`` the :class:`FullFit` and the ``diagnostics``.
    """
    diagnostics = gathering(diagnostics)
    fit = fit_full(nominal, measurements, poses, h, measured_poses, progress, reject_sigma,
                   max_iterations, max_rounds, motors_source=motors_source,
                   motors_lines=motors_lines, extension=extension, diagnostics=diagnostics)
    report = analyse(fit.jacobian, fit.labels, svd=fit.jacobian_svd)
    statistics = {"points": int(len(fit.kept)), "points_used": int(fit.kept.sum()),
                  "unknowns": len(fit.labels), "rank": fit.rank, "dof": fit.dof,
                  "sigma_um": fit.sigma * 1e3, "residual_rms_um": fit.rms * 1e3,
                  "residual_max_um": float(np.max(np.abs(fit.residuals[fit.kept]))) * 1e3,
                  "iterations": fit.iterations, "rejection_rounds": fit.rounds,
                  "flatness_sigma_um": (None if fit.flatness_sigma is None
                                        else fit.flatness_sigma * 1e3),
                  "mTb": fit.mTb, "mTb_std": {"dt_mm": fit.mTb_std[:3], "w_rad": fit.mTb_std[3:]},
                  "plane_normals": fit.plane_normals,
                  "motor_scale": {"estimate": fit.motor_scale.estimate,
                                  "std": fit.motor_scale.std,
                                  "visible": fit.motor_scale.visible},
                  "plane_angles_std_rad": {"beta_tilt": fit.plane_std[0],
                                           "gamma_azimuth": fit.plane_std[1],
                                           "gamma_elevation": fit.plane_std[2]}}
    measured = np.asarray(measured_poses) if measured_poses is not None else fit.poses
    return CalibrationResult(params=fit.params, std=fit.std, method="full", poses=list(poses),
                             h=np.asarray(h, dtype=float), measured_poses=measured,
                             statistics=statistics, identifiability=report.to_dict(),
                             outliers=fit.outliers, details=fit, diagnostics=diagnostics)


def fit_full(nominal, measurements, poses, h, measured_poses=None, progress=None,
             reject_sigma=None, max_iterations=50, max_rounds=6, motors_source=None,
             motors_lines=None, extension=None, diagnostics=None):
    """The fit behind :func:`identify_full`; returns a :class:`FullFit`."""
    diagnostics = collector(diagnostics)

    def refuse(message, pose):
        """Displacements the points do not fit: name the motors file's line of ``pose``."""
        return InputError(f"pose {pose}: {message}", file=motors_source,
                          line=(motors_lines or {}).get(pose))

    h = np.asarray(h, dtype=float).reshape(-1, LINKS)
    poses = list(poses)
    data = _gather_points(measurements, poses)
    m = len(data.x)
    if m <= UNKNOWNS:
        raise InputError(f"the full method needs more than {UNKNOWNS} probe points "
                         f"(it estimates {UNKNOWNS} unknowns); got {m}")
    if reject_sigma is None:
        reject_sigma = rejection_threshold(m)
    u0 = nominal.u / np.linalg.norm(nominal.u, axis=1, keepdims=True)
    dominant, free = track_axes(u0)
    signs = np.sign(u0[np.arange(LINKS), dominant])
    mTb, angles = _start_values(measurements, poses, h, nominal, diagnostics)
    x = np.concatenate([unknowns_from_robot(nominal, free), np.zeros(FRAME_UNKNOWNS), angles])
    labels = unknown_labels(free)
    if extension is None:
        model = FullModel(h, data, dominant, free, signs, nominal.stroke)
    else:
        # Further unknowns after the 57 (engine/identify/models.py).
        model = extension.model(h, data, dominant, free, signs, nominal.stroke)
        x = np.concatenate([x, extension.start()])
        labels = labels + extension.labels()
    try:
        T = model.poses(x, T0=measured_poses)
    except kinematics.ForwardKinematicsError as exc:
        failed = [poses[i] for i in exc.pose_indices]
        more = f" ({len(failed)} poses in all)" if len(failed) > 1 else ""
        raise refuse(f"the nominal robot cannot reach these motor displacements (forward "
                     f"kinematics from home does not converge){more}: check the "
                     f"displacements and the nominal", failed[0]) from None
    r0 = model.evaluate(x, mTb, T, jacobian=False)
    kept = np.abs(r0) <= PRESCREEN_SIGMA * 1.4826 * np.median(np.abs(r0))
    iterations, rounds = 0, 0
    svd_of_kept = None      # the SVD of the scaled Jacobian's rows of ``kept``, once known
    for rounds in range(1, max_rounds + 1):
        # Most fits need one or two rounds: each takes half of what is left.
        x, mTb, T, r, J, its, converged = _solve(model, x, mTb, T, kept, progress,
                                                 max_iterations, 1.0 - 0.5 ** (rounds - 1),
                                                 1.0 - 0.5 ** rounds)
        iterations += its
        if not np.isfinite(reject_sigma):
            break
        if np.sqrt(np.mean(r[kept] ** 2)) > MAX_RESIDUAL_RMS_MM:
            break  # no rejection explains that much: the data are refused below
        z, _, svd_of_kept = _standardised(r, J, kept)
        robust = max(1.4826 * np.median(np.abs(z[kept])), RESIDUAL_FLOOR_MM)
        new_kept = np.abs(z) <= reject_sigma * robust
        if np.count_nonzero(~new_kept) > MAX_REJECTED_FRACTION * m:
            rejected = np.bincount(data.pose[~new_kept], minlength=len(poses))
            worst = int(np.argmax(rejected))
            raise refuse(f"{np.count_nonzero(~new_kept)} of {m} probe points do not fit the "
                         f"model (more than {MAX_REJECTED_FRACTION:.0%}), {rejected[worst]} of "
                         f"them at this pose: check the motor displacements and the plane "
                         f"labels", poses[worst])
        if np.array_equal(new_kept, kept):
            break
        kept, svd_of_kept = new_kept, None
    else:
        diagnostics.warn(f"full method: the set of rejected points still changed after {max_rounds} "
                         f"rounds")
    residual_rms = float(np.sqrt(np.mean(r[kept] ** 2)))
    if residual_rms > MAX_RESIDUAL_RMS_MM:
        per_pose = (np.bincount(data.pose[kept], weights=r[kept] ** 2, minlength=len(poses))
                    / np.maximum(np.bincount(data.pose[kept], minlength=len(poses)), 1))
        raise refuse(f"the probe points do not fit the robot model at all (residual RMS "
                     f"{residual_rms:.3g} mm after the fit, worst at this pose): check that "
                     f"the pose numbers of the motor displacements match those of the "
                     f"points, and the plane labels", poses[int(np.argmax(per_pose))])
    if not converged:
        diagnostics.warn(f"full method: the fit stopped after {iterations} iterations without converging "
                         f"(the results may be inaccurate)")

    Jk, rk = J[kept], r[kept]
    scale = np.linalg.norm(Jk, axis=0)
    scale[scale == 0] = 1.0
    Vs, rank, span, jacobian_svd = _covariance_scaled(Jk / scale, svd_of_kept)
    if rank < len(x):
        diagnostics.warn(f"full method: only {rank} of {len(x)} combinations of the unknowns are "
                         f"determined by these poses (see the identifiability report)")
    dof = int(kept.sum()) - rank
    ssr = float(rk @ rk)
    sigma2 = ssr / dof
    flatness_sigma = plane_noise(data)
    if (flatness_sigma is not None and np.sqrt(sigma2) > RESIDUAL_FLOOR_MM
            and np.sqrt(sigma2) > MODEL_NOISE_RATIO_WARNING * flatness_sigma):
        diagnostics.warn(f"full method: the robot model explains the points to {np.sqrt(sigma2) * 1e3:.2f} um "
                         f"(sigma), the planes alone to {flatness_sigma * 1e3:.2f} um: the robot has errors "
                         f"the geometric model lacks (deformation, backlash, thermal drift) or some motor "
                         f"displacements are wrong")
    motor_scale = motor_scale_test(model.motor_scale_jacobian(x, mTb, T)[kept], span, rk, sigma2)
    for i in np.flatnonzero(motor_scale.z > MOTOR_SCALE_SIGMA):
        diagnostics.warn(f"full method: motor {i + 1} moved {abs(motor_scale.estimate[i]) * 100:.3f} % "
                         f"+- {motor_scale.std[i] * 100:.3f} % "
                         f"{'more' if motor_scale.estimate[i] > 0 else 'less'} than its displacements "
                         f"say ({motor_scale.z[i]:.0f} sigma): an error of the controller's axis scaling "
                         f"(steps per mm, lead-screw pitch) that the 60 geometric parameters cannot "
                         f"represent, partly absorbed into them; check axis {i + 1}'s scaling and measure "
                         f"again")
    C = sigma2 * Vs / np.outer(scale, scale)
    params = model.params(x)
    L = to_parameter_vector_map(params, dominant, free)
    C60 = L @ C[:ROBOT_UNKNOWNS, :ROBOT_UNKNOWNS] @ L.T
    std_unknowns = np.sqrt(np.maximum(np.diag(C), 0.0))
    normals, _ = plane_normals(x[ROBOT_UNKNOWNS + FRAME_UNKNOWNS:UNKNOWNS])
    outliers = []
    for q in np.flatnonzero(~kept):
        outliers.append({"pose": int(data.pose_number[q]), "plane": PLANE_NAMES[data.plane[q]],
                         "index": int(data.index[q]), "file": data.source[q],
                         "line": data.line[q], "residual_um": float(r[q] * 1e3)})
    if outliers:
        diagnostics.warn(f"full method: {len(outliers)} probe point(s) do not fit the others (beyond "
                         f"{reject_sigma:.3g} sigma) and were left out: "
                         + "; ".join(_outlier_place(o) + f"pose {o['pose']} {o['plane']} point "
                                     f"{o['index'] + 1} ({o['residual_um']:+.1f} um)" for o in outliers[:5])
                         + ("; ..." if len(outliers) > 5 else ""))
    params.extra["method"] = "full"
    if progress is not None:
        progress(1.0, "full method: done")
    return FullFit(params=params, std=np.sqrt(np.maximum(np.diag(C60), 0.0)), covariance=C60,
                   unknown_covariance=C, labels=labels, mTb=mTb,
                   mTb_std=std_unknowns[ROBOT_UNKNOWNS:ROBOT_UNKNOWNS + FRAME_UNKNOWNS],
                   plane_normals=normals, plane_std=std_unknowns[ROBOT_UNKNOWNS + FRAME_UNKNOWNS:UNKNOWNS], poses=T,
                   residuals=r, kept=kept, sigma=float(np.sqrt(sigma2)),
                   rms=float(np.sqrt(ssr / kept.sum())), dof=dof, rank=rank,
                   outliers=outliers, jacobian=Jk, jacobian_svd=jacobian_svd, span=span, points=data,
                   iterations=iterations, rounds=rounds,
                   unknowns=x, flatness_sigma=flatness_sigma, motor_scale=motor_scale)


__all__ = ["identify_full", "fit_full", "FullFit", "FullModel", "unknown_labels",
           "track_axes", "robot_from_unknowns", "unknowns_from_robot", "plane_normals",
           "plane_angles", "to_parameter_vector_map", "UNKNOWNS", "ROBOT_UNKNOWNS",
           "FRAME_UNKNOWNS", "PLANE_UNKNOWNS", "REJECT_SIGMA", "MotorScaleTest",
           "motor_scale_test"]
