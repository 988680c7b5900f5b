"""Poses of the digital twin for the tests of the identifiability words and the results
view's content: random poses with some components held at zero, and their motor
displacements (mm) by inverse kinematics."""
import numpy as np

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics


def displacements(params, poses):
    return kinematics.inverse_kinematics(params, pose_to_matrix(np.asarray(poses, float)))


def random_poses(seed, k, zero_columns=()):
    poses = np.random.default_rng(seed).uniform(-1, 1, (k, 6)) * [8, 8, 8, 4, 4, 4]
    poses[:, list(zero_columns)] = 0.0
    return poses
