"""What a plan predicts for the calibration in words: the Drive the robot panel's
sentence and the ``plan`` command's pose errors.

The panel plans through ``usecases.plan.plan_poses_to_files`` (the ``plan`` command
through ``usecases.plan.plan_to_files``, which words the same limits as warnings
naming its options). Errors in um and arc minutes.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import ARCMIN_PER_RAD, UM_PER_MM
from ThreePlanesWorkbench.engine.identify.identifiability import (EQUATIONS_PER_POSE,
                                                                  more_poses_needed)


def pose_error_words(position_rms_mm, orientation_rms_rad):
    """``1.23 um, 0.456'``: a predicted pose error's RMS per axis (position mm, orientation
    rad) in um and arc-minutes."""
    return (f"{position_rms_mm * UM_PER_MM:.2f} um, "
            f"{orientation_rms_rad * ARCMIN_PER_RAD:.3f}'")


def planned_error_words(prediction):
    """The plan command's words for ``prediction`` (``plan.predicted``): its
    :func:`pose_error_words`, or why it is unbounded."""
    if not np.isfinite(prediction.position_rms_mm):
        return "unbounded (the poses leave some parameters undetermined)"
    return pose_error_words(prediction.position_rms_mm, prediction.orientation_rms_rad)


def predicted_error_words(plan, count):
    """``(text, bounded)``: the pose error ``plan`` predicts after the calibration, or why
    it is unbounded (the limits determine too few unknowns, or ``count`` poses are too
    few: how many at least), and whether it is bounded."""
    predicted = plan.predicted
    bounded = bool(np.isfinite(predicted.position_rms_mm))
    if bounded:
        text = (f"predicted post-calibration pose error "
                f"{pose_error_words(predicted.position_rms_mm, predicted.orientation_rms_rad)}"
                f" (RMS per axis over {plan.held_out} poses, CMM noise 1 um)")
    elif plan.identifiable < plan.unknowns:
        text = (f"predicted post-calibration pose error unbounded: poses within these "
                f"limits determine only {plan.identifiable} of the {plan.unknowns} "
                f"unknowns whatever their number; widen the translation or rotation")
    else:
        needed = count + more_poses_needed(plan.rank, plan.unknowns)
        text = (f"predicted post-calibration pose error unbounded: {count} poses "
                f"determine {plan.rank} of the {plan.unknowns} unknowns; the "
                f"calibration needs at least {needed} poses (home included; each "
                f"pose adds at most {EQUATIONS_PER_POSE}): plan {needed} or more")
    return text, bounded
