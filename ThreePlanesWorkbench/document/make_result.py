"""Make-functions of the ``ThreePlanes::Result`` object: a calibration's outcome stored in
its session with the paper's Table I and Table II spreadsheets and its pose errors (by
default the calibration poses' fit residuals, ``usecases.calibration_pose_errors``), and
Results marked stale when their session's measurements change.
"""

import json

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import sheets
from ThreePlanesWorkbench.document.changes import new_object, recompute_checked, transaction
from ThreePlanesWorkbench.document.kinds import children, require_kind
from ThreePlanesWorkbench.document.objects import ResultProxy, SessionProxy
from ThreePlanesWorkbench.document.session_contents import session_nominal
from ThreePlanesWorkbench.engine.robot.params import link_parameter_labels
from ThreePlanesWorkbench.report import tables
from ThreePlanesWorkbench.usecases.calibration_pose_errors import calibration_pose_errors


def make_result(session, calibration, nominal=None, pose_errors=None, label="Result",
                warnings=()):
    """Store a calibration's outcome in the session: a Result with Table I and Table II.

    ``calibration`` is an ``engine.identify.calibration_result.CalibrationResult``;
    ``nominal`` the parameters it started from (default: the session's).
    ``pose_errors`` is ``{"kind": "verification"|"calibration poses",
    "pose_numbers": [...], "before": (K, 6), "after": (K, 6)}`` in um and
    arc-minutes (``engine.verify.verification.pose_errors``), optionally with
    ``"desired"`` poses (K, 6); by default :func:`calibration_pose_errors`.
    ``warnings`` are the texts of the diagnostics the calibration gave
    (``core.diagnostics.Diagnostic``, ``calibration.diagnostics``; kept in the
    Result's ``Warnings``, shown again with it).
    """
    require_kind(session, SessionProxy.Type)
    nominal = session_nominal(session) if nominal is None else nominal
    errors = calibration_pose_errors(nominal, calibration) if pose_errors is None else pose_errors
    before = np.asarray(errors["before"], dtype=float).reshape(-1, 6)
    after = np.asarray(errors["after"], dtype=float).reshape(-1, 6)
    if before.shape != after.shape or not len(before):
        raise InputError(f"pose errors before {before.shape} and after {after.shape} must be "
                         f"non-empty and of the same shape")
    table_one = tables.table_one_rows(nominal, calibration.params, calibration.std)
    table_two = tables.table_two_rows(before, after)
    data = calibration.to_dict()
    errors_json = {"kind": errors["kind"],
                   "columns": list(tables.POSE_VARIABLES),
                   "units": dict(zip(tables.POSE_VARIABLES, tables.REPORT_UNITS)),
                   "pose_numbers": [int(p) for p in errors.get("pose_numbers",
                                                              range(1, len(before) + 1))],
                   "before": before.tolist(), "after": after.tolist()}
    if errors.get("desired") is not None:
        errors_json["desired"] = np.asarray(errors["desired"], dtype=float).tolist()
    doc = session.Document
    with transaction(doc, "Calibration result"):
        obj = new_object(doc, "App::DocumentObjectGroupPython", ResultProxy, "Result", label)
        obj.ParametersJson = json.dumps(data, indent=2, allow_nan=False)
        obj.NominalJson = nominal.to_json()
        obj.Method = calibration.method
        obj.StandardDeviations = [float(v) for v in calibration.std]
        obj.ParameterLabels = link_parameter_labels()
        obj.PosesUsed = [int(p) for p in calibration.poses]
        obj.Warnings = [str(w) for w in warnings]
        obj.IdentifiabilityJson = json.dumps(data["identifiability"], indent=2)
        ident = data["identifiability"]
        obj.Rank = _number(ident.get("rank"), int)
        obj.Unknowns = _number(ident.get("unknowns"), int)
        obj.Condition = _number(ident.get("condition"), float)
        obj.StatisticsJson = json.dumps(data["statistics"], indent=2)
        obj.OutliersJson = json.dumps(data["outliers"], indent=2)
        obj.PoseErrorsJson = json.dumps(errors_json)
        obj.PoseErrorsKind = errors["kind"]
        obj.RmsBefore = [row[2] for row in table_two]
        obj.RmsAfter = [row[3] for row in table_two]
        obj.TableI = sheets.add_sheet(doc, "TableI", f"{obj.Label} Table I",
                                      sheets.table_one_sheet_cells(table_one))
        obj.TableII = sheets.add_sheet(doc, "TableII", f"{obj.Label} Table II",
                                       sheets.table_two_sheet_cells(table_two, errors["kind"]))
        obj.addObject(obj.TableI)
        obj.addObject(obj.TableII)
        session.addObject(obj)
        recompute_checked(doc, [obj, obj.TableI, obj.TableII])
    return obj


def _number(value, kind):
    """``kind(value)`` for a JSON number, -1 ("not given") otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return kind(-1)
    return kind(value)


#: What a stale Result's label ends with.
STALE_SUFFIX = " (stale)"


def mark_stale(session, reason):
    """Mark the session's Results stale: ``StaleBecause`` says why, the label ends with
    :data:`STALE_SUFFIX` (undone with the step that made them stale)."""
    for result in children(session, ResultProxy.Type):
        if not result.StaleBecause:
            result.StaleBecause = reason
            result.Label = result.Label + STALE_SUFFIX
