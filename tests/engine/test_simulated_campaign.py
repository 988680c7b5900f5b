"""usecases.simulated_campaign: the twin ``simulate`` measures, its campaign's motor
displacements (home repeated when asked) and the SPEC files it writes."""
import os

import numpy as np
import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import map_planes
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors, read_poses
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters
from ThreePlanesWorkbench.usecases.simulated_campaign import (campaign_motors, simulation_twin,
                                                             write_simulated_campaign)


def test_simulation_twin_has_the_effects_asked_and_the_plain_twins_geometry():
    plain = make_twin(seed=4, noise_um=2.0, points_per_plane=5, layout="random")
    bare = simulation_twin(4, 2.0, 5, "random")
    assert (bare.drives, bare.load, bare.drift) == (None, None, None)
    loaded = simulation_twin(4, 2.0, 5, "random", drive_errors=True, screw_pitch_mm=4.0,
                             load_n=150.0, gravity=(0.0, 0.0, -2.0), drift_um=3.0)
    for twin in (bare, loaded):
        np.testing.assert_array_equal(twin.truth.to_vector(), plain.truth.to_vector())
        np.testing.assert_array_equal(twin.mTb, plain.mTb)
        assert (twin.noise_um, twin.points_per_plane, twin.layout) == (2.0, 5, "random")
    assert loaded.drives.pitch_mm == 4.0
    assert loaded.load.weight_n == 150.0
    np.testing.assert_allclose(loaded.load.gravity, [0.0, 0.0, -1.0], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(loaded.drift.dt_mm), 3e-3, rtol=1e-12)
    # Each effect drawn from the seed's own stream: the same twin again for the same seed.
    again = simulation_twin(4, 2.0, 5, "random", drive_errors=True, screw_pitch_mm=4.0,
                            load_n=150.0, gravity=(0.0, 0.0, -2.0), drift_um=3.0)
    assert again.effects_truth() == loaded.effects_truth()


def test_campaign_motors_measure_home_again_after_every_n_poses_and_at_the_end():
    drawn = make_twin(seed=6).calibration_motors(5, 8.0, 4.0)
    h = campaign_motors(make_twin(seed=6), 5, 8.0, 4.0, repeat_home=2)
    # home, poses 1-2, home, poses 3-4, home, pose 5, home
    home_rows = [0, 3, 6, 8]
    assert h.shape == (9, 6)
    assert np.all(h[home_rows] == 0.0)
    np.testing.assert_array_equal(np.delete(h, home_rows, axis=0), drawn[1:])
    np.testing.assert_array_equal(campaign_motors(make_twin(seed=6), 5, 8.0, 4.0), drawn)


def test_campaign_motors_say_when_the_poses_are_out_of_reach():
    with pytest.raises(InputError, match=r"could not draw 5 reachable poses within \+-500"):
        campaign_motors(make_twin(seed=0), 5, 500.0, 4.0)


def test_write_produces_the_spec_files(tmp_path):
    twin = make_twin(seed=5)
    h = twin.calibration_motors(4)
    written = write_simulated_campaign(twin, str(tmp_path), h)
    names = sorted(os.listdir(tmp_path))
    assert names == ["motors.csv", "nominal.json", "points.csv", "true_poses.csv", "truth.json"]
    m = map_planes(read_points([str(tmp_path / "points.csv")])).require_planes()
    assert len(m.planes) == len(written.planes) == 15
    poses, h_read = read_motors(str(tmp_path / "motors.csv"))
    np.testing.assert_array_equal(poses, np.arange(5))
    np.testing.assert_allclose(h_read, h, rtol=0, atol=1e-12)
    truth = read_parameters(str(tmp_path / "truth.json"))
    np.testing.assert_allclose(truth.to_vector(), twin.truth.to_vector(), atol=1e-12)
    np.testing.assert_allclose(np.array(truth.extra["mTb"]), twin.mTb, atol=1e-12)
    assert truth.extra["layout"] == "spread"
    _, true_poses = read_poses(str(tmp_path / "true_poses.csv"))
    np.testing.assert_allclose(pose_to_matrix(true_poses), twin.true_pose(h), atol=1e-9)
