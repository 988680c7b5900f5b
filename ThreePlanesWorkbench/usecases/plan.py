"""Plan the poses of a calibration campaign and write them as the SPEC's files.

:func:`plan_poses_to_files` plans for a nominal in memory within limits given and
writes the poses (and their motor displacements) all or none: the Drive the robot
panel's plan. :func:`plan_to_files` is the ``plan`` command's: the nominal from its
file, the limits from its options, every option checked (its messages name them),
and what no plan can overcome told as diagnostics.
"""

import functools

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.plan import planning, workspace
from ThreePlanesWorkbench.engine.plan.design_jacobian import full_method_jacobian
from ThreePlanesWorkbench.engine.plan.drive_planning import order_for_drives
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.formats.tables import write_motors, write_poses
from ThreePlanesWorkbench.motion.safety import parse_stroke
from ThreePlanesWorkbench.usecases.outputs import check_output_files, check_outputs_spare_inputs
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters


def plan_to_files(nominal, count, out, motors_out=None,
                  translation=workspace.DEFAULT_TRANSLATION, rotation=workspace.DEFAULT_ROTATION,
                  stroke=None, max_condition=workspace.DEFAULT_MAX_CONDITION, seed=0,
                  candidates=workspace.DEFAULT_CANDIDATES, random_plans=10,
                  criterion=planning.DEFAULT_CRITERION, noise_um=1.0, points_per_plane=4,
                  model="geometric", screw_pitch_mm=None, harmonics=1, progress=None,
                  diagnostics=None):
    """Choose ``count`` poses (home first) for the nominal of file ``nominal`` and write them.

    ``out`` gets the poses CSV, ``motors_out`` (optional) the nominal's motor
    displacements of them: both files or neither, checked before the planning.
    ``stroke`` is the text ``LO:HI`` (mm, every link) or None for the nominal's
    strokes; ``translation`` (mm) and ``rotation`` (deg) bound every pose
    component; ``noise_um`` and ``points_per_plane`` are the CMM's for the
    predicted error. With ``model`` "drive" (``screw_pitch_mm``, ``harmonics``)
    the poses are ordered for the backlash (``engine.plan.drive_planning``) and
    written in that order. Returns ``(plan, drive)``: the
    :class:`~ThreePlanesWorkbench.engine.plan.planning.Plan` and the drive ordering
    (None for the geometric model); limits no plan can overcome are told to
    ``diagnostics``.
    """
    diagnostics = gathering(diagnostics)
    check_outputs_spare_inputs([out, motors_out], [nominal])
    check_output_files([out, motors_out])  # a refused --motors-out leaves no --out
    if count < 2:
        raise InputError(f"--count {count}: a plan needs at least 2 poses (home and one more)")
    if candidates < 10:
        raise InputError(f"--candidates {candidates}: need at least 10")
    if not (np.isfinite(noise_um) and noise_um > 0):
        raise InputError(f"--noise-um {noise_um:g}: must be a positive number")
    if points_per_plane < 3:
        raise InputError(f"--points-per-plane {points_per_plane}: a plane needs at least 3")
    if random_plans < 0:
        raise InputError(f"--random-plans {random_plans}: must be >= 0")
    if model == "drive" and not (screw_pitch_mm and np.isfinite(screw_pitch_mm)
                                 and screw_pitch_mm > 0):
        raise InputError("--model drive needs the screw pitch (--screw-pitch MM, positive)")
    params = read_parameters(nominal, diagnostics=diagnostics)
    if stroke is not None:
        strokes = parse_stroke(stroke)
    elif params.stroke is not None:
        strokes = params.stroke
    else:
        raise InputError("the nominal has no 'stroke' per link: give --stroke LO:HI (mm)",
                         file=nominal)
    limits = workspace.WorkspaceLimits(translation=translation, rotation=rotation,
                                       stroke=strokes, max_condition=max_condition)
    if count - 1 > candidates:
        raise InputError(f"--count {count} needs at least {count - 1} candidates, "
                         f"not --candidates {candidates}")
    plan, drive = plan_poses_to_files(params, count, limits, out, motors_out, seed=seed,
                                      candidates=candidates, random_plans=random_plans,
                                      criterion=criterion, noise_um=noise_um,
                                      points_per_plane=points_per_plane, model=model,
                                      screw_pitch_mm=screw_pitch_mm, harmonics=harmonics,
                                      progress=progress)
    if plan.identifiable < plan.unknowns:
        diagnostics.warn(f"poses within these limits determine only {plan.identifiable} "
                         f"independent combinations of the {plan.unknowns} unknowns: the "
                         f"calibration will not correct poses outside the limits (widen "
                         f"--translation/--rotation)")
    if not np.isfinite(plan.predicted.position_rms_mm):
        diagnostics.warn(f"{count} poses cannot determine every combination the limits allow; "
                         f"plan more poses")
    if drive is not None and drive.report.rank < drive.report.unknowns:
        unresolved = drive.report.unresolved
        shown = "; ".join(u["phrase"] for u in unresolved[:3]) + (
            f" (and {len(unresolved) - 3} more)" if len(unresolved) > 3 else "")
        diagnostics.warn(f"these poses leave {drive.report.unknowns - drive.report.rank} "
                         f"combination(s) of the drive model undetermined: {shown}; plan more "
                         f"poses or widen the limits")
    return plan, drive


def plan_poses_to_files(params, count, limits, out, motors_out=None, seed=0,
                        candidates=workspace.DEFAULT_CANDIDATES, random_plans=0,
                        criterion=planning.DEFAULT_CRITERION, noise_um=1.0, points_per_plane=4,
                        model="geometric", screw_pitch_mm=None, harmonics=1, progress=None):
    """Plan ``count`` poses (home first) for the RobotParameters ``params`` within the
    ``WorkspaceLimits`` ``limits`` and write them to ``out`` (the SPEC's poses CSV),
    their nominal motor displacements to ``motors_out`` (optional): both or neither.

    ``seed`` seeds the random candidates (``candidates`` of them): the same inputs give
    the same plan. ``random_plans`` random plans of as many poses are predicted for
    comparison (none by default); ``criterion`` "I" or "D"; ``noise_um`` and
    ``points_per_plane`` are the CMM's for the predicted error. With ``model`` "drive"
    (``screw_pitch_mm``, ``harmonics``) the poses are ordered for the backlash
    (``engine.plan.drive_planning``) and written in that order. ``progress(fraction,
    message)`` as the planner calls it. Returns ``(plan, drive)``: the
    :class:`~ThreePlanesWorkbench.engine.plan.planning.Plan` and the drive ordering (None
    for the geometric model).
    """
    jacobian = functools.partial(full_method_jacobian, noise_um=noise_um,
                                 points_per_plane=points_per_plane)
    rng = np.random.default_rng(seed)
    plan = planning.plan_poses(params, count, limits, jacobian, rng=rng,
                               candidates=candidates, random_plans=random_plans,
                               criterion=criterion, progress=progress)
    poses, h, drive = plan.poses, plan.h, None
    if model == "drive":
        drive = order_for_drives(params, plan.h, screw_pitch_mm, harmonics, noise_um,
                                 points_per_plane, rng=rng)
        poses, h = plan.poses[drive.order], plan.h[drive.order]
    # Everything computed: now write both files, or neither.
    pose_numbers = np.arange(count)
    with all_or_none():
        write_poses(out, pose_numbers, poses)
        if motors_out:
            write_motors(motors_out, pose_numbers, h)
    return plan, drive
