"""A calibration's outcome exported: its parameters JSON and its HTML report, in one folder."""

import json
import os

from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.formats.atomic import all_or_none, write_text_atomic
from ThreePlanesWorkbench.formats.output_paths import make_folder
from ThreePlanesWorkbench.report.html import write_report
from ThreePlanesWorkbench.report.plots import FIGURES
from ThreePlanesWorkbench.usecases.outputs import check_output_folder

#: The parameters file: what ``calibrate --out`` writes, read by the controller, ``ik``,
#: ``robot session --params`` and Drive the robot.
PARAMETERS_FILE = "parameters.json"
REPORT_FILE = "report.html"
#: Everything an export writes into its folder.
EXPORT_FILES = (PARAMETERS_FILE, REPORT_FILE) + tuple(f for f, _, _, _ in FIGURES)


def export_result(parameters_json, report_data, folder):
    """Write a Result's parameters (``parameters_json``: the SPEC's JSON text with the
    fit's figures) and its report (``report_data``: a ``report.html.ReportData``) into
    ``folder`` as :data:`EXPORT_FILES`.

    The parameters are read back first (a JSON that the controller could not read
    refuses the export), the folder checked, then every file is written or none is.
    Returns ``(parameters path, report path)``.
    """
    RobotParameters.from_dict(json.loads(parameters_json), source="the Result's parameters")
    check_output_folder(folder, EXPORT_FILES)
    make_folder(folder)
    parameters = os.path.join(folder, PARAMETERS_FILE)
    with all_or_none():
        write_text_atomic(parameters, parameters_json.rstrip("\n") + "\n")
        report = write_report(folder, report_data, REPORT_FILE)
    return parameters, report
