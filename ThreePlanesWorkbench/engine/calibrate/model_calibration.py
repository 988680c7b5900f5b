"""Calibration with a model beyond the geometry, and the adequacy check of every calibration.

:func:`calibrate_model` runs :func:`engine.calibrate.calibration.calibrate` (the
full method) with the terms of ``model`` (``"geometric"``, ``"drive"``,
``"compliance"``, ``"drive,compliance"``; engine/identify/models.py),
adds the CMM's drift when the data hold several home measurements at
different times, keeps the identified models in the parameters as added
JSON keys (``drive_model``, ``compliance_model``; SPEC: readers ignore
unknown keys), and checks the model's adequacy (engine/identify/adequacy.py): the
one-line warning, the figures under ``statistics["adequacy"]``.
"""

import numpy as np
from scipy import stats

from ThreePlanesWorkbench.core.diagnostics import Diagnostics, gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.calibrate.accuracy_prediction import (PREDICTION_POSES,
                                                                       accuracy_summary,
                                                                       prediction_poses,
                                                                       unpredictable)
from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.identify.adequacy import assess
from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.identify.models import (ExtendedModel, ModelTerms,
                                                         model_pose_sensitivity, motion_state,
                                                         parse_model, term_results)
from ThreePlanesWorkbench.engine.identify.point_data import gather_points
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS, track_axes
from ThreePlanesWorkbench.engine.robot.drive_model import last_directions
from ThreePlanesWorkbench.engine.robot.error_propagation import predicted_pose_error
from ThreePlanesWorkbench.engine.robot.kinematics import UnreachablePoseError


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
    (Wald test, p > :data:`SELECT_P`) is fixed at zero and the fit repeated:
    an unknown the robot does not have only adds its variance (measured: an
    unselected drive term costs 30 % at new poses on a robot without drive
    errors). The result's ``diagnostics`` (also given to ``diagnostics``) are the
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
        # The full model first; groups of unknowns the data do not show are then fixed
        # at zero and the fit repeated; the messages given are the final fit's.
        final = run_recorded(None)
        layout = final[2]
        full_fit = final[0].details
        mask = significant_terms(final[0].details, layout)
        lo, hi = layout.spans()["compliance"]
        if hi > lo:
            # Bilinear (kappa x centre): the likelihood ratio against the fit without it.
            without = np.ones(layout.layout_count, dtype=bool)
            without[lo:hi] = False
            reduced = run_recorded(without)
            mask[lo:hi] = likelihood_ratio_p(final[0].details, reduced[0].details) < SELECT_P
            if np.array_equal(mask, without):
                final = reduced
        if not mask.all() and not np.array_equal(mask, final[2].active):
            final = run_recorded(mask)
        result = final[0]
        for d in final[1]:
            diagnostics.warn(d.message, d.file, d.line, d.element, kind=d.kind)
        fixed = [label for label, on in zip(layout.layout_labels(), mask) if not on]
        chosen["terms"] = final[2]
        if fixed:
            apart = separable_fractions(full_fit, layout)
            absorbed = [label for label, on, f in zip(layout.layout_labels(), mask, apart)
                        if not on and f < SEPARABLE]
            unseen = [label for label in fixed if label not in absorbed]
            parts = []
            if absorbed:
                parts.append(f"{len(absorbed)} not separable from the geometry (less than "
                             f"{SEPARABLE:.0%} of their effect differs from a change of the "
                             f"geometric parameters: the geometry absorbs them): "
                             + _listed(absorbed))
            if unseen:
                parts.append(f"{len(unseen)} not shown by the data (p > {SELECT_P:g}): "
                             + _listed(unseen))
            diagnostics.warn(f"model: {len(fixed)} of {len(mask)} unknowns beyond the geometry "
                             f"were fixed at zero, " + "; ".join(parts))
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
    model_obj = ExtendedModel(terms_used, result.h, data, *_parametrisation(nominal),
                              nominal.stroke)
    model_obj.h = model_obj.effective(fit.unknowns, fit.poses)
    figures, message = assess(model_obj, fit, cmm_noise_um, screw_pitch_mm, name)
    result.statistics["adequacy"] = figures
    if message:
        diagnostics.warn(message)
    result.diagnostics = diagnostics
    return result


#: A group of unknowns is kept when its test's p-value is below this.
SELECT_P = 0.01


def _listed(labels, shown=6):
    return ", ".join(labels[:shown]) + (", ..." if len(labels) > shown else "")


