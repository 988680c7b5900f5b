"""A calibration's outcome in words (usecases/calibration_summary.py): the calibrate
command's line and the Calibrate panel's predicted error at new poses."""
import types

from ThreePlanesWorkbench.core.units import REPORT_LENGTH_UNIT
from ThreePlanesWorkbench.usecases.calibration_summary import (ARC_MINUTES, calibration_summary,
                                                               predicted_at_new_poses_text,
                                                               predicted_error_words)

PREDICTION = {"position_um": 1.23456, "angle_arcmin": 0.098765, "poses": 200}


def test_the_predicted_error_in_the_units_asked_with_no_space_before_an_apostrophe():
    assert predicted_error_words(PREDICTION, REPORT_LENGTH_UNIT, ARC_MINUTES, 3) == ("1.23 um",
                                                                             "0.0988'")
    assert predicted_error_words(PREDICTION, ("mm", 1.0), ("deg", 1.0), 4) == (
        "0.001235 mm", "0.001646 deg")


def test_the_panels_prediction_text_in_the_units_shown():
    assert predicted_at_new_poses_text(PREDICTION, ("um", 1000.0), ("'", 60.0)) == (
        "Predicted at new poses in the calibrated range (from the parameters' covariance): "
        "1.235 um position, 0.09877' angle, RMS per axis (as Table II's x, y, z and phi, "
        "theta, psi) over 200 poses.")
    assert "0.001235 mm position, 0.001646 deg angle" in predicted_at_new_poses_text(
        PREDICTION, ("mm", 1.0), ("deg", 1.0))
    assert predicted_at_new_poses_text({"position_um": None, "note": "not predictable: "
                                        "only 39 of 57"}, ("um", 1000.0), ("'", 60.0)) == (
        "At new poses: not predictable: only 39 of 57.")
    assert predicted_at_new_poses_text(None, ("um", 1000.0), ("'", 60.0)) == ""


def test_the_commands_line_for_the_full_method():
    result = types.SimpleNamespace(
        poses=[0] * 21, outliers=[1, 2], params=types.SimpleNamespace(extra={}),
        statistics={"residual_rms_um": 0.91234, "predicted_pose_error": PREDICTION,
                    "adequacy": {"noise_um": 1.0, "sigma_um": 0.95, "fits": True}})
    assert calibration_summary(result) == (
        "21 poses; probe-point residual RMS 0.912 um, 2 point(s) left out; predicted at new "
        "poses in the calibrated range 1.23 um, 0.0988'; model geometric: sigma 0.95 um "
        "against the CMM's 1 um (fits)")
