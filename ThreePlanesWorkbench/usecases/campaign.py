"""A campaign calibrated: the robot identified from its files, and the result written."""

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.formats.tables import read_motors
from ThreePlanesWorkbench.usecases.campaign_points import read_campaign_points
from ThreePlanesWorkbench.usecases.outputs import check_outputs_spare_inputs
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters, write_result


def calibrate_campaign(points, motors, nominal, out=None, method="full", plane_map=None,
                       units=None, pose=None, model="geometric", screw_pitch_mm=None,
                       harmonics=1, gravity=None, cmm_noise_um=None, pattern=None,
                       progress=None, diagnostics=None, skip_unmapped=False,
                       read_progress=None):
    """Identify the robot from a campaign's files and write the result.

    ``points`` (list of files or folders), ``motors`` (motors CSV) and
    ``nominal`` (parameters JSON) are read, the robot calibrated by ``method``
    with the terms of ``model`` (``engine.calibrate.model_calibration.calibrate_model``:
    ``screw_pitch_mm``, ``harmonics``, ``gravity``, ``cmm_noise_um``) and, when
    ``out`` is given, the result written there as the SPEC's JSON
    with the fit's figures, and with ``pattern`` the model adequacy's residual
    pattern figure beside it: both or neither, and only once the whole
    calibration succeeded. Returns the
    :class:`~ThreePlanesWorkbench.engine.identify.calibration_result.CalibrationResult`
    with every diagnostic of the reading and of the fit (also given to
    ``diagnostics``). Bad input raises ``InputError`` naming file and line;
    ``skip_unmapped`` as :func:`read_campaign_points`; ``read_progress(bytes read,
    total bytes or None)`` is told as the points are read.
    """
    diagnostics = gathering(diagnostics)
    check_outputs_spare_inputs([out, pattern], list(points) + [motors, nominal])
    nominal_params = read_parameters(nominal, diagnostics=diagnostics)
    table = read_motors(motors)
    measurements = read_campaign_points(points, plane_map, units, pose, diagnostics,
                                        progress=read_progress,
                                        skip_unmapped=skip_unmapped)
    result = calibrate_model(nominal_params, measurements, table, model=model,
                             screw_pitch_mm=screw_pitch_mm, harmonics=harmonics,
                             gravity=gravity, cmm_noise_um=cmm_noise_um, method=method,
                             progress=progress, motors_source=motors, nominal_source=nominal,
                             diagnostics=diagnostics)
    figure = result.statistics.get("adequacy", {}).get("pattern")
    if pattern and figure is None:
        raise InputError("--pattern: the residual pattern comes from the full method "
                         "(--method full)")
    with all_or_none():
        if pattern:
            # matplotlib loads late, on purpose: only a pattern figure needs it.
            from ThreePlanesWorkbench.report.plots import PATTERN_FIGURE, plot_model_pattern
            plot_model_pattern(figure, pattern, title=PATTERN_FIGURE[1].split(":")[0])
        if out:
            write_result(out, result)
    result.diagnostics = diagnostics
    return result
