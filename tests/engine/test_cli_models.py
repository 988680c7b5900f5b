"""``simulate`` with drive errors, load and drift; ``calibrate --model``; ``ik``/``fk`` with models."""
import json

import numpy as np
import pytest

from ThreePlanesWorkbench.cli.plan import backlash_text
from ThreePlanesWorkbench.engine.plan.drive_planning import order_for_drives
from ThreePlanesWorkbench.engine.simulate.twin_effects import make_effects_twin
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters
from cli_runner import run_cli


def files(folder):
    return ["--points", folder / "points.csv", "--motors", folder / "motors.csv",
            "--nominal", folder / "nominal.json"]


def table(path):
    return np.loadtxt(path, delimiter=",", skiprows=1)


@pytest.fixture(scope="module")
def drives(tmp_path_factory):
    folder = tmp_path_factory.mktemp("drives")
    run = run_cli("simulate", "--out", folder, "--poses", 60, "--seed", 3, "--drive-errors")
    assert run.returncode == 0, run.stderr
    return folder


@pytest.mark.slow
def test_geometric_calibration_warns_and_the_drive_model_fits(drives, tmp_path):
    truth = json.loads((drives / "truth.json").read_text())
    assert len(truth["twin_drives"]["backlash_mm"]) == 6
    geometric = run_cli("calibrate", *files(drives), "--out", tmp_path / "g.json")
    assert geometric.returncode == 0, geometric.stderr
    lines = [x for x in geometric.stderr.splitlines() if "model adequacy" in x]
    assert len(lines) == 1 and "drive errors" in lines[0] and "backlash" in lines[0]
    assert "does not fit" in geometric.stdout
    drive = run_cli("calibrate", *files(drives), "--out", tmp_path / "d.json", "--model", "drive",
                    "--screw-pitch", 5)
    assert drive.returncode == 0, drive.stderr
    assert "model adequacy" not in drive.stderr and "(fits)" in drive.stdout
    data = json.loads((tmp_path / "d.json").read_text())
    assert data["model"] == "geometric,drive"
    found = np.array([m["backlash_mm"] for m in data["drive_model"]["motors"]])
    np.testing.assert_allclose(found, truth["twin_drives"]["backlash_mm"], atol=1.5e-3)


def test_fk_and_ik_use_the_drive_model_in_the_order_driven(drives, tmp_path):
    params = tmp_path / "d.json"
    assert run_cli("calibrate", *files(drives), "--out", params, "--model", "drive",
                   "--screw-pitch", 5).returncode == 0
    # An older reader sees the geometry.
    read_parameters(str(params))
    fk = run_cli("fk", "--params", params, "--motors", drives / "motors.csv", "--out",
                 tmp_path / "fk.csv")
    assert fk.returncode == 0, fk.stderr
    reached, true = table(tmp_path / "fk.csv"), table(drives / "true_poses.csv")
    error = np.linalg.norm(reached[:, 1:4] - true[:, 1:4], axis=1)
    assert np.sqrt(np.mean(error ** 2)) < 1.5e-3         # mm: the drive model's accuracy
    ik = run_cli("ik", "--params", params, "--poses", tmp_path / "fk.csv", "--out",
                 tmp_path / "ik.csv")
    assert ik.returncode == 0 and ik.stderr == "", ik.stderr
    np.testing.assert_allclose(table(tmp_path / "ik.csv"), table(drives / "motors.csv"),
                               atol=1e-6)


@pytest.mark.slow
def test_compliance_model_on_a_loaded_twin(tmp_path):
    folder = tmp_path / "load"
    assert run_cli("simulate", "--out", folder, "--poses", 40, "--seed", 2, "--load-n", 150,
                   "--gravity", "0,-1,0").returncode == 0
    run = run_cli("calibrate", *files(folder), "--out", tmp_path / "c.json", "--model",
                  "compliance", "--gravity", "0,-1,0")
    assert run.returncode == 0, run.stderr
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["compliance_model"]["gravity"] == [0.0, -1.0, 0.0]
    assert "only compliance x load products" in data["statistics"]["model"]["compliance"]["note"]


def test_drift_of_a_session_with_repeated_homes_is_reported(tmp_path):
    folder = tmp_path / "drift"
    assert run_cli("simulate", "--out", folder, "--poses", 30, "--seed", 1, "--drift-um", 6,
                   "--repeat-home", 10).returncode == 0
    motors = table(folder / "motors.csv")
    assert np.count_nonzero(~motors[:, 1:].any(axis=1)) == 4
    run = run_cli("calibrate", *files(folder), "--out", tmp_path / "r.json")
    assert run.returncode == 0, run.stderr
    assert "drift: the CMM-to-base transform moved" in run.stderr


