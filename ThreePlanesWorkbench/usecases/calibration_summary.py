"""A calibration's outcome in one line (the ``calibrate`` command prints it): the fit's
residual (um) and points left out, or the poses' fit (um, arc-minutes); what it predicts
at new poses; and the model's sigma against the CMM's noise.
"""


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
                    else f"; predicted at new poses in the calibrated range "
                         f"{predicted['position_um']:.3g} um, {predicted['angle_arcmin']:.3g}'")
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
