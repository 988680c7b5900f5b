"""A plane whose normal disagrees with the same plane at the other poses (probe vectors
reversed on one plane of one pose) is reversed with a warning naming pose and plane,
instead of turning that pose's frame by 180 degrees without a word."""
import copy
import os
import subprocess
import sys

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.simulate.twin import make_twin

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def campaign():
    twin = make_twin(seed=3)
    h = twin.calibration_motors(12)
    return twin, h, twin.measure(h)


def _reverse(measurements, pose, label):
    changed = copy.deepcopy(measurements)
    plane = next(p for p in changed.planes if p.pose == pose and p.label == label)
    plane.ijk = -plane.ijk
    return changed


@pytest.mark.parametrize("label", ["alpha", "beta", "gamma"])
def test_one_reversed_plane_is_reversed_back_with_a_warning(campaign, label):
    _, _, m = campaign
    clean = measured_frames(m, diagnostics=Diagnostics())
    diagnostics = Diagnostics()
    frames = measured_frames(_reverse(m, 5, label), diagnostics=diagnostics)
    for pose in clean:  # the same frames to rounding (1e-9: rotation entries and mm)
        np.testing.assert_allclose(frames[pose], clean[pose], atol=1e-9)
    texts = diagnostics.messages()
    assert [t for t in texts if "opposite" in t] == [
        t for t in texts if f"pose 5, plane {label}: its normal is opposite to the same "
                            f"plane's at 12 other pose(s)" in t]
    assert len([t for t in texts if "opposite" in t]) == 1


def test_without_the_check_the_frame_would_be_turned_by_180_degrees(campaign):
    # the failure the check prevents, shown on the same data: the reversed plane's own fit
    _, _, m = campaign
    from ThreePlanesWorkbench.engine.measure.planes import fit_plane
    plane = next(p for p in _reverse(m, 5, "alpha").planes if p.pose == 5 and p.label == "alpha")
    fit = fit_plane(plane.xyz, plane.ijk)
    truth = next(p for p in m.planes if p.pose == 5 and p.label == "alpha")
    assert float(fit.normal @ truth.ijk[0]) < -0.99


def test_a_calibration_with_one_reversed_plane_matches_the_clean_one(campaign):
    twin, h, m = campaign
    poses = (np.arange(len(h)), h)
    clean = calibrate(twin.nominal, m, poses, method="seed", diagnostics=Diagnostics())
    diagnostics = Diagnostics()
    fixed = calibrate(twin.nominal, _reverse(m, 4, "beta"), poses, method="seed",
                      diagnostics=diagnostics)
    np.testing.assert_allclose(fixed.params.to_vector(), clean.params.to_vector(), atol=1e-9)
    assert any("pose 4, plane beta: its normal is opposite" in t
               for t in diagnostics.messages())


def test_two_poses_that_disagree_evenly_are_refused(campaign):
    _, _, m = campaign
    two = copy.deepcopy(m)
    two.planes = [p for p in two.planes if p.pose in (0, 1)]
    with pytest.raises(InputError, match=r"plane gamma: its normal at pose\(s\) 1 is opposite "
                                         r"to its normal at 1 other pose\(s\) \(e.g. pose 0\)"):
        measured_frames(_reverse(two, 1, "gamma"), diagnostics=Diagnostics())


def test_frames_command_warns_and_keeps_the_frame(campaign, tmp_path):
    twin, h, m = campaign
    changed = _reverse(m, 3, "alpha")
    from ThreePlanesWorkbench.formats.csv_points import write_points_csv
    write_points_csv(str(tmp_path / "points.csv"), changed)
    out = subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "frames", "--points",
                          "points.csv", "--out", "poses.csv"], cwd=tmp_path,
                         env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "pose 3, plane alpha: its normal is opposite" in out.stderr
    rows = {int(r.split(",")[0]): np.array(r.split(",")[1:7], float)
            for r in (tmp_path / "poses.csv").read_text().splitlines()[1:]}
    assert np.all(np.abs(rows[3][3:]) < 10), rows[3]  # degrees: no 180-degree turn
