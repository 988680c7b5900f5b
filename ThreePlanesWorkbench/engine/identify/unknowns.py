"""The full method's 57 unknowns: their order and names, and the robot and planes they stand for.

Per link P_i (3), B_i (3) and the two smaller components of u_i (the third
from |u_i| = 1, eqn 7, with the sign of the nominal), the link length being
eliminated by the home closure l_i = |P_i - B_i| (SPEC: the base frame is the
platform frame at home, so FK(h = 0) = I exactly); the CMM frame (six: a small
motion ``(dt, w)`` of the base frame in {b}, ``mTb' = mTb . [exp(w), dt]``, dt in
mm, w in rad); the three plane angles (rad). All three planes pass through the
origin of {p}, and the frame's definition by the planes (SPEC.md section 1)
leaves three numbers free: alpha is z = 0 (``n = (0, 0, 1)``), beta contains the
x axis (``n = (0, cos b, sin b)``, one angle: its *tilt*), gamma passes through
the origin (two angles, azimuth and elevation of its normal).
"""

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.robot.params import RobotParameters

ROBOT_UNKNOWNS = 8 * LINKS          # Px Py Pz Bx By Bz and u's two free components, per link
FRAME_UNKNOWNS = 6                  # the CMM frame: dt (mm), w (rad) of the base frame in {b}
PLANE_UNKNOWNS = 3                  # beta tilt, gamma azimuth, gamma elevation (rad)
UNKNOWNS = ROBOT_UNKNOWNS + FRAME_UNKNOWNS + PLANE_UNKNOWNS
AXES = "xyz"


def unknown_labels(free_axes):
    """Names of the 57 unknowns in words, e.g. ``"link 3 B_z"``, ``"CMM frame x"``.

    ``free_axes`` (6, 2): indices of u's free components per link.
    """
    labels = []
    for i in range(LINKS):
        labels += [f"link {i + 1} {n[0]}_{n[1]}" for n in ("Px", "Py", "Pz", "Bx", "By", "Bz")]
        labels += [f"link {i + 1} u_{AXES[a]}" for a in free_axes[i]]
    labels += [f"CMM frame {a}" for a in ("x", "y", "z")]
    labels += [f"CMM frame rotation about {a}" for a in ("x", "y", "z")]
    labels += ["beta tilt", "gamma azimuth", "gamma elevation"]
    return labels


# -- the robot's unknowns ----------------------------------------------------------------

def track_axes(u):
    """Per link: the index of u's largest component (dependent) and the two free ones."""
    dominant = np.argmax(np.abs(u), axis=1)
    free = np.array([[a for a in range(3) if a != m] for m in dominant])
    return dominant, free


def track_parametrisation(u):
    """``(dominant, free, signs)`` of the track directions ``u`` (6, 3), of any length:
    :func:`track_axes` of the unit directions and the sign of each one's dominant
    component, as :func:`robot_from_unknowns` takes them."""
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    dominant, free = track_axes(u)
    return dominant, free, np.sign(u[np.arange(LINKS), dominant])


def robot_from_unknowns(x, dominant, free, signs, stroke=None):
    """RobotParameters from the 48 robot unknowns (l from the home closure)."""
    v = np.asarray(x[:ROBOT_UNKNOWNS], dtype=float).reshape(LINKS, 8)
    P, B = v[:, 0:3], v[:, 3:6]
    u = np.zeros((LINKS, 3))
    rows = np.arange(LINKS)
    u[rows[:, None], free] = v[:, 6:8]
    # Free components beyond the unit circle make no unit vector: NaN, which the
    # solver treats as a failed step.
    with np.errstate(invalid="ignore"):
        u[rows, dominant] = signs * np.sqrt(1.0 - np.sum(v[:, 6:8] ** 2, axis=1))
    return RobotParameters(P, B, u, np.linalg.norm(P - B, axis=1), stroke=stroke)


def unknowns_from_robot(params, free):
    """The 48 robot unknowns of ``params`` (u normalised, l ignored)."""
    u = params.u / np.linalg.norm(params.u, axis=1, keepdims=True)
    rows = np.arange(LINKS)[:, None]
    return np.hstack([params.P, params.B, u[rows, free]]).ravel()


def to_parameter_vector_map(params, dominant, free):
    """d(60-vector)/d(48 robot unknowns) (60, 48) at ``params``."""
    L = np.zeros((LINKS, 10, LINKS, 8))
    c = (params.P - params.B) / params.l[:, None]
    for i in range(LINKS):
        L[i, 0:3, i, 0:3] = np.eye(3)
        L[i, 3:6, i, 3:6] = np.eye(3)
        um = params.u[i, dominant[i]]
        for slot, a in enumerate(free[i]):
            L[i, 6 + a, i, 6 + slot] = 1.0
            L[i, 6 + dominant[i], i, 6 + slot] = -params.u[i, a] / um
        L[i, 9, i, 0:3] = c[i]
        L[i, 9, i, 3:6] = -c[i]
    return L.reshape(60, ROBOT_UNKNOWNS)


# -- the planes' unknowns ----------------------------------------------------------------

def plane_normals(angles):
    """Normals (3, 3) of alpha, beta, gamma in {p} and their derivatives (3, 3):
    d n_beta / d tilt, d n_gamma / d azimuth, d n_gamma / d elevation."""
    tilt, az, el = angles
    n = np.array([[0.0, 0.0, 1.0],
                  [0.0, np.cos(tilt), np.sin(tilt)],
                  [np.cos(az) * np.cos(el), np.sin(az) * np.cos(el), np.sin(el)]])
    d = np.array([[0.0, -np.sin(tilt), np.cos(tilt)],
                  [-np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), 0.0],
                  [-np.cos(az) * np.sin(el), -np.sin(az) * np.sin(el), np.cos(el)]])
    return n, d


def plane_angles(normals):
    """The three plane angles of normals in {p} (alpha's and beta's x ignored)."""
    nb, ng = normals[1], normals[2] / np.linalg.norm(normals[2])
    return np.array([np.arctan2(nb[2], nb[1]), np.arctan2(ng[1], ng[0]),
                     np.arcsin(np.clip(ng[2], -1.0, 1.0))])


__all__ = ["unknown_labels", "track_axes", "track_parametrisation", "robot_from_unknowns",
           "unknowns_from_robot", "to_parameter_vector_map", "plane_normals", "plane_angles",
           "UNKNOWNS", "ROBOT_UNKNOWNS", "FRAME_UNKNOWNS", "PLANE_UNKNOWNS"]
