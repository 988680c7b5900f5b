"""A Result's results-view content, from what the document keeps (a saved document too).

Everything comes from the Result's stored properties (its parameters, nominal, pose
errors and identifiability JSON) and, for the poses that would help, the motor
displacements of the poses it used from its session's measurements: nothing from the
calibration's objects in memory, so a reopened document shows the same view.
"""

import json

import numpy as np

from ThreePlanesWorkbench.core.units import REPORT_ANGLE_UNIT, REPORT_LENGTH_UNIT
from ThreePlanesWorkbench.document.session_contents import (result_nominal, result_parameters,
                                                           session_motors)
from ThreePlanesWorkbench.document.kinds import kind_of, require_kind
from ThreePlanesWorkbench.document.objects import ResultProxy, SessionProxy, VerificationProxy
from ThreePlanesWorkbench.usecases.results_content import results_content


def result_session(result):
    """The Session holding ``result`` (None when it is not in one)."""
    return next((o for o in result.InList if kind_of(o) == SessionProxy.Type), None)


def result_displacements(result):
    """``(h (K, 6) mm, None)`` of the poses ``result`` used, from its session, or
    ``(None, why not)`` when the session no longer holds them as calibrated."""
    stale = getattr(result, "StaleBecause", "")
    if stale:
        return None, f"the session's measurements changed after this calibration ({stale})"
    session = result_session(result)
    if session is None:
        return None, "this Result is not in a calibration session"
    motors = session_motors(session)
    missing = [p for p in result.PosesUsed if p not in motors]
    if missing:
        return None, (f"the session no longer holds pose{'s' if len(missing) > 1 else ''} "
                      f"{', '.join(map(str, missing[:5]))}{' ...' if len(missing) > 5 else ''}")
    return np.array([motors[p] for p in result.PosesUsed], dtype=float).reshape(-1, 6), None


def result_verifications(result):
    """``(title, before, after)`` of the Verifications of ``result`` in its document (pose
    errors in um and arc-minutes, from their ErrorsJson)."""
    out = []
    for obj in result.Document.Objects:
        if kind_of(obj) == VerificationProxy.Type and obj.Result == result:
            errors = json.loads(obj.ErrorsJson)
            out.append((f"{obj.Label}: {len(obj.Poses)} verification poses",
                        errors["before"], errors["after"]))
    return out


def result_content(result, length_unit=REPORT_LENGTH_UNIT, angle_unit=REPORT_ANGLE_UNIT):
    """``usecases.results_content.ResultsContent`` of a Result object."""
    require_kind(result, ResultProxy.Type)
    errors = json.loads(result.PoseErrorsJson)
    h, why_not = result_displacements(result)
    return results_content(
        title=result.Label,
        nominal=result_nominal(result), identified=result_parameters(result),
        std=np.array(result.StandardDeviations, dtype=float),
        before=errors["before"], after=errors["after"], pose_numbers=errors["pose_numbers"],
        pose_label=("verification pose" if errors["kind"] == "verification"
                    else "calibration pose"),
        identifiability=json.loads(result.IdentifiabilityJson or "{}"),
        statistics=json.loads(result.StatisticsJson or "{}"),
        h=h, length_unit=length_unit, angle_unit=angle_unit, missing_h_reason=why_not,
        warnings=list(result.Warnings), verifications=result_verifications(result))


__all__ = ["result_content", "result_displacements", "result_session", "result_verifications"]
