"""The kinematics of the SPEC's tables: a motors table's rows -> platform poses, a poses
table's rows -> motor displacements, for a robot's parameters with their drive and
compliance terms (``calibrate --model``).

Motor displacements h in mm from home, poses bTp as (4, 4) transforms (mm). A row no
pose closes, or a pose out of reach, is an ``InputError`` naming the table's file and
line; displacements outside a stroke, and a backlash that no single move can take up,
are diagnostics. The ``fk`` and ``ik`` commands write the results.
"""

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_forward_kinematics,
                                                                   model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.drive_model import last_directions
from ThreePlanesWorkbench.engine.robot.kinematics import (UnreachablePoseError,
                                                          forward_kinematics, outside_stroke_text,
                                                          within_stroke)

#: Link residual (mm) at which a pose counts as solved.
TOLERANCE_MM = 1e-9
MAX_ITERATIONS = 50


def poses_of_motors(params, table, motors_file, params_file, diagnostics):
    """bTp (N, 4, 4) reached at the rows of the motors ``table`` (``read_motors``'s, with its
    lines) of ``motors_file``, for ``params`` of ``params_file``.

    Newton from home (analytic Jacobian, batched). With a drive model or a compliance
    term, the rows are commands driven in order from home (reached moving negative): the
    carriages are where the drive model puts them, the links shortened under the load
    (``model_forward_kinematics``).
    """
    poses, h = table
    for k, j in np.argwhere(~within_stroke(params, h)):
        diagnostics.warn(outside_stroke_text(int(poses[k]), j, h[k, j], params.stroke[j]),
                         file=motors_file, line=table.lines[int(poses[k])])
    try:
        drive, compliance = models_of(params)
    except ValueError as exc:
        raise InputError(str(exc), file=params_file) from None
    carriages = h if drive is None else drive.carriage(h, last_directions(h))
    T, info = forward_kinematics(params, carriages, tol=TOLERANCE_MM, max_iter=MAX_ITERATIONS,
                                 full_output=True)
    failed = np.flatnonzero(~info["converged"])
    if failed.size:
        k = int(failed[0])
        pose = int(poses[k])
        more = f" ({failed.size} such rows)" if failed.size > 1 else ""
        raise InputError(f"pose {pose}: no platform pose closes all six links at these "
                         f"displacements (Newton from home stopped at a link residual of "
                         f"{info['residual'][k]:.3g} mm){more}", file=motors_file,
                         line=table.lines[pose])
    if compliance is not None:
        T = model_forward_kinematics(params, h, drive, compliance)
    return T


def motors_of_poses(params, table, poses_file, params_file, diagnostics):
    """h (N, 6) mm that put the platform at the rows of the poses ``table``
    (``read_poses``'s, with its lines) of ``poses_file``, for ``params`` of ``params_file``.

    Closed form (paper eqn 9, SPEC.md branch rule). With a drive model or a compliance
    term the rows are the order the poses are driven in, from home reached moving
    negative (``model_inverse_kinematics``).
    """
    poses, vectors = table
    try:
        drive, compliance = models_of(params)
    except ValueError as exc:
        raise InputError(str(exc), file=params_file) from None
    try:
        h, consistent = model_inverse_kinematics(params, pose_to_matrix(vectors), drive,
                                                 compliance)
    except UnreachablePoseError as exc:
        pose = int(poses[exc.pose_index])
        why = (f"its platform joint is {exc.shortfall:.4g} mm beyond the link length from "
               f"its track" if np.isfinite(exc.shortfall) else "too far for floating point")
        raise InputError(f"pose {pose} is unreachable: link {exc.link} cannot reach it ({why})",
                         file=poses_file, line=table.lines[pose]) from None
    for k, j in np.argwhere(~consistent):
        diagnostics.warn(f"pose {int(poses[k])}: motor {j + 1} moves less than its backlash "
                         f"from the previous pose, so no single move puts it there; approach "
                         f"it from farther", file=poses_file, line=table.lines[int(poses[k])])
    inside = within_stroke(params, h)
    for k, j in np.argwhere(~inside):
        diagnostics.warn(outside_stroke_text(int(poses[k]), j, h[k, j], params.stroke[j]),
                         file=poses_file, line=table.lines[int(poses[k])])
    return h
