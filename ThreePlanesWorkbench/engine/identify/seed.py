"""The paper's identification (section IV.A), implemented faithfully: ``--method seed``.

For each link i separately, eqn (9) is written for every measured pose k,

    f_k = (bTp(k).P_i - h_ki u_i - B_i)^2 - l_i^2   (mm^2),

and the nine free parameters ``Px Py Pz Bx By Bz a b l`` of the link are
estimated by nonlinear least squares on sum_k f_k^2, starting from the
nominal values; the third track component comes from eqn (7),
``c = s sqrt(1 - a^2 - b^2)`` with ``s`` the sign of the nominal's c. The
measured poses bTp(k) are taken as exact (the home pose included), and each
link is fitted on its own: the two simplifications that the project's full
method (``identify.full``) removes.

The parametrisation needs |c| away from 0, i.e. tracks not perpendicular to
Z_b (true of the paper's robot and the embedded default, whose tracks are
parallel to Z_b).
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.identify.identifiability import describe_combination
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.core.errors import InputError

#: Free parameters of one link, in the order of the per-link vector.
SEED_PARAMETER_NAMES = ("Px", "Py", "Pz", "Bx", "By", "Bz", "a", "b", "l")
FREE_PER_LINK = len(SEED_PARAMETER_NAMES)
#: |c| of a nominal track below this cannot be parametrised by (a, b).
MIN_TRACK_C = 0.2
#: A link whose eqn-9 residuals, as distances (f / 2l), have an RMS above this (mm)
#: does not fit the poses at all: the motor displacements do not belong to the
#: measured poses (rows swapped, wrong file). The twin's 1 um noise gives ~5 um;
#: the full method refuses points at the same 1 mm level.
MAX_LINK_RESIDUAL_RMS_MM = 1.0
#: A link's column-scaled Jacobian condition number above which its nine parameters
#: are not determined by the poses and the in-sample fit says nothing of the error at
#: new poses. Measured on 3 twins, 20 poses within +-8 mm and +-R deg, 50 held-out
#: poses: R = 4: condition 2.2e3-2.3e3, held-out 2.4-3.0 um; R = 1: 5.3e3-6.4e3,
#: 4.2-5.9 um; R = 0.3: 1.5e4-2.0e4, 16-21 um; translations only: 5.7e4-1.1e5,
#: 665-949 um (while the fit says ~1.5 um).
SEED_CONDITION_WARNING = 1e4


@dataclass
class SeedLinkFit:
    """Outcome of one link's least squares.

    ``ssr`` is the sum of squared eqn-9 residuals (mm^4); ``rms`` their RMS
    (mm^2); ``rank`` and ``condition`` describe the column-scaled 9-column
    Jacobian at the solution; ``nfev`` counts residual evaluations.
    """

    link: int
    ssr: float
    rms: float
    rank: int
    condition: float
    nfev: int
    success: bool
    message: str
    weakest: str = ""


@dataclass
class SeedResult:
    """The identified parameters and what the seed method knows of their quality.

    ``std`` (60,) follows the vector order of ``RobotParameters.to_vector``;
    it is sigma^2 (J^T J)^-1 of each link's own fit, sigma^2 = SSR/(m - 9),
    propagated to u through eqn (7): the uncertainty under the seed
    method's model (poses exact, eqn-9 residuals of equal variance).
    ``residuals`` (K, 6) are the eqn-9 residuals at the solution (mm^2).
    """

    params: RobotParameters
    std: np.ndarray
    links: list
    residuals: np.ndarray


def _unpack(x, sign):
    P, B, (a, b), l = x[0:3], x[3:6], x[6:8], x[8]
    c = sign * np.sqrt(max(1.0 - a * a - b * b, 0.0))
    return P, B, np.array([a, b, c]), l


def _residuals(x, sign, R, t, h):
    P, B, u, l = _unpack(x, sign)
    v = R @ P + t - h[:, None] * u - B
    return np.einsum("kj,kj->k", v, v) - l * l


def _jacobian(x, sign, R, t, h):
    P, B, u, l = _unpack(x, sign)
    v = R @ P + t - h[:, None] * u - B
    c = u[2] if abs(u[2]) > 1e-12 else sign * 1e-12
    du = np.array([[1.0, 0.0, -x[6] / c], [0.0, 1.0, -x[7] / c]])  # d(u)/d(a, b)
    J = np.empty((len(h), FREE_PER_LINK))
    J[:, 0:3] = 2.0 * np.einsum("kj,kjm->km", v, R)
    J[:, 3:6] = -2.0 * v
    J[:, 6:8] = -2.0 * h[:, None] * (v @ du.T)
    J[:, 8] = -2.0 * l
    return J


def identify_seed(nominal, poses, h, progress=None, pose_numbers=None, motors_source=None,
                  nominal_source=None, motors_lines=None):
    """Fit every link by the paper's method.

    Parameters
    ----------
    nominal : RobotParameters
        Start values (and the sign of each track's c).
    poses : ndarray (K, 4, 4)
        Measured bTp(k), the home pose(s) included (bTp = I, h = 0).
    h : ndarray (K, 6)
        Motor displacements of the same poses, mm.
    progress : callable(fraction, message), optional
        Called before each link; it may raise to cancel.
    pose_numbers : list of int, optional
        The pose numbers of the rows, for messages (default 0, 1, ...).
    motors_source, nominal_source : str, optional
        Files of the displacements and of the nominal, for messages.
    motors_lines : dict {pose: line}, optional
        Line of each pose's displacements in ``motors_source``.

    Raises :class:`InputError` when there are fewer poses than free parameters
    per link, a nominal track is too far from Z_b for eqn (7), or a link's
    fit does not explain the poses (its track leaves the unit sphere, or its
    residuals exceed :data:`MAX_LINK_RESIDUAL_RMS_MM`): displacements that do
    not belong to the measured poses.
    """
    poses = np.asarray(poses, dtype=float)
    h = np.asarray(h, dtype=float)
    K = len(h)
    numbers = list(range(K)) if pose_numbers is None else [int(p) for p in pose_numbers]
    if K <= FREE_PER_LINK:
        raise InputError(f"the paper's method needs more than {FREE_PER_LINK} measured poses "
                         f"(home included) to fit the {FREE_PER_LINK} parameters of a link; "
                         f"got {K}")
    R, t = poses[:, :3, :3], poses[:, :3, 3]
    u_nominal = nominal.u / np.linalg.norm(nominal.u, axis=1)[:, None]
    P, B, u, l = nominal.P.copy(), nominal.B.copy(), u_nominal.copy(), nominal.l.copy()
    std = np.full((LINKS, 10), np.nan)
    residuals = np.empty((K, LINKS))
    fits = []
    for i in range(LINKS):
        if progress is not None:
            progress(i / LINKS, f"paper's method: link {i + 1} of {LINKS}")
        sign = np.sign(u_nominal[i, 2])
        if abs(u_nominal[i, 2]) < MIN_TRACK_C:
            raise InputError(f"link {i + 1}: the nominal track direction is too far from Z_b "
                             f"(|c| = {abs(u_nominal[i, 2]):.3f}) for the paper's (a, b) "
                             f"parametrisation with c from eqn (7)", file=nominal_source)
        x0 = np.concatenate([nominal.P[i], nominal.B[i], u_nominal[i, :2], [nominal.l[i]]])
        args = (sign, R, t, h[:, i])
        sol = least_squares(_residuals, x0, jac=_jacobian, args=args, method="lm",
                            x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
        Pi, Bi, ui, li = _unpack(sol.x, sign)
        r = sol.fun
        # The residuals as distances (mm): f = |v|^2 - l^2 ~ 2 l (|v| - l).
        distance = r / (2.0 * abs(li))
        rms_mm = float(np.sqrt(np.mean(distance ** 2)))
        ab2 = float(sol.x[6] ** 2 + sol.x[7] ** 2)
        if ab2 >= 1.0:
            raise InputError(f"the paper's method cannot fit link {i + 1} to the measured "
                             f"poses (its fitted track has a^2 + b^2 = {ab2:.3g}, no unit "
                             f"direction): the motor displacements do not match the poses' "
                             f"probe points", file=motors_source)
        if not rms_mm <= MAX_LINK_RESIDUAL_RMS_MM:
            worst = numbers[int(np.argmax(np.nan_to_num(np.abs(distance), nan=np.inf)))]
            raise InputError(f"pose {worst}: the paper's method cannot fit link {i + 1} to the "
                             f"measured poses (eqn-9 residuals of {rms_mm:.3g} mm RMS, the "
                             f"worst at this pose): the motor displacements do not match the "
                             f"poses' probe points", file=motors_source,
                             line=(motors_lines or {}).get(worst))
        P[i], B[i], u[i], l[i] = Pi, Bi, ui, li
        residuals[:, i] = r
        J = _jacobian(sol.x, sign, *args[1:])
        ssr = float(r @ r)
        scale = np.linalg.norm(J, axis=0)
        scale[scale == 0] = 1.0
        _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
        weakest, _ = describe_combination(
            Vt[-1], [f"link {i + 1} {n[0]}_{n[1:]}" for n in SEED_PARAMETER_NAMES])
        rank = int(np.sum(s > s[0] * 1e-10))
        cov = ssr / (K - FREE_PER_LINK) * np.linalg.pinv(J.T @ J)
        du = np.array([[1.0, 0.0], [0.0, 1.0], [-ui[0] / ui[2], -ui[1] / ui[2]]])
        cov_u = du @ cov[6:8, 6:8] @ du.T
        std[i] = np.sqrt(np.concatenate([np.diag(cov)[0:6], np.diag(cov_u), [cov[8, 8]]]))
        fits.append(SeedLinkFit(link=i + 1, ssr=ssr, rms=float(np.sqrt(ssr / K)), rank=rank,
                                condition=float(s[0] / s[-1]) if s[-1] > 0 else np.inf,
                                nfev=int(sol.nfev), success=bool(sol.success),
                                message=str(sol.message), weakest=weakest))
    if progress is not None:
        progress(1.0, "paper's method: done")
    params = RobotParameters(P, B, u, l, stroke=nominal.stroke, extra={})
    return SeedResult(params=params, std=std.ravel(), links=fits, residuals=residuals)


__all__ = ["identify_seed", "SeedResult", "SeedLinkFit", "SEED_PARAMETER_NAMES"]
