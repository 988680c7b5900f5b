"""Measured poses paired with their motor displacements (engine/calibrate/pose_pairing.py)."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.calibrate.pose_pairing import motors_table, pair_poses
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError


def test_pairing_of_measurements_and_motors():
    twin = make_twin(seed=2)
    h = twin.calibration_motors(3)
    h[2] = 0.0  # a second home measurement
    m = twin.measure(h)
    motors = {k: row for k, row in enumerate(h)}
    poses, hh, is_home = pair_poses(m, {k: v for k, v in motors.items() if k != 0})
    assert poses == [0, 1, 2, 3] and list(is_home) == [True, False, True, False]
    assert np.array_equal(hh[0], np.zeros(6))
    with pytest.warns(ThreePlanesWarning, match=r"pose\(s\) 9 have no probe points"):
        pair_poses(m, {**motors, 9: np.ones(6)}, motors_source="m.csv")
    with pytest.raises(InputError, match=r"m.csv: no motor displacements for measured pose\(s\) 3"):
        pair_poses(m, {k: v for k, v in motors.items() if k != 3}, motors_source="m.csv")
    with pytest.raises(InputError, match="pose 0 is the home measurement"):
        pair_poses(m, {**motors, 0: np.ones(6)})


def test_motor_displacements_by_pose():
    table = motors_table((np.array([3, 7]), np.array([[1.0] * 6, [2.0] * 6])))
    assert sorted(table) == [3, 7] and table[7].tolist() == [2.0] * 6
    assert motors_table({"5": [0] * 6})[5].tolist() == [0.0] * 6