@pytest.mark.parametrize("options, message", [
    (("--model", "drive"), "--screw-pitch"),
    (("--model", "compliance"), "--gravity"),
    (("--model", "compliance", "--gravity", "0,0,0"), "not all zero"),
    (("--model", "thermal"), "unknown model term"),
    (("--model", "drive", "--screw-pitch", 5, "--method", "seed"), "full method"),
])
def test_bad_model_options_are_refused_and_nothing_is_written(drives, tmp_path, options,
                                                               message):
    out = tmp_path / "r.json"
    run = run_cli("calibrate", *files(drives), "--out", out, *options)
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert not out.exists()


def test_plan_for_the_drive_model_orders_the_poses_home_first(drives, tmp_path):
    run = run_cli("plan", "--nominal", drives / "nominal.json", "--count", 12, "--candidates", 60,
                  "--random-plans", 0, "--out", tmp_path / "p.csv", "--model", "drive",
                  "--screw-pitch", 5, "--motors-out", tmp_path / "m.csv")
    assert run.returncode == 0, run.stderr
    assert "drive model (5 mm pitch): poses ordered" in run.stdout
    assert not table(tmp_path / "m.csv")[0, 1:].any()
    # 12 poses determine 75 of the drive model's 81 unknowns: no backlash std, said in words.
    assert "6 combination(s) of the drive model undetermined" in run.stderr
    assert "(and 3 more); plan more poses" in run.stderr  # three named, the rest counted
    assert "for the backlash: every motor's backlash undetermined" in run.stdout
    assert "nan" not in run.stdout and "Warning" not in run.stderr, run.stderr
    refused = run_cli("plan", "--nominal", drives / "nominal.json", "--count", 12,
                      "--out", tmp_path / "q.csv", "--model", "drive")
    assert refused.returncode == 2 and "--screw-pitch" in refused.stderr


def test_plan_words_the_backlash_std_of_the_determined_motors_and_names_the_others():
    # Motor 4 reached moving down at every pose: its backlash undetermined in this order.
    twin = make_effects_twin(2)
    h = twin.calibration_motors(14)
    h[1:, 3] = -np.linspace(2.0, 20.0, len(h) - 1)
    std = order_for_drives(twin.nominal, h, 5.0, orders=0).std
    determined = np.delete(std, 3) * 1e3
    assert backlash_text(std) == (f"predicted std {determined.min():.2f}-"
                                  f"{determined.max():.2f} um per motor, motor 4's backlash "
                                  f"undetermined")
    std[[0, 5]] = np.inf
    assert backlash_text(std).endswith(", motors 1, 4 and 6's backlash undetermined")
    assert backlash_text(np.full(6, np.inf)) == "every motor's backlash undetermined"


def test_terms_the_geometry_absorbs_are_named_so_and_the_separable_ones_match_the_twin(
        tmp_path):
    folder = tmp_path / "sim"
    assert run_cli("simulate", "--out", folder, "--poses", 30, "--seed", 3,
                   "--drive-errors").returncode == 0
    run = run_cli("calibrate", *files(folder), "--out", tmp_path / "d.json", "--model", "drive",
                  "--screw-pitch", 5)
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stderr.splitlines() if "fixed at zero" in x)
    absorbed = line.split("not separable from the geometry")[1].split(";")[0]
    assert "motor 1 scale" in absorbed, line
    # Compared with the twin's drives (its periodic error A sin(2 pi c / p + phase) is the
    # model's sin term A cos(phase) and cos term A sin(phase)), every term kept within 4.5
    # of its reported standard deviations (about 20 terms: a false alarm below 1e-4).
    data = json.loads((tmp_path / "d.json").read_text())
    truth = json.loads((folder / "truth.json").read_text())["twin_drives"]
    amplitude, phase = (np.array(truth[k])[:, 0] for k in ("amplitude_mm", "phase_rad"))
    kept = 0
    for i, (found, std) in enumerate(zip(data["drive_model"]["motors"],
                                         data["drive_model_std"])):
        for estimate, sd, true in (
                (found["scale"], std["scale"], truth["scale"][i]),
                (found["lead_sin_mm"][0], std["lead_sin_mm"][0],
                 amplitude[i] * np.cos(phase[i])),
                (found["lead_cos_mm"][0], std["lead_cos_mm"][0],
                 amplitude[i] * np.sin(phase[i])),
                (found["backlash_mm"], std["backlash_mm"], truth["backlash_mm"][i])):
            if sd > 0:                              # kept (a term fixed at zero has sd 0)
                kept += 1
                assert abs(estimate - true) < 4.5 * sd, (i + 1, estimate, true, sd)
    assert kept >= 12
