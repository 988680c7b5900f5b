"""The embedded default robot: a six-track parallel robot with parallel vertical tracks.

Six tracks parallel to Z_b, in three pairs 120 deg apart; the carriage joints
B_i lie on a circle of radius 100 mm at 120k +- 10 deg, the platform joints
P_i on a circle of radius 60 mm at 120k +- 50 deg, 20 mm
below the platform frame's origin (the common point of the three planes).
Links are 95 mm long. At home (h = 0) the platform frame coincides with the
base frame (SPEC.md section 1), so B_i sits on its track where
|P_i - B_i| = l_i. The scaled 6x6 kinematic Jacobian at home has a condition
number of about 1.5, far from singular. Strokes are +-40 mm.
"""

import numpy as np

from ThreePlanesWorkbench.engine.robot.params import RobotParameters

BASE_RADIUS = 100.0       # mm, circle of the carriage joints
PLATFORM_RADIUS = 60.0    # mm, circle of the platform joints
BASE_HALF_ANGLE = 10.0    # deg, each pair of tracks at 120k +- this
PLATFORM_HALF_ANGLE = 50.0  # deg, each pair of platform joints at 120k +- this
PLATFORM_JOINT_Z = -20.0  # mm, platform joints below the frame origin
LINK_LENGTH = 95.0        # mm
STROKE = (-40.0, 40.0)    # mm


def default_nominal():
    """The nominal parameters of the embedded default robot (home closes exactly)."""
    P, B = [], []
    for k in range(3):
        for side in (-1.0, 1.0):
            a = np.radians(120.0 * k + side * BASE_HALF_ANGLE)
            b = np.radians(120.0 * k + side * PLATFORM_HALF_ANGLE)
            P.append([PLATFORM_RADIUS * np.cos(b), PLATFORM_RADIUS * np.sin(b), PLATFORM_JOINT_Z])
            B.append([BASE_RADIUS * np.cos(a), BASE_RADIUS * np.sin(a), 0.0])
    P, B = np.array(P), np.array(B)
    u = np.tile([0.0, 0.0, 1.0], (6, 1))
    horizontal = np.linalg.norm(P[:, :2] - B[:, :2], axis=1)
    # Carriage below the platform joint, at the height that closes the link.
    B[:, 2] = P[:, 2] - np.sqrt(LINK_LENGTH ** 2 - horizontal ** 2)
    return RobotParameters(P, B, u, np.full(6, LINK_LENGTH), stroke=np.tile(STROKE, (6, 1)))