#: A term whose Jacobian column lies this close to the span of the geometric columns (the
#: fraction of its norm outside it) is not separable from the geometry: on the twin of
#: ``simulate --drive-errors --seed 3 --poses 30`` the scales' columns are 5-8 % outside
#: (their standard deviations 12-20 times those of a separable term), the lead errors'
#: and backlashes' 42-81 %.
SEPARABLE = 0.1


def separable_fractions(fit, terms):
    """Per unknown of the full layout (``terms.layout_count``): the fraction of its
    Jacobian column's norm outside the span of the fit's geometric, frame and plane
    columns (column-scaled, rank to 1e-10); NaN for unknowns not in the fit."""
    J = fit.jacobian
    G = J[:, :UNKNOWNS]
    norms = np.linalg.norm(G, axis=0)
    U, S, _ = np.linalg.svd(G / np.where(norms > 0, norms, 1.0), full_matrices=False)
    Q = U[:, :int(np.sum(S > S[0] * 1e-10))]
    out = np.full(terms.layout_count, np.nan)
    for k, j in enumerate(np.flatnonzero(terms.active)):
        c = J[:, UNKNOWNS + k]
        size = np.linalg.norm(c)
        if size > 0:
            out[j] = np.linalg.norm(c - Q @ (Q.T @ c)) / size
    return out


def likelihood_ratio_p(larger, smaller):
    """p-value of the F test of the residual decrease from the fit ``smaller`` to the fit
    ``larger`` (FullFit each, the latter with more unknowns)."""
    extra = max(smaller.dof - larger.dof, 1)
    ssr_l, ssr_s = larger.sigma ** 2 * larger.dof, smaller.sigma ** 2 * smaller.dof
    F = max(ssr_s - ssr_l, 0.0) / extra / (ssr_l / larger.dof)
    return float(stats.f.sf(F, extra, larger.dof))


#: A group whose Jacobian columns are all below this fraction of the largest one is not
#: excited by the poses.
NOT_EXCITED = 1e-12


def significant_terms(fit, terms):
    """Mask (full layout) of the groups (:meth:`ModelTerms.groups`) whose estimates differ
    from zero significantly: Wald test theta^T C^-1 theta / p against F(p, dof)."""
    layout = np.flatnonzero(terms.active)          # full-layout index of each unknown
    where = {int(j): UNKNOWNS + k for k, j in enumerate(layout)}
    mask = terms.active.copy()
    reference = float(np.linalg.norm(fit.jacobian, axis=0).max())
    for _, entries in terms.groups():
        idx = [where[j] for j in entries if j in where]
        if not idx:
            continue
        if not np.any(np.linalg.norm(fit.jacobian[:, idx], axis=0) > NOT_EXCITED * reference):
            # Columns of zeros (a motor that never moved): nothing to estimate, and the
            # fit's round-off (1e-15 over a variance of 1e-33) is no evidence.
            mask[entries] = False
            continue
        theta = fit.unknowns[idx]
        C = fit.unknown_covariance[np.ix_(idx, idx)]
        statistic = float(theta @ np.linalg.pinv(C) @ theta) / len(idx)
        if stats.f.sf(statistic, len(idx), max(fit.dof, 1)) > SELECT_P:
            mask[entries] = False
    return mask


def _parametrisation(nominal):
    u0 = nominal.u / np.linalg.norm(nominal.u, axis=1, keepdims=True)
    dominant, free = track_axes(u0)
    return dominant, free, np.sign(u0[np.arange(6), dominant])


def predicted_accuracy_model(result, count=PREDICTION_POSES, seed=0):
    """The extended model's predicted RMS error at new poses (as
    accuracy_prediction.predicted_accuracy: the same poses of the calibrated range, reachable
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
    """Predicted pose error (``error_propagation.PoseErrorPrediction``, mm and rad) at ``desired``
    (K, 4, 4) driven in order from home with the model's inverse, from the fit's
    covariance; None if unreachable. ``result`` is a :func:`calibrate_model` result."""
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
    dominant, free, signs = _parametrisation(result.params)
    model = ExtendedModel(held, commands, None, dominant, free, signs)
    G = model_pose_sensitivity(model, fit.unknowns, desired)
    return predicted_pose_error(fit.unknown_covariance, G)


__all__ = ["calibrate_model", "predicted_accuracy_model", "pose_error_prediction"]
