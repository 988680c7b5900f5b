"""Calibration with a model of the robot: the geometry, or with drive and compliance terms.

:func:`calibrate_model` runs :func:`engine.calibrate.calibration.calibrate` (the
full method) with the terms of ``model`` (``"geometric"``, ``"drive"``,
``"compliance"``, ``"drive,compliance"``; engine/identify/models.py),
adds the CMM's drift when the data hold several home measurements at
different times, keeps the unknowns the data show
(engine/calibrate/term_selection.py), keeps the identified
models in the parameters as added JSON keys (``drive_model``,
``compliance_model``; SPEC: readers ignore unknown keys) and their predicted
accuracy at new poses (``accuracy_prediction.predicted_accuracy_model``), and
checks the model's adequacy (engine/identify/adequacy.py): the one-line
warning, the figures under ``statistics["adequacy"]``.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import Diagnostics, gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.calibrate.accuracy_prediction import predicted_accuracy_model
from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.calibrate.term_selection import selected_fit
from ThreePlanesWorkbench.engine.identify.adequacy import assess
from ThreePlanesWorkbench.engine.identify.models import (ExtendedModel, ModelTerms, motion_state,
                                                         parse_model, term_results)
from ThreePlanesWorkbench.engine.identify.point_data import gather_points
from ThreePlanesWorkbench.engine.identify.unknowns import track_parametrisation


def calibrate_model(nominal, measurements, motors, model="geometric", screw_pitch_mm=None,
                    harmonics=1, gravity=None, cmm_noise_um=None, method="full",
                    progress=None, motors_source=None, nominal_source=None,
                    select_terms=True, diagnostics=None):
    """Calibrate with ``model`` and check its adequacy; returns the CalibrationResult.

    ``motors`` is ``(pose_numbers, h)`` in the order driven (SPEC.md section 2).
    ``screw_pitch_mm`` is required by the drive term, ``gravity`` (3,) in {b} by the
    compliance term; ``harmonics`` 1 or 2 of the lead error; ``cmm_noise_um`` the
    CMM's noise (um) for the adequacy test (default: the plane fits' own scatter).
    With ``select_terms``, a group of a term's unknowns (a motor's scale, lead
    error or backlash; the compliance term; the drift) the data do not show
    (Wald test, p > :data:`.term_selection.SELECT_P`) is fixed at zero and the
    fit repeated: an unknown the robot does not have only adds its variance
    (measured: an unselected drive term costs 30 % at new poses on a robot without
    drive errors). The result's ``diagnostics`` (also given to ``diagnostics``) are the
    final fit's, the selection's and the adequacy check's.
    """
    diagnostics = gathering(diagnostics)
    try:
        terms = parse_model(model)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if "drive" in terms and not (screw_pitch_mm and screw_pitch_mm > 0):
        raise InputError("--model drive needs the screw pitch (--screw-pitch MM, positive)")
    if "compliance" in terms and gravity is None:
        raise InputError("--model compliance needs gravity's direction in the base frame "
                         "(--gravity GX,GY,GZ; the paper's set-up is 0,-1,0)")
    if harmonics not in (1, 2):
        raise InputError(f"--harmonics {harmonics}: the lead error has 1 or 2 harmonics")
    if gravity is not None:
        g = np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)) or not np.linalg.norm(g) > 0:
            raise InputError(f"--gravity {gravity}: three numbers, not all zero")
        gravity = g / np.linalg.norm(g)
    if method != "full" and terms:
        raise InputError(f"--model {model} needs the full method (--method full)")
    chosen = {}

    def extension_for(poses, is_home):
        up, tau = motion_state(motors, poses)
        drift = bool(np.count_nonzero(is_home) >= 2 and np.ptp(tau[is_home]) > 0)
        chosen["terms"] = ModelTerms(up, tau, pitch_mm=screw_pitch_mm if "drive" in terms
                                     else None, harmonics=harmonics,
                                     gravity=gravity if "compliance" in terms else None,
                                     drift=drift, mask=chosen.get("mask"))
        return chosen["terms"] if chosen["terms"].count else None

    def run(found):
        return calibrate(nominal, measurements, motors, method=method, progress=progress,
                         motors_source=motors_source, nominal_source=nominal_source,
                         extension_for=extension_for if method == "full" else None,
                         diagnostics=found)

    def run_recorded(mask):
        chosen["mask"] = mask
        found = Diagnostics()
        return run(found), found, chosen["terms"]

    fixed = []
    if method != "full" or not terms or not select_terms:
        result = run(diagnostics)
    else:
        result, chosen["terms"], fixed = selected_fit(run_recorded, diagnostics)
    result.diagnostics = diagnostics
    if method != "full":
        return result
    fit = result.details
    terms_used = chosen["terms"]
    # The motion order and terms of the fit: the prediction at new poses needs them.
    result.model_terms = terms_used
    name = ",".join(terms_used.names()[:2]) if terms_used.count else "geometric"
    if fixed and not terms_used.count:
        result.statistics["model"] = {"fixed_at_zero": fixed}
    if terms_used.count:
        summary, keys = term_results(terms_used, fit.unknowns, fit.unknown_covariance)
        result.params.extra.update(keys)
        result.params.extra["model"] = ",".join(["geometric"] + terms_used.names())
        result.statistics["model"] = summary
        if "drift" in summary:
            diagnostics.warn(
                f"drift: the CMM-to-base transform moved {summary['drift']['size_um']:.2f} um "
                f"over the session (from the {int(np.count_nonzero(terms_used.tau >= 0))} "
                f"poses' times and the repeated home measurements); estimated and removed")
        result.statistics["predicted_pose_error"] = predicted_accuracy_model(result)
    data = fit.points if fit.points is not None else gather_points(measurements, result.poses)
    model_obj = ExtendedModel(terms_used, result.h, data, *track_parametrisation(nominal.u),
                              nominal.stroke)
    model_obj.h = model_obj.effective(fit.unknowns, fit.poses)
    figures, message = assess(model_obj, fit, cmm_noise_um, screw_pitch_mm, name)
    result.statistics["adequacy"] = figures
    if message:
        diagnostics.warn(message)
    result.diagnostics = diagnostics
    return result


__all__ = ["calibrate_model"]
