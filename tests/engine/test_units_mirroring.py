"""Points in the wrong units or with reversed probe vectors are named as such, not as a misfit."""
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.errors import InputError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def campaign(change):
    twin = make_twin(seed=2)
    h = twin.calibration_motors(20)
    m = twin.measure(h)
    for pp in m.planes:
        change(pp)
    return twin, h, m


def run_calibrate(twin, h, m, method):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return calibrate(twin.nominal, m, (np.arange(len(h)), h), method=method)


@pytest.mark.parametrize("method", ["full", "seed"])
@pytest.mark.parametrize("factor, words", [(1 / 25.4, "inches read as millimetres"),
                                           (25.4, "millimetres read as inches")])
def test_points_in_the_other_unit_are_named(method, factor, words):
    def rescale(pp):
        pp.xyz = pp.xyz * factor
    twin, h, m = campaign(rescale)
    with pytest.raises(InputError) as caught:
        run_calibrate(twin, h, m, method)
    assert words in caught.value.message and "--units" in caught.value.message
    assert caught.value.file == "twin"     # the points, not the motors file


@pytest.mark.parametrize("method", ["full", "seed"])
def test_reversed_probe_vectors_are_named(method):
    def reverse(pp):
        pp.ijk = -pp.ijk
    twin, h, m = campaign(reverse)
    with pytest.raises(InputError) as caught:
        run_calibrate(twin, h, m, method)
    assert "mirror images" in caught.value.message and "i,j,k" in caught.value.message


def test_right_units_and_vectors_calibrate():
    twin, h, m = campaign(lambda pp: None)
    result = run_calibrate(twin, h, m, "full")
    assert result.statistics["residual_rms_um"] < 2.0


def test_the_cli_says_it_for_a_file_read_with_the_wrong_units(tmp_path):
    cli = [sys.executable, "-m", "ThreePlanesWorkbench"]
    subprocess.run(cli + ["simulate", "--out", str(tmp_path), "--poses", "12", "--seed", "5"],
                   cwd=ROOT, check=True, capture_output=True)
    run = subprocess.run(cli + ["calibrate", "--points", str(tmp_path / "points.csv"),
                                "--motors", str(tmp_path / "motors.csv"),
                                "--nominal", str(tmp_path / "nominal.json"),
                                "--units", "inch", "--out", str(tmp_path / "r.json")],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "points.csv" in lines[0]
    assert "millimetres read as inches" in lines[0] and "--units mm" in lines[0]
    assert not (tmp_path / "r.json").exists()
