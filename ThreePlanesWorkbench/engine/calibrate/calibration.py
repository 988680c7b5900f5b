"""One calibration by a method (full or seed): poses paired, inputs checked, parameters fitted.

:func:`calibrate` pairs the measured poses with the motor displacements
(:mod:`.pose_pairing`), refuses inputs whose fault it can name
(:mod:`.input_faults`), then hands them to one of two methods:

- ``"full"`` (default): the project's statistically efficient estimator,
  :func:`ThreePlanesWorkbench.engine.identify.full.identify_full`
  (probe points fitted directly, poses predicted by the forward kinematics).
- ``"seed"``: the paper's per-link method (:mod:`identify.seed`) on
  the measured relative poses bTp(k) (eqn 6).

Both return a :class:`CalibrationResult`. Lengths in mm, angles in degrees
(pose vectors) or radians (internal rotation vectors).
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.tables import row_lines
from ThreePlanesWorkbench.engine.calibrate.accuracy_prediction import predicted_accuracy
from ThreePlanesWorkbench.engine.calibrate.input_faults import (check_file_units,
                                                                check_points_on_their_planes,
                                                                check_units_and_mirroring,
                                                                points_off_their_planes)
from ThreePlanesWorkbench.engine.calibrate.pose_pairing import pair_poses, points_files
from ThreePlanesWorkbench.engine.identify import full
from ThreePlanesWorkbench.engine.identify.calibration_result import CalibrationResult
from ThreePlanesWorkbench.engine.identify.seed import SEED_CONDITION_WARNING, identify_seed
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames_of
from ThreePlanesWorkbench.engine.measure.poses import relative_poses
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform
from ThreePlanesWorkbench.engine.robot.kinematics import forward_kinematics
from ThreePlanesWorkbench.engine.verify.verification import (error_statistics, pose_errors,
                                                             summary_dict)

METHODS = ("full", "seed")
#: Displacements all below this (mm, 1 nm) are home: nothing moved, nothing to identify.
MIN_MOTION_MM = 1e-6


def pose_fit_statistics(params, measured_poses, h):
    """How well ``params`` explain the measured poses: FK(params, h) vs bTp(k).

    Returns the JSON-ready :func:`verification.summary_dict` of
    ``measured - predicted`` (um, arc-minutes), a method-independent figure.
    """
    return _pose_fit(params, measured_poses, h)[0]


def _pose_fit(params, measured_poses, h):
    """:func:`pose_fit_statistics` and the (K,) bool of the poses whose FK converged."""
    predicted, info = forward_kinematics(params, h, full_output=True)
    ok = info["converged"]
    if ok.any():
        stats = summary_dict(error_statistics(pose_errors(predicted[ok], measured_poses[ok])))
    else:
        stats = {"count": 0}
    stats["not_converged"] = int(np.count_nonzero(~ok))
    return stats, ok


def _calibrate_seed(nominal, poses, h, measured, progress, motors_source, motors_lines,
                    nominal_source, diagnostics, measured_points):
    seed = identify_seed(nominal, measured, h, progress=progress, pose_numbers=poses,
                         motors_source=motors_source, motors_lines=motors_lines,
                         nominal_source=nominal_source)
    off = points_off_their_planes(measured_points)
    if off is not None:
        # The full method leaves such points out (and names them); this one cannot.
        text, source, line = off
        diagnostics.warn(f"paper's method: {text}: it fits the poses these points give, "
                         f"turned by them; remeasure or remove them", file=source, line=line)
    poor = [f for f in seed.links if not f.condition <= SEED_CONDITION_WARNING]
    if poor:
        # The paper's method has no error prediction; the full method's warns likewise.
        worst = max(poor, key=lambda f: f.condition)
        diagnostics.warn(f"paper's method: the poses do not determine link"
                         f"{'s' if len(poor) > 1 else ''} "
                         f"{', '.join(str(f.link) for f in poor)} (condition number up to "
                         f"{worst.condition:.3g} > {SEED_CONDITION_WARNING:g}; weakest: "
                         f"{worst.weakest}): the fit at the calibration poses says nothing of "
                         f"the error at new poses, which can be far larger; measure poses "
                         f"that rotate the platform more (the `plan` command chooses them)")
    links = [{"link": f.link, "ssr_mm4": f.ssr, "rms_mm2": f.rms, "evaluations": f.nfev,
              "converged": f.success} for f in seed.links]
    # The paper's fit does not force bTp(home) = I: say how far home is from closing.
    statistics = {"poses": len(poses), "home_measurements": int(np.count_nonzero(
        [not np.any(row) for row in h])), "links": links,
        "home_closure_um": seed.params.home_closure() * 1e3}
    identifiability = {"per_link": [{"link": f.link, "rank": f.rank, "free_parameters": 9,
                                     "condition": f.condition} for f in seed.links],
                       "note": "rank and condition of each link's column-scaled 9-column "
                               "eqn-9 Jacobian (the paper's method fits links separately)"}
    return CalibrationResult(params=seed.params, std=seed.std, method="seed", poses=poses, h=h,
                             measured_poses=measured, statistics=statistics,
                             identifiability=identifiability, details=seed)


def calibrate(nominal, measurements, motors, method="full", progress=None, motors_source=None,
              nominal_source=None, extension_for=None, diagnostics=None):
    """Identify the 60 geometric parameters.

    Parameters
    ----------
    nominal : RobotParameters
        Start values.
    measurements : Measurements
        Probe points with labels mapped to alpha/beta/gamma, in {m}, mm.
    motors : dict {pose: h (6,)} or (pose_numbers, h (n, 6))
        Motor displacements from home, mm; a ``core.tables.PoseTable`` (as
        ``read_motors`` returns) also gives the line of each pose for messages.
    method : "full" or "seed"
    progress : callable(fraction, message), optional
        Progress report; it may raise to cancel.
    motors_source, nominal_source : str, optional
        Files of the displacements and of the nominal, for messages.
    extension_for : callable(poses, is_home), optional
        The full method's unknowns beyond the geometry for the poses paired
        (engine/calibrate/model_calibration.py); None or a None return: the geometric model.
    diagnostics : core.diagnostics.Diagnostics, optional
        Also given what the calibration finds odd; the result carries them as
        ``CalibrationResult.diagnostics``.

    Raises :class:`InputError` for inconsistent input, naming the file (and
    the line of the pose) it most likely comes from.
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} (use {' or '.join(METHODS)})")
    diagnostics = gathering(diagnostics)
    poses, h, is_home = pair_poses(measurements, motors, motors_source, stroke=nominal.stroke,
                                   diagnostics=diagnostics)
    # Here, not in pair_poses: a session may hold the home measurement alone.
    largest = float(np.abs(h).max())
    if largest <= MIN_MOTION_MM:
        raise InputError(f"no measured pose moves the motors (largest displacement "
                         f"{largest:.3g} mm): a calibration needs poses away from home",
                         file=motors_source)
    mTp = measured_frames_of(measurements, poses, diagnostics)
    measured = relative_poses(mTp, is_home)
    nominal_poses, info = forward_kinematics(nominal, h, full_output=True)
    reached = info["converged"]
    check_file_units(nominal, mTp, is_home, nominal_poses, reached, poses, measurements)
    check_units_and_mirroring(nominal, measured[reached], nominal_poses[reached],
                              points_files(measurements))
    try:
        if method == "seed":
            result = _calibrate_seed(nominal, poses, h, measured, progress, motors_source,
                                     row_lines(motors), nominal_source, diagnostics,
                                     measurements)
        else:
            extension = None if extension_for is None else extension_for(poses, is_home)
            result = full.identify_full(nominal, measurements, poses, h, measured,
                                        progress=progress, motors_source=motors_source,
                                        motors_lines=row_lines(motors), extension=extension,
                                        diagnostics=diagnostics)
    except InputError as exc:
        # Mis-touched points fail the fit at their poses: name them, not the motors.
        check_points_on_their_planes(measurements, exc)
        # What the methods do not place is the campaign's size: the probe points' files.
        raise exc.located(file=points_files(measurements)) from None
    fit, converged = _pose_fit(result.params, measured, h)
    if not converged.all():
        # The identified robot cannot make displacements it is said to have made:
        # no calibration to write (the full method's fit reaches every pose by design).
        first = poses[int(np.flatnonzero(~converged)[0])]
        raise InputError(f"pose {first}: the identified robot cannot reach these motor "
                         f"displacements ({fit['not_converged']} of {len(poses)} poses): the "
                         f"displacements do not match the measured poses", file=motors_source,
                         line=row_lines(motors).get(first))
    result.statistics.setdefault("pose_fit", fit)
    mTb = getattr(result.details, "mTb", None)
    if mTb is not None:
        result.measured_in_base = invert_transform(mTb) @ mTp
    if method == "full":
        prediction = predicted_accuracy(result)
        result.statistics["predicted_pose_error"] = prediction
        if prediction["position_um"] is not None and reached.any():
            # The nominal's error at the calibration poses is what not calibrating
            # gives; a calibration predicted to do worse at new poses is not one.
            nominal_um = 1e3 * float(np.sqrt(np.mean(
                (nominal_poses[reached, :3, 3] - measured[reached, :3, 3]) ** 2)))
            if prediction["position_um"] > nominal_um:
                diagnostics.warn(f"full method: the calibrated robot is predicted to miss new poses by "
                                 f"{prediction['position_um']:.3g} um RMS, more than the nominal misses "
                                 f"the calibration poses ({nominal_um:.3g} um): the poses do not "
                                 f"determine the robot well enough; measure more poses (the `plan` "
                                 f"command chooses them)")
    result.diagnostics = diagnostics
    return result


__all__ = ["calibrate", "METHODS", "pose_fit_statistics"]
