"""``calibrate`` on the command line, on files written by the digital twin."""
import json

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.robot.params import RobotParameters, link_parameter_labels
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
from cli_runner import run_cli


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("twin")
    twin = make_twin(seed=4)
    write_simulated_campaign(twin, str(folder), twin.calibration_motors(20))
    return folder, twin


def files(folder):
    return ["--points", folder / "points.csv", "--motors", folder / "motors.csv",
            "--nominal", folder / "nominal.json"]


def test_seed_method_writes_spec_json_with_statistics(campaign, tmp_path):
    folder, twin = campaign
    out = tmp_path / "result.json"
    run = run_cli("calibrate", *files(folder), "--out", out, "--method", "seed")
    assert run.returncode == 0, run.stderr
    data = json.loads(out.read_text())
    assert data["schema"] == "threeplanes/robot-parameters@1" and data["method"] == "seed"
    params = RobotParameters.from_dict(data, validate=False)  # seed: home need not close
    # Same as the library on the same files (the CLI adds nothing of its own).
    numbers, h = read_motors(str(folder / "motors.csv"))
    library = calibrate(read_parameters(str(folder / "nominal.json")),
                        read_points([str(folder / "points.csv")]), (numbers, h), method="seed")
    assert np.allclose(params.to_vector(), library.params.to_vector(), atol=1e-9)
    std = data["std"]["links"]
    assert len(std) == 6 and all(len(link["P"]) == 3 for link in std)
    assert all(isinstance(link["l"], float) and link["l"] > 0 for link in std)
    assert all(v > 0 for link in std for v in link["P"] + link["B"])
    assert data["statistics"]["poses"] == 21
    closure = np.array(data["statistics"]["home_closure_um"])
    assert np.allclose(closure, params.home_closure() * 1e3)
    assert set(data["statistics"]["pose_fit"]["rms"]) == {"x", "y", "z", "phi", "theta", "psi"}
    assert len(data["identifiability"]["per_link"]) == 6
    # The paper's method moves the parameters toward the truth on the twin: the
    # identified joint positions are closer to the truth than the nominal's.
    truth, nominal = twin.truth.to_vector(), twin.nominal.to_vector()
    joints = [k for k, label in enumerate(link_parameter_labels())
              if label.split()[-1] in ("Px", "Py", "Pz", "l")]
    before = np.linalg.norm((nominal - truth)[joints])
    after = np.linalg.norm((params.to_vector() - truth)[joints])
    assert after < before


def test_missing_motor_row_is_bad_input_and_writes_nothing(campaign, tmp_path):
    folder, _ = campaign
    motors = tmp_path / "motors.csv"
    lines = (folder / "motors.csv").read_text().splitlines()
    motors.write_text("\n".join(lines[:5] + lines[6:]) + "\n")  # drop pose 4
    out = tmp_path / "result.json"
    run = run_cli("calibrate", "--points", folder / "points.csv", "--motors", motors,
                  "--nominal", folder / "nominal.json", "--out", out, "--method", "seed")
    assert run.returncode == 2
    assert run.stderr.strip() == (f"error: {motors}: no motor displacements for measured "
                                  f"pose(s) 4")
    assert not out.exists()


def test_bad_nominal_and_bad_method(campaign, tmp_path):
    folder, _ = campaign
    nominal = tmp_path / "nominal.json"
    nominal.write_text("{\n  \"links\": [1, 2\n}\n")
    out = tmp_path / "result.json"
    run = run_cli("calibrate", "--points", folder / "points.csv", "--motors",
                  folder / "motors.csv", "--nominal", nominal, "--out", out)
    assert run.returncode == 2 and f"{nominal}:3: not valid JSON" in run.stderr
    run = run_cli("calibrate", *files(folder), "--out", out, "--method", "magic")
    assert run.returncode == 2 and "invalid choice: 'magic'" in run.stderr
    assert not out.exists()


def test_default_full_method_beats_the_seed_on_held_out_poses(campaign, tmp_path):
    """Default method on the twin's files, then both results verified on 50 new poses."""
    from ThreePlanesWorkbench.engine.verify.verification import verify
    folder, twin = campaign
    results = {}
    for method in ("full", "seed"):
        out = tmp_path / f"{method}.json"
        extra = [] if method == "full" else ["--method", "seed"]
        run = run_cli("calibrate", *files(folder), "--out", out, *extra)
        assert run.returncode == 0, run.stderr
        data = json.loads(out.read_text())
        assert data["method"] == method
        assert len(data["std"]["links"]) == 6
        results[method] = RobotParameters.from_dict(data, validate=False)
    # The full method keeps the base frame at home: its home closes exactly.
    assert np.max(np.abs(results["full"].home_closure())) < 1e-6
    desired = twin.random_poses(50, rng=np.random.default_rng(7))
    rms = {m: verify(p, desired, twin.true_pose).statistics["rms"] for m, p in results.items()}
    # The twin probes in a spread CMM pattern (its default): there the benchmark
    # measures the full method ~3x better than the seed (3.1x / 3.0x pooled over
    # 20 twins; >= 5x needs the random layout's badly conditioned plane fits). On this
    # one twin ask for 2x in pooled position and angle, and better in every component.
    def pooled(r):
        return np.sqrt(np.mean(r[:3] ** 2)), np.sqrt(np.mean(r[3:] ** 2))
    assert np.all(rms["full"] < rms["seed"]), rms
    assert all(f * 2.0 < s for f, s in zip(pooled(rms["full"]), pooled(rms["seed"]))), rms


def test_full_method_summary_gives_the_predicted_error_at_new_poses(campaign, tmp_path):
    folder, _ = campaign
    out = tmp_path / "result.json"
    run = run_cli("calibrate", *files(folder), "--out", out)
    assert run.returncode == 0, run.stderr
    predicted = json.loads(out.read_text())["statistics"]["predicted_pose_error"]
    assert (f"predicted at new poses in the calibrated range {predicted['position_um']:.3g} um, "
            f"{predicted['angle_arcmin']:.3g}'") in run.stdout
