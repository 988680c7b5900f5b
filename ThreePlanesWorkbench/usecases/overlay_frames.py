"""The frames a session's overlay draws: each pose as a model predicts it, its measured
frame with the deviation exaggerated, and which poses are shown.

Frames are (4, 4) homogeneous transforms in the base frame {b} (mm), motor
displacements h in mm. Measured frames differ from predicted ones by
micrometres; to make that visible a frame is drawn at
``predicted . exp(factor . log(predicted^-1 . measured))``: the deviation's
translation and rotation vector scaled by the exaggeration factor. The GUI's
session view provider puts these frames on the model (``gui/view_providers.py``).
"""

import numpy as np
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.robot.kinematics import forward_kinematics


def exaggerated(nominal, measured, factor):
    """The frame drawn for ``measured`` next to ``nominal`` with its deviation x ``factor``.

    Parameters
    ----------
    nominal, measured : (4, 4) array
        Frames in the same reference frame (mm).
    factor : float
        1 draws the measured frame itself.
    """
    nominal = np.asarray(nominal, float)
    delta = np.linalg.solve(nominal, np.asarray(measured, float))
    scaled = np.eye(4)
    scaled[:3, :3] = Rotation.from_rotvec(
        factor * Rotation.from_matrix(delta[:3, :3]).as_rotvec()).as_matrix()
    scaled[:3, 3] = factor * delta[:3, 3]
    return nominal @ scaled


def predicted_and_drawn(params, motors, measured, factor):
    """``[(k, predicted bTp, drawn bTp)]`` of the poses whose prediction converged.

    ``params`` (RobotParameters) predict each pose by forward kinematics of its
    motor displacements ``motors`` (N, 6) mm; ``measured`` (N, 4, 4) are the measured
    frames bTp(k); the drawn frame is the measured one with its deviation from the
    prediction x ``factor`` (:func:`exaggerated`). ``k`` indexes the inputs; a pose
    whose forward kinematics does not converge is left out.
    """
    predicted, info = forward_kinematics(params, motors, full_output=True)
    return [(k, bTp, exaggerated(bTp, measured[k], factor))
            for k, (bTp, ok) in enumerate(zip(predicted, info["converged"])) if ok]


def pose_filter(poses, first=0, last=-1, every=1, selected=None):
    """Mask (N,) bool of the poses drawn, for pose numbers ``poses`` (N,) in ascending order.

    Poses numbered ``first`` to ``last`` (``last`` < 0: no upper bound), of those every
    ``every``-th in order starting with the first, and, when ``selected`` is a set of pose
    numbers, only those in it.
    """
    poses = np.asarray(poses, dtype=int)
    in_range = poses >= first
    if last >= 0:
        in_range &= poses <= last
    keep = np.zeros(len(poses), dtype=bool)
    keep[np.flatnonzero(in_range)[::max(int(every), 1)]] = True
    if selected is not None:
        keep &= np.isin(poses, sorted(selected))
    return keep
