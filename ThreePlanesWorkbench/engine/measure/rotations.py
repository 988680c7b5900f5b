"""Rotations, poses and homogeneous transforms in the SPEC's RPY convention.

Pose vector: ``[x, y, z, phi, theta, psi]`` (mm; degrees unless
``degrees=False``) of a transform ``T`` with rotation
``R = Rz(phi) @ Ry(theta) @ Rx(psi)``. The matrix printed in the paper
(section IV.B) has sign errors in its third column; this product is the
definition. In scipy's terms it is the *intrinsic* ``"ZYX"`` sequence with
angles ``[phi, theta, psi]``.

Every function is vectorised over leading axes.
"""

import numpy as np
from scipy.spatial.transform import Rotation

_SEQUENCE = "ZYX"  # intrinsic: R = Rz(phi) Ry(theta) Rx(psi)


def rpy_to_matrix(angles, degrees=True):
    """Rotation matrices ``(..., 3, 3)`` from ``(..., 3)`` angles ``phi, theta, psi``."""
    angles = np.asarray(angles, dtype=float)
    flat = angles.reshape(-1, 3)
    R = Rotation.from_euler(_SEQUENCE, flat, degrees=degrees).as_matrix()
    return R.reshape(angles.shape[:-1] + (3, 3))


def matrix_to_rpy(R, degrees=True):
    """Angles ``(..., 3)`` = ``phi, theta, psi`` of rotation matrices ``(..., 3, 3)``.

    theta lies in [-90, 90] deg, phi and psi in (-180, 180]. Closed form from
    the matrix elements with ``atan2``, so it stays exact up to theta = +-90 deg;
    at exactly +-90 deg (gimbal lock) only phi - psi (or phi + psi) is defined
    and psi is set to 0.
    """
    R = np.asarray(R, dtype=float)
    r00, r10, r20 = R[..., 0, 0], R[..., 1, 0], R[..., 2, 0]
    r21, r22 = R[..., 2, 1], R[..., 2, 2]
    cos_theta = np.hypot(r00, r10)
    theta = np.arctan2(-r20, cos_theta)
    # Away from gimbal lock phi and psi come from the first column and last row.
    phi = np.arctan2(r10, r00)
    psi = np.arctan2(r21, r22)
    locked = cos_theta < 1e-12
    if np.any(locked):
        # R = Rz(phi) Ry(+-90) Rx(0): phi from the second row/column block.
        r01, r11 = R[..., 0, 1], R[..., 1, 1]
        phi = np.where(locked, np.arctan2(-r01, r11), phi)
        psi = np.where(locked, 0.0, psi)
    angles = np.stack([phi, theta, psi], axis=-1)
    return np.degrees(angles) if degrees else angles


def pose_to_matrix(pose, degrees=True):
    """Homogeneous transforms ``(..., 4, 4)`` from pose vectors ``(..., 6)``."""
    pose = np.asarray(pose, dtype=float)
    T = np.zeros(pose.shape[:-1] + (4, 4))
    T[..., :3, :3] = rpy_to_matrix(pose[..., 3:6], degrees=degrees)
    T[..., :3, 3] = pose[..., :3]
    T[..., 3, 3] = 1.0
    return T


def matrix_to_pose(T, degrees=True):
    """Pose vectors ``(..., 6)`` from homogeneous transforms ``(..., 4, 4)``."""
    T = np.asarray(T, dtype=float)
    return np.concatenate([T[..., :3, 3], matrix_to_rpy(T[..., :3, :3], degrees)], axis=-1)


def invert_transform(T):
    """Inverse of rigid transforms ``(..., 4, 4)``, using R^T (no general inverse)."""
    T = np.asarray(T, dtype=float)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    inv = np.zeros_like(T)
    inv[..., :3, :3] = Rt
    inv[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    inv[..., 3, 3] = 1.0
    return inv


def make_transform(R, t):
    """Homogeneous transforms from rotations ``(..., 3, 3)`` and translations ``(..., 3)``."""
    R = np.asarray(R, dtype=float)
    t = np.asarray(t, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], t.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = t
    T[..., 3, 3] = 1.0
    return T
