"""The kinematics of a robot calibrated with models beyond the geometry: the drive and
compliance models its parameters hold, and its forward and inverse kinematics with them.

Displacements in mm, poses bTp (4, 4) in the base frame. The drive model
(engine/robot/drive_model.py) maps commands to carriage positions, given the order
they are driven in; the compliance model (engine/robot/compliance.py) shortens
each link under the platform's load, which the forward kinematics solves by
fixed-point iteration (:data:`LOADED_ITERATIONS`).
"""

import numpy as np

from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.compliance import (ComplianceModel,
                                                          length_change_to_displacement)
from ThreePlanesWorkbench.engine.robot.drive_model import DriveModel, last_directions

#: Iterations of the loaded forward kinematics (the shortening's change with the pose
#: is 1e-4 of it per iteration).
LOADED_ITERATIONS = 3


def models_of(params):
    """(DriveModel or None, ComplianceModel or None) a parameters file holds (added keys)."""
    drive = compliance = None
    if "drive_model" in params.extra:
        drive = DriveModel.from_dict(params.extra["drive_model"])
    if "compliance_model" in params.extra:
        compliance = ComplianceModel.from_dict(params.extra["compliance_model"])
    return drive, compliance


def model_inverse_kinematics(params, T, drive=None, compliance=None, start=None, up=None):
    """Commands (K, 6) that put the robot with these models at poses T (K, 4, 4), driven in
    row order from where it stands (``start``, ``up``: :meth:`DriveModel.commands_for`;
    default home): the rigid IK, the loaded links' shift, the drive's inverse.

    Returns ``(commands, consistent)`` (:meth:`DriveModel.commands_for`; all True
    without a drive model).
    """
    T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
    rigid = kinematics.inverse_kinematics(params, T)
    carriage = rigid
    if compliance is not None:
        delta = compliance.shortening(params, T)
        # The loaded link closes where the rigid one would need ``shift`` more.
        carriage = rigid - length_change_to_displacement(params, T, rigid, delta)
    if drive is None:
        return carriage, np.ones(carriage.shape, dtype=bool)
    return drive.commands_for(carriage, start, up)


def model_forward_kinematics(params, commands, drive=None, compliance=None):
    """Poses (K, 4, 4) of commands (K, 6) driven in row order from home, with the models."""
    commands = np.atleast_2d(np.asarray(commands, dtype=float))
    c = commands if drive is None else drive.carriage(commands, last_directions(commands))
    T = kinematics.forward_kinematics(params, c)
    if compliance is not None:
        for _ in range(LOADED_ITERATIONS):
            shift = length_change_to_displacement(params, T, c, compliance.shortening(params, T))
            T = kinematics.forward_kinematics(params, c + shift, T0=T)
    return T


__all__ = ["models_of", "model_inverse_kinematics", "model_forward_kinematics",
           "LOADED_ITERATIONS"]
