"""A Result object's report data (``report.html.ReportData``), from its stored properties.

Everything comes from the Result's properties, so a saved document's report can be
written again (``report.html.write_report``, ``usecases.result_export``).
"""

import json

import numpy as np

from ThreePlanesWorkbench.document.kinds import require_kind
from ThreePlanesWorkbench.document.objects import ResultProxy
from ThreePlanesWorkbench.document.session_contents import result_nominal, result_parameters


def result_report_data(result, title=None):
    """A :class:`~ThreePlanesWorkbench.report.html.ReportData` of a Result object.

    Everything comes from the Result's properties, so a saved document's
    report can be written again (``report.html.write_report``).
    """
    # Late on purpose: report.html loads matplotlib (seconds), needed only for a report.
    from ThreePlanesWorkbench.report.html import ReportData
    require_kind(result, ResultProxy.Type)
    errors = json.loads(result.PoseErrorsJson)
    identified = result_parameters(result)
    nominal = result_nominal(result)
    kind = errors["kind"]
    return ReportData(nominal=nominal, identified=identified,
                      errors_before=np.array(errors["before"], dtype=float).reshape(-1, 6),
                      errors_after=np.array(errors["after"], dtype=float).reshape(-1, 6),
                      std=np.array(result.StandardDeviations, dtype=float),
                      pose_numbers=np.array(errors["pose_numbers"]),
                      title=title or f"ThreePlanes calibration: {result.Label}",
                      method=result.Method,
                      pose_label="verification pose" if kind == "verification"
                      else "calibration pose",
                      summary={"document": result.Document.Name, "pose errors": kind})
