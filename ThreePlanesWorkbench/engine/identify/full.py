"""The full method's fit (``--method full``): the parameters from all probe points at once.

Statistically efficient: its covariance is the Cramer-Rao bound of the data
(README, "Kinematics and calibration").

Every probe point is a residual of the point-on-plane model
(:mod:`.full_model`: the robot's forward kinematics at the pose's motor
displacements, the CMM-to-base transform, the plane's normal) in the 57
unknowns of :mod:`.unknowns` (per link P_i, B_i and two components of u_i,
the CMM frame, the three plane angles). The noise of every point, home
included, is treated as noise: no measured pose is taken as truth.

Fit. Levenberg-Marquardt on column-scaled normal equations (57 unknowns; the
Jacobian is m x 57 with m the number of points), started from the nominal and
the frame of the pose nearest home; repeated with the points of
:mod:`.rejection`'s rule left out until the set stops changing. The fit
refuses data that no geometric calibration explains (the motors file's line
of the worst pose named), and warns of a rank short of the unknowns, of a
residual well above the planes' own flatness (:func:`.adequacy.plane_noise`)
and of motor scale errors (:mod:`.motor_scale`).

Uncertainty. ``sigma^2 = SSR / (m - n)`` over the points kept (n the rank);
covariance ``sigma^2 (J^T J)^-1``; propagated to the 60-vector (u's third
component and l through their constraints).
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.core.diagnostics import collector, gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.identify.adequacy import plane_noise
from ThreePlanesWorkbench.engine.identify.calibration_result import CalibrationResult
from ThreePlanesWorkbench.engine.identify.full_model import model_of_points
from ThreePlanesWorkbench.engine.identify.identifiability import RANK_RTOL, analyse
from ThreePlanesWorkbench.engine.identify.motor_scale import (MotorScaleTest, motor_scale_test,
                                                              motor_scale_warnings)
from ThreePlanesWorkbench.engine.identify.point_data import PointData, gather_points
from ThreePlanesWorkbench.engine.identify.rejection import (MAX_REJECTED_FRACTION,
                                                            RESIDUAL_FLOOR_MM, outlier_records,
                                                            outlier_warning, points_kept,
                                                            prescreened, rejection_threshold)
from ThreePlanesWorkbench.engine.identify.unknowns import (FRAME_UNKNOWNS, ROBOT_UNKNOWNS,
                                                           UNKNOWNS, plane_angles, plane_normals,
                                                           to_parameter_vector_map,
                                                           track_parametrisation,
                                                           unknowns_from_robot)
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.params import RobotParameters

#: No geometric calibration explains the points this badly (RMS, mm): the
#: data do not belong together (pose numbers, motors file, plane labels). A
#: robot's unmodelled errors (deformation, backlash) leave micrometres (a 2 %
#: motor gain error: ~6 um); two swapped rows of the motors file ~0.5 mm.
MAX_RESIDUAL_RMS_MM = 0.1
#: Warn when the model's residual exceeds this multiple of the planes' own
#: flatness noise: errors the geometric model does not have (deformation...).
MODEL_NOISE_RATIO_WARNING = 3.0
#: Predicted relative decrease of the sum of squares below which the fit has converged.
CONVERGED_DECREASE = 1e-16
#: ... or below this when rounding stops every step: the unknowns are then
#: within ~1e-3 of their standard deviations of the optimum.
FLOOR_DECREASE = 1e-8


@dataclass
class FullFit:
    """What the full method found (frames and units: :mod:`.full_model`, :mod:`.unknowns`).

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
    (:func:`.adequacy.plane_noise`, None when the planes have too few points);
    ``motor_scale`` the :class:`.motor_scale.MotorScaleTest` of the fit; ``jacobian_svd``
    ``(s, Vt)`` of ``jacobian`` with each column over its 2-norm (columns of zeros
    left as they are): the identifiability report's, computed once; ``span``
    (m_kept, rank) the left singular vectors of the same SVD above its rank cut (an
    orthonormal basis of the span of the scaled Jacobian's columns); ``points`` the
    :class:`.point_data.PointData` fitted (every point, in the order of ``residuals``).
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
    motor_scale: MotorScaleTest = None
    jacobian_svd: tuple = None
    span: np.ndarray = None
    points: PointData = None


def _start_values(measurements, poses, h, nominal, diagnostics):
    """mTb and the plane angles from the frame of the pose nearest home (its planes' own fits)."""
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


def _covariance_scaled(Js, svd=None):
    """``((Js^T Js)^+, rank, U, (s, Vt))`` by SVD with the rank cut of :data:`RANK_RTOL`;
    ``U`` (m, rank) is an orthonormal basis of the columns' span, ``s`` and ``Vt`` the
    singular values and right vectors of ``Js``. ``svd``: the ``(U, s, Vt)`` of ``Js``
    when already computed."""
    U, s, Vt = np.linalg.svd(Js, full_matrices=False) if svd is None else svd
    good = s > RANK_RTOL * s[0]
    return ((Vt[good].T / s[good] ** 2) @ Vt[good], int(np.count_nonzero(good)), U[:, good],
            (s, Vt))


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
    data = gather_points(measurements, poses)
    m = len(data.x)
    if m <= UNKNOWNS:
        raise InputError(f"the full method needs more than {UNKNOWNS} probe points "
                         f"(it estimates {UNKNOWNS} unknowns); got {m}")
    if reject_sigma is None:
        reject_sigma = rejection_threshold(m)
    dominant, free, signs = track_parametrisation(nominal.u)
    mTb, angles = _start_values(measurements, poses, h, nominal, diagnostics)
    x = np.concatenate([unknowns_from_robot(nominal, free), np.zeros(FRAME_UNKNOWNS), angles])
    model, x, labels = model_of_points(h, data, dominant, free, signs, nominal.stroke, x,
                                       extension)
    try:
        T = model.poses(x, T0=measured_poses)
    except kinematics.ForwardKinematicsError as exc:
        failed = [poses[i] for i in exc.pose_indices]
        more = f" ({len(failed)} poses in all)" if len(failed) > 1 else ""
        raise refuse(f"the nominal robot cannot reach these motor displacements (forward "
                     f"kinematics from home does not converge){more}: check the "
                     f"displacements and the nominal", failed[0]) from None
    r0 = model.evaluate(x, mTb, T, jacobian=False)
    kept = prescreened(r0)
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
        new_kept, svd_of_kept = points_kept(r, J, kept, reject_sigma)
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
    for message in motor_scale_warnings(motor_scale):
        diagnostics.warn(message)
    C = sigma2 * Vs / np.outer(scale, scale)
    params = model.params(x)
    L = to_parameter_vector_map(params, dominant, free)
    C60 = L @ C[:ROBOT_UNKNOWNS, :ROBOT_UNKNOWNS] @ L.T
    std_unknowns = np.sqrt(np.maximum(np.diag(C), 0.0))
    normals, _ = plane_normals(x[ROBOT_UNKNOWNS + FRAME_UNKNOWNS:UNKNOWNS])
    outliers = outlier_records(data, r, kept)
    if outliers:
        diagnostics.warn(outlier_warning(outliers, reject_sigma))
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


__all__ = ["identify_full", "fit_full", "FullFit"]
