"""The robot's parameters and a calibration's result as the SPEC's JSON files (section 2).

The engine turns these into and out of JSON structures
(``RobotParameters.from_dict``/``to_json``, ``CalibrationResult.to_dict``) and
never opens a file; the files are read here within the readers' limits
(``formats.json_limits.read_json``) and written atomically (``formats.atomic``), so a
failed write leaves nothing half-written.
"""

import json

from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.json_limits import read_json


def read_parameters(path, validate=True, diagnostics=None):
    """The :class:`RobotParameters` of the robot-parameters JSON file at ``path``;
    :class:`~ThreePlanesWorkbench.core.errors.InputError` naming the file for a bad one
    (``validate``: also the geometry's checks, whose warnings go to ``diagnostics``)."""
    return RobotParameters.from_dict(read_json(path), source=path, validate=validate,
                                     diagnostics=diagnostics)


def write_parameters(path, params):
    """Write ``params`` (:class:`RobotParameters`) as the SPEC's JSON file at ``path``."""
    write_text_atomic(path, params.to_json())


def write_result(path, result):
    """Write a calibration's result (``engine.identify.calibration_result.CalibrationResult``):
    the SPEC's parameters JSON with the fit's figures (``result.to_dict()``)."""
    write_text_atomic(path, json.dumps(result.to_dict(), indent=2) + "\n")
