"""The error a calibration predicts at NEW poses: poses drawn in the calibrated range,
the covariance of what it identified propagated to the poses reached.

:func:`predicted_accuracy` is the full method's prediction (``calibrate`` keeps it in
``statistics["predicted_pose_error"]``), :func:`predicted_accuracy_model` that of a
calibration with a model beyond the geometry (``model_calibration.calibrate_model``
keeps it there instead), whose :func:`pose_error_prediction` commands the poses with
the model's inverse. Both draw the poses with :func:`prediction_poses` and report
with :func:`accuracy_summary` or :func:`unpredictable`.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import ARCMIN_PER_RAD, UM_PER_MM
from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.identify.models import (ExtendedModel, ModelTerms,
                                                         model_pose_sensitivity)
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS, track_parametrisation
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.engine.robot.drive_model import last_directions
from ThreePlanesWorkbench.engine.robot.error_propagation import (pose_sensitivity,
                                                                 predicted_pose_error)
from ThreePlanesWorkbench.engine.robot.kinematics import (UnreachablePoseError, inverse_kinematics,
                                                          within_stroke)

#: Poses drawn in the calibrated range to predict the error at new poses.
PREDICTION_POSES = 200


def predicted_accuracy(result, count=PREDICTION_POSES, seed=0):
    """The full method's first-order prediction of its error at NEW poses.

    The fit at the calibration poses (Table II of a calibration without
    verification poses) is in-sample: with few poses it looks excellent while
    the robot is not calibrated. This predicts what a verification would
    show: ``count`` poses drawn uniformly in the box of the calibration poses'
    pose vectors (the calibrated range; reproducible, ``seed``), commanded
    with the identified model's inverse kinematics, and the parameters'
    covariance propagated to the pose reached (``error_propagation.pose_sensitivity``;
    the benchmark checks the prediction against the twin's truth: within 7 %).

    Returns a dict: ``position_um`` and ``angle_arcmin`` (RMS per axis, the
    rotation as a rotation vector), ``per_axis`` (6,) (dx, dy, dz um; wx, wy, wz
    arc-minutes), ``poses`` used, and ``note``; or, when the data leave some
    combination of the unknowns undetermined (the covariance then says
    nothing of it), ``None`` figures and a note saying so.
    """
    fit = result.details
    if fit.rank < UNKNOWNS:
        return unpredictable(f"only {fit.rank} of {UNKNOWNS} combinations of the unknowns "
                             f"are determined by these poses, so the error at new poses can "
                             f"be any size; measure more poses (see the identifiability "
                             f"report)")
    desired, h, why = prediction_poses(result.params, fit.poses, count, seed)
    if why:
        return unpredictable(why)
    return accuracy_summary(predicted_pose_error(fit.covariance,
                                                 pose_sensitivity(result.params, desired, h)),
                            len(desired), "predicted RMS error at new poses within the range of the "
                            "calibration poses, from the parameters' covariance")


def unpredictable(why):
    """The :func:`predicted_accuracy` dict of a prediction that cannot be made."""
    return {"position_um": None, "angle_arcmin": None, "per_axis": None, "poses": 0,
            "note": f"not predictable: {why}"}


def prediction_poses(params, poses, count=PREDICTION_POSES, seed=0):
    """``(desired (J, 4, 4), h (J, 6), None)``: ``count`` poses drawn uniformly in the box
    of the pose vectors of ``poses`` (K, 4, 4) (reproducible, ``seed``), the J of them the
    robot ``params`` reaches within its strokes, and their inverse kinematics (mm); or
    ``(None, None, why)`` when there are none."""
    vectors = matrix_to_pose(poses)
    low, high = vectors.min(axis=0), vectors.max(axis=0)
    rng = np.random.default_rng(seed)
    desired = pose_to_matrix(low + (high - low) * rng.uniform(size=(count, 6)))
    try:
        inverse_kinematics(params, desired)
        reachable = np.ones(count, dtype=bool)
    except UnreachablePoseError as exc:
        # The box's corners may leave the workspace: keep the poses the robot reaches.
        reachable = ~np.any(exc.unreachable, axis=1)
    if not reachable.any():
        return None, None, "no pose of the calibrated range is reachable"
    desired = desired[reachable]
    h = inverse_kinematics(params, desired)
    ok = np.all(within_stroke(params, h), axis=1)
    if not ok.any():
        return None, None, "no pose of the calibrated range is within the strokes"
    return desired[ok], h[ok], None


def accuracy_summary(prediction, poses, note):
    """The :func:`predicted_accuracy` dict of a ``error_propagation.PoseErrorPrediction`` over
    ``poses`` poses."""
    scale = np.array([UM_PER_MM] * 3 + [ARCMIN_PER_RAD] * 3)
    return {"position_um": prediction.position_rms_mm * 1e3,
            "angle_arcmin": prediction.orientation_rms_rad * ARCMIN_PER_RAD,
            "per_axis": prediction.per_axis * scale, "poses": int(poses), "note": note}


def predicted_accuracy_model(result, count=PREDICTION_POSES, seed=0):
    """The extended model's predicted RMS error at new poses (as
    :func:`predicted_accuracy`: the same poses of the calibrated range, reachable
    and within the strokes, with every unknown's covariance)."""
    fit = result.details
    if fit.rank < len(fit.unknowns):
        return unpredictable(f"only {fit.rank} of {len(fit.unknowns)} combinations of the "
                             f"unknowns are determined by these poses (see the "
                             f"identifiability report)")
    desired, _, why = prediction_poses(result.params, fit.poses, count, seed)
    if why:
        return unpredictable(why)
    return accuracy_summary(pose_error_prediction(result, desired), len(desired),
                            "predicted RMS error at new poses within the range of the "
                            "calibration poses, from the covariance of every unknown "
                            "(geometry and model terms)")


def pose_error_prediction(result, desired):
    """Predicted pose error (``error_propagation.PoseErrorPrediction``, mm and rad) at
    ``desired`` (K, 4, 4) driven in order from home with the model's inverse, from the
    fit's covariance; None if unreachable. ``result`` is a
    ``model_calibration.calibrate_model`` result."""
    terms = result.model_terms
    fit = result.details
    drive, compliance = models_of(result.params)
    try:
        commands, _ = model_inverse_kinematics(result.params, desired, drive, compliance)
    except UnreachablePoseError:
        return None
    held = ModelTerms(last_directions(commands), np.zeros(len(commands)),
                      pitch_mm=terms.pitch_mm, harmonics=terms.harmonics,
                      gravity=terms.gravity, drift=terms.drift, mask=terms.mask)
    dominant, free, signs = track_parametrisation(result.params.u)
    model = ExtendedModel(held, commands, None, dominant, free, signs)
    G = model_pose_sensitivity(model, fit.unknowns, desired)
    return predicted_pose_error(fit.unknown_covariance, G)


__all__ = ["PREDICTION_POSES", "predicted_accuracy", "predicted_accuracy_model",
           "pose_error_prediction", "prediction_poses", "accuracy_summary", "unpredictable"]
