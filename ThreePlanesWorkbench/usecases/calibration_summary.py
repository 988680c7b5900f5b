"""A calibration's outcome in words: the line the ``calibrate`` command prints (the fit's
residual (um) and points left out, or the poses' fit (um, arc-minutes); what it predicts
at new poses; and the model's sigma against the CMM's noise), and the Calibrate panel's
predicted error at new poses in the units it shows.
"""

from ThreePlanesWorkbench.core.units import (ARCMIN_PER_DEG, REPORT_LENGTH_UNIT,
                                             factors_from_report_units)

#: The calibrate command's angle unit (name, factor from degrees): the report's
#: arc-minute written "'" (its length unit is core.units.REPORT_LENGTH_UNIT).
ARC_MINUTES = ("'", ARCMIN_PER_DEG)


def predicted_error_words(prediction, length_unit, angle_unit, digits):
    """``("1.23 um", "0.456'")``: the predicted position (um) and angle (arc-minutes) RMS of
    ``prediction`` in ``length_unit`` (name, factor from mm) and ``angle_unit`` (name,
    factor from degrees), to ``digits`` significant digits; no space before a "'"."""
    length_name, angle_name = length_unit[0], angle_unit[0]
    length_factor, angle_factor = factors_from_report_units(length_unit, angle_unit)
    position = prediction["position_um"] * length_factor
    angle = prediction["angle_arcmin"] * angle_factor
    return (f"{position:.{digits}g} {length_name}",
            f"{angle:.{digits}g}{'' if angle_name == chr(39) else ' '}{angle_name}")


def predicted_at_new_poses_text(prediction, length_unit, angle_unit):
    """The Calibrate panel's words for the full method's predicted error at new poses
    (``statistics["predicted_pose_error"]``), in ``length_unit`` and ``angle_unit`` as
    :func:`predicted_error_words` takes them ('' without a prediction)."""
    if not prediction:
        return ""
    if prediction.get("position_um") is None:
        return f"At new poses: {prediction.get('note', 'not predictable')}."
    position, angle = predicted_error_words(prediction, length_unit, angle_unit, 4)
    return (f"Predicted at new poses in the calibrated range (from the parameters' covariance): "
            f"{position} position, {angle} angle, RMS per axis "
            f"(as Table II's x, y, z and phi, theta, psi) over {prediction.get('poses', 0)} "
            f"poses.")


def calibration_summary(result):
    """One line on how well the calibration fits, and what it predicts at new poses."""
    stats = result.statistics
    if "residual_rms_um" in stats:
        # The full method fits the probe points: its residual is the figure to read.
        quality = (f"probe-point residual RMS {stats['residual_rms_um']:.3g} um, "
                   f"{len(result.outliers)} point(s) left out")
        predicted = stats["predicted_pose_error"]
        # What a verification would show, not the in-sample fit.
        quality += ("; at new poses: " + predicted["note"] if predicted["position_um"] is None
                    else "; predicted at new poses in the calibrated range "
                         + ", ".join(predicted_error_words(predicted, REPORT_LENGTH_UNIT, ARC_MINUTES,
                                                           3)))
    else:
        fit = stats["pose_fit"]["rms"]
        quality = "measured vs model pose RMS (um, '): " + ", ".join(
            f"{k} {v:.3g}" for k, v in fit.items() if v is not None)
    adequacy = stats.get("adequacy")
    if adequacy and adequacy["noise_um"] is not None:
        quality += (f"; model {result.params.extra.get('model', 'geometric')}: sigma "
                    f"{adequacy['sigma_um']:.3g} um against the CMM's {adequacy['noise_um']:.3g} "
                    f"um ({'fits' if adequacy['fits'] else 'does not fit'})")
    return f"{len(result.poses)} poses; {quality}"
