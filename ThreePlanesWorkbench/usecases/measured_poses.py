"""The measured poses of a campaign: probe points -> planes -> platform frames -> each
pose bTp(k) relative to home (or mTp(k) in the CMM frame), and their propagated standard
uncertainties.

Poses in mm and degrees (x, y, z, phi, theta, psi; SPEC.md sections 1-3). Home
measurements are pose 0 and, given motor displacements, every pose whose displacements
are all zero; several are averaged as rotations. The ``frames`` command writes them.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.poses import home_poses, relative_poses
from ThreePlanesWorkbench.engine.measure.pose_uncertainty import (pose_covariances,
                                                                  pose_standard_uncertainties)
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose
from ThreePlanesWorkbench.formats.tables import read_motors


def measured_poses(measurements, motors_file=None, absolute=False, uncertainty=False,
                   sigma=None, diagnostics=None):
    """``(poses, vectors (N, 6), u (N, 6) or None)`` of ``measurements`` (planes required).

    ``motors_file``, a motors CSV (``pose,h1..h6``, mm; read once the frames are found),
    marks its all-zero poses as home too; ``absolute``
    gives mTp(k) instead of bTp(k); ``uncertainty`` asks for the standard uncertainties
    (mm, deg) for a probe noise ``sigma`` (mm; None: pooled from the planes' residuals),
    warning when the noise is unknown. Diagnostics go to ``diagnostics``, or are issued as
    ``ThreePlanesWarning`` when it is None. InputError when no pose is home.
    """
    diagnostics = collector(diagnostics)
    fits = measured_planes(measurements, diagnostics=diagnostics)
    frames = frames_from_fits(fits, measurements, diagnostics)
    poses = list(frames)
    motors = None
    if motors_file:
        motor_poses, h = read_motors(motors_file)
        motors = dict(zip(motor_poses.tolist(), h))
    is_home = home_poses(poses, motors)
    mTp = np.stack([frames[p] for p in poses])
    if absolute:
        T = mTp
    elif not is_home.any():
        raise InputError("no home measurement: pose 0 is missing" +
                         ("" if motors_file else " (give --motors to mark poses at "
                          "zero displacements as home)"),
                         file=", ".join(sorted({p.source for p in measurements.planes
                                                if p.source})) or None)
    else:
        T = relative_poses(mTp, is_home)
    u = None
    if uncertainty:
        cov = pose_covariances(fits, frames, is_home, sigma=sigma, absolute=absolute)
        u = pose_standard_uncertainties(cov)
        if not np.all(np.isfinite(u)):
            diagnostics.warn("the probe noise is unknown (planes of 3 points or fitted "
                             "features only; give --sigma): uncertainties written as nan")
    return poses, matrix_to_pose(T), u
