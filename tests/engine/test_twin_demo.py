"""The demo's campaign on the digital twin (usecases/twin_demo.py): the fewest poses, the
verification before and after, and the report's summary."""
import types

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.engine.identify import seed
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.usecases.twin_demo import (demo_summary, minimum_poses,
                                                     parameter_errors, true_error_text,
                                                     verify_on_twin)


@pytest.mark.parametrize("points_per_plane", [2, 4, 7])
def test_the_full_method_needs_more_probe_points_than_unknowns(points_per_plane):
    least = minimum_poses("full", points_per_plane)
    # home and `least` poses, three planes each: more points than unknowns; one pose fewer
    # is not
    assert (least + 1) * 3 * points_per_plane > UNKNOWNS
    assert least * 3 * points_per_plane <= UNKNOWNS


def test_the_papers_method_needs_more_poses_than_free_parameters_per_link():
    assert minimum_poses("seed", 4) == seed.FREE_PER_LINK


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=2, noise_um=1.0)


def test_the_truth_drives_the_poses_truly_reached_exactly(twin):
    errors, true_runs = verify_on_twin(twin, twin.nominal, twin.truth, 5, Diagnostics())
    assert errors["kind"] == "verification" and errors["pose_numbers"] == [1, 2, 3, 4, 5]
    assert np.shape(errors["desired"]) == (5, 6)
    assert np.shape(errors["before"]) == (5, 6) and np.shape(errors["after"]) == (5, 6)
    # Driven with the truth, the pose reached is the pose desired (um, arc minutes: FK
    # rounding only); with the nominal, the robot's errors of tens of um remain.
    assert np.max(true_runs["after"].statistics["rms"]) < 1e-3
    assert np.min(true_runs["before"].statistics["rms"][:3]) > 1.0
    # Measured by the CMM, "after" keeps the measurement noise (about 1 um) only.
    assert np.max(np.abs(errors["after"][:, :3])) < 10.0


def test_the_summary_names_the_campaign_and_the_errors_against_the_truth(twin):
    _, true_runs = verify_on_twin(twin, twin.nominal, twin.truth, 3, Diagnostics())
    calibration = types.SimpleNamespace(params=twin.truth, outliers=[], statistics={},
                                        identifiability={"rank": 57, "condition": 12.5})
    summary = demo_summary(twin, twin.nominal, calibration, true_runs, poses=12, verify=3,
                           noise_um=0.5, twin_seed=2, seconds=1.234)
    assert summary["calibration poses"] == "home + 12"
    assert summary["twin seed"] == "2" and summary["identification time"] == "1.23 s"
    assert summary["identified - truth (max)"] == ("joints 0.0000 mm, tracks 0.000 mrad, "
                                                   "lengths 0.0000 mm")
    assert summary["identifiability: rank"] == "57"
    assert summary["identifiability: condition"] == "12.5"
    assert summary["true pose error after (RMS, twin's truth)"] == true_error_text(
        true_runs["after"].statistics)
    joints, tracks, lengths = parameter_errors(twin.nominal, twin.truth)
    difference = np.abs(twin.nominal.to_vector() - twin.truth.to_vector()).reshape(6, 10)
    assert joints == difference[:, :6].max() and lengths == difference[:, 9].max()
    assert tracks == pytest.approx(1000 * difference[:, 6:9].max())


def test_a_verifications_true_error_in_words():
    stats = {"rms": np.array([1.234, 0.5, 2.0, 0.1234, 0.01, 1.5])}
    assert true_error_text(stats) == ("x 1.23, y 0.50, z 2.00 um; phi 0.123, theta 0.010, "
                                      "psi 1.500 '")
