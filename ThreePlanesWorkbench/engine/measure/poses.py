"""Relative poses bTp(k) = inverse(mTp(home)) . mTp(k) (paper eqn 6), and which poses are home.

The home frame is the rotation mean (scipy's ``Rotation.mean``, the chordal L2
mean of the quaternions) and the arithmetic mean origin of every home
measurement; the base frame {b} is that mean home platform frame. Frames in
the CMM frame {m}, mm.
"""

import numpy as np
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames_of
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, make_transform
from ThreePlanesWorkbench.core.errors import InputError


def mean_transform(T):
    """Mean of rigid transforms (K, 4, 4): rotation mean (as rotations) and mean translation."""
    T = np.asarray(T, dtype=float)
    if len(T) == 1:
        return T[0].copy()          # no quaternion round trip for a single frame
    R = Rotation.from_matrix(T[:, :3, :3]).mean().as_matrix()
    return make_transform(R, T[:, :3, 3].mean(axis=0))


def relative_poses(mTp, is_home):
    """Relative poses bTp(k) = inverse(mTp(home)) . mTp(k) (paper eqn 6, bTp(home) = I).

    Parameters
    ----------
    mTp : array (K, 4, 4)
        Measured platform frames in {m}.
    is_home : array (K,) of bool
        The home measurements (zero motor displacements); several are
        averaged as rotations (``Rotation.mean``) and translations.

    Returns
    -------
    ndarray (K, 4, 4)
        bTp(k), with the base frame {b} = the mean home platform frame.
    """
    mTp = np.asarray(mTp, dtype=float)
    is_home = np.asarray(is_home, dtype=bool)
    if is_home.shape != mTp.shape[:1]:
        raise ValueError(f"is_home has shape {is_home.shape}, expected ({len(mTp)},)")
    if not is_home.any():
        raise InputError("no home measurement (a pose at zero motor displacements, e.g. pose 0)")
    home = mean_transform(mTp[is_home])
    out = invert_transform(home) @ mTp
    if is_home.sum() == 1:
        out[is_home] = np.eye(4)    # exactly, not R^T R to round-off
    return out

def home_poses(poses, motors=None, zero_tolerance=0.0):
    """Which of ``poses`` are home measurements: pose 0, and every pose whose motor
    displacements are all zero (``motors`` = ``{pose: h (6,)}``, mm) when given."""
    poses = list(poses)
    is_home = np.array([p == 0 for p in poses])
    if motors is not None:
        for k, p in enumerate(poses):
            if p in motors and np.all(np.abs(np.asarray(motors[p])) <= zero_tolerance):
                is_home[k] = True
    return is_home


def measured_relative_poses(measurements, poses, is_home, diagnostics=None):
    """bTp(k) (K, 4, 4) of ``poses`` by the three-planes method (eqns 5 and 6)."""
    return relative_poses(measured_frames_of(measurements, poses, diagnostics), is_home)
