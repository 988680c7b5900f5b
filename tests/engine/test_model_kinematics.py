"""A calibrated robot's kinematics with its drive and compliance models."""
import numpy as np

from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_forward_kinematics,
                                                                   model_inverse_kinematics)
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.compliance import ComplianceModel
from ThreePlanesWorkbench.engine.simulate.twin_effects import make_effects_twin


def test_compliance_inverse_and_forward_kinematics_agree():
    twin = make_effects_twin(1)
    comp = ComplianceModel(np.full(6, 0.3), [5.0, -10.0, 20.0], [0.0, -1.0, 0.0])
    desired = pose_to_matrix(twin.random_poses(10, rng=np.random.default_rng(3)))
    commands, _ = model_inverse_kinematics(twin.truth, desired, None, comp)
    np.testing.assert_allclose(model_forward_kinematics(twin.truth, commands, None, comp), desired,
                               atol=1e-9)
