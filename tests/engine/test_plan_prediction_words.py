"""What a plan predicts, in the Drive the robot panel's and the plan command's words
(usecases/plan_prediction_words.py)."""
import types

import numpy as np

from ThreePlanesWorkbench.usecases.plan_prediction_words import (planned_error_words,
                                                                pose_error_words,
                                                                predicted_error_words)


def plan_of(position_mm, identifiable=57, rank=57, unknowns=57):
    predicted = types.SimpleNamespace(position_rms_mm=position_mm,
                                      orientation_rms_rad=np.radians(0.5 / 60))
    return types.SimpleNamespace(predicted=predicted, held_out=200, identifiable=identifiable,
                                 rank=rank, unknowns=unknowns)


def test_the_three_outcomes_in_words():
    assert predicted_error_words(plan_of(0.0012), 21) == (
        "predicted post-calibration pose error 1.20 um, 0.500' (RMS per axis over 200 poses, "
        "CMM noise 1 um)", True)
    assert predicted_error_words(plan_of(np.inf, identifiable=54), 21) == (
        "predicted post-calibration pose error unbounded: poses within these limits "
        "determine only 54 of the 57 unknowns whatever their number; widen the translation "
        "or rotation", False)
    # 8 poses of rank 45: 12 missing, six a pose at most: 2 more, 10 in all
    assert predicted_error_words(plan_of(np.inf, rank=45), 8) == (
        "predicted post-calibration pose error unbounded: 8 poses determine 45 of the 57 "
        "unknowns; the calibration needs at least 10 poses (home included; each pose adds "
        "at most 6): plan 10 or more", False)


def test_the_plan_commands_pose_error_in_um_and_arc_minutes():
    assert pose_error_words(0.0012345, np.radians(0.25 / 60)) == "1.23 um, 0.250'"
    assert planned_error_words(plan_of(0.0012).predicted) == "1.20 um, 0.500'"
    assert planned_error_words(plan_of(np.inf).predicted) == (
        "unbounded (the poses leave some parameters undetermined)")
