"""The paper's verification (IV.B) of a Result kept in the document.

The robot was driven to desired poses twice, with the nominal and with the
Result's parameters (Drive the robot, its Model choice), and the CMM measured
both runs, each with a home measurement (pose 0). :func:`make_verification`
computes both runs' errors reached - desired (``usecases.verify``) and keeps
them as a Verification object with its Table II spreadsheet::

    verification = make_verification(result, "desired.csv", ["nominal-run/"], ["result-run/"])
"""

import json

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import sheets
from ThreePlanesWorkbench.document.changes import new_object, recompute_checked, transaction
from ThreePlanesWorkbench.document.kinds import require_kind
from ThreePlanesWorkbench.document.objects import ResultProxy, VerificationProxy
from ThreePlanesWorkbench.report import tables
from ThreePlanesWorkbench.usecases.verify import verify_campaign


def _session_of(result):
    parents = [o for o in result.InList if getattr(o, "PlaneMap", None) is not None]
    return parents[0] if parents else None


def make_verification(result, desired, before_points, after_points, plane_map=None,
                      label=None, diagnostics=None):
    """Verify ``result``: ``desired`` (poses CSV), ``before_points`` (files or folders
    measured after driving with the nominal), ``after_points`` (with the Result).

    ``plane_map`` defaults to the Result's session's. Everything is read and
    computed first; then one transaction ("Verify <Result>") adds the
    Verification and its Table II sheet to the document. Bad input raises
    ``InputError`` naming file and line, and the document is unchanged.
    """
    require_kind(result, ResultProxy.Type)
    if not before_points or not after_points:
        raise InputError("a verification needs the probe points of both runs: driven with "
                         "the nominal (before) and with the Result (after)")
    session = _session_of(result)
    if plane_map is None and session is not None:
        plane_map = session.PlaneMap or None
    runs = dict(verify_campaign(desired, list(after_points), list(before_points),
                                plane_map=plane_map, diagnostics=diagnostics))
    before, after = runs["before"], runs["after"]
    if list(before.poses) != list(after.poses):
        raise InputError(f"the two runs measured different poses: {before.poses} with the "
                         f"nominal, {after.poses} with the Result", file=desired)
    rows = tables.table_two_rows(before.errors, after.errors)
    doc = result.Document
    with transaction(doc, f"Verify {result.Label}"):
        obj = new_object(doc, "App::DocumentObjectGroupPython", VerificationProxy, "Verification",
                         label or f"Verification of {result.Label}")
        obj.Result = result
        obj.DesiredPoses = str(desired)
        obj.BeforePoints = [str(p) for p in before_points]
        obj.AfterPoints = [str(p) for p in after_points]
        obj.Poses = [int(p) for p in after.poses]
        obj.ErrorsJson = json.dumps({
            "columns": list(tables.POSE_VARIABLES),
            "units": dict(zip(tables.POSE_VARIABLES, tables.REPORT_UNITS)),
            "pose_numbers": [int(p) for p in after.poses],
            "desired": after.desired.tolist(),
            "before": before.errors.tolist(), "after": after.errors.tolist()})
        obj.RmsBefore = [row[2] for row in rows]
        obj.RmsAfter = [row[3] for row in rows]
        obj.TableII = sheets.add_sheet(doc, "TableII", f"{obj.Label} Table II",
                                       sheets.table_two_sheet_cells(rows, "verification poses"))
        obj.addObject(obj.TableII)
        if session is not None:
            session.addObject(obj)
        recompute_checked(doc, [obj, obj.TableII])
    return obj
