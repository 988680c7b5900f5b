"""``verify``: the paper's verification from CMM points, against the twin's true poses."""
import csv

import numpy as np
import pytest
from cli_runner import one_error_line, run_cli

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.engine.verify.verification import pose_errors
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.tables import read_motors, write_poses
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign


def cli(*args):
    return run_cli(*args)


@pytest.fixture(scope="module")
def verified(tmp_path_factory):
    """A twin calibrated through the CLI, then driven to 10 desired poses with the
    nominal (before) and with the result (after), measured noise-free: the three-planes
    poses are then the twin's own true poses, so the errors have an exact reference."""
    folder = tmp_path_factory.mktemp("verify")
    twin = make_twin(seed=8)
    write_simulated_campaign(twin, str(folder), twin.calibration_motors(20))
    assert cli("calibrate", "--points", folder / "points.csv", "--motors",
               folder / "motors.csv", "--nominal", folder / "nominal.json",
               "--out", folder / "R.json").returncode == 0
    desired = np.vstack([np.zeros(6), twin.random_poses(10, rng=np.random.default_rng(3))])
    write_poses(str(folder / "desired.csv"), range(11), desired)
    # The commands of the calibrated model come from the ik command, as a user's would.
    assert cli("ik", "--params", folder / "R.json", "--poses", folder / "desired.csv",
               "--out", folder / "motors-after.csv").returncode == 0
    _, h_after = read_motors(str(folder / "motors-after.csv"))
    h_before = inverse_kinematics(twin.nominal, pose_to_matrix(desired))
    twin.noise_um = 0.0
    truth = {}
    for name, h in (("before", h_before), ("after", h_after)):
        write_points_csv(str(folder / f"{name}.csv"), twin.measure(h))
        truth[name] = pose_errors(desired[1:], twin.true_pose(h[1:]))
    return folder, truth


def test_before_and_after_match_the_true_errors(verified):
    folder, truth = verified
    run = cli("verify", "--desired", folder / "desired.csv", "--points", folder / "after.csv",
              "--before-points", folder / "before.csv", "--out", folder / "errors.csv")
    assert run.returncode == 0, run.stderr
    with open(folder / "errors.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["run"] for r in rows] == ["before"] * 10 + ["after"] * 10
    assert [int(r["pose"]) for r in rows] == list(range(1, 11)) * 2
    for name in ("before", "after"):
        got = np.array([[float(r[c]) for c in ("x", "y", "z", "phi", "theta", "psi")]
                        for r in rows if r["run"] == name])
        # Noise-free points: the plane fits are exact to rounding (1e-9 um here).
        assert np.allclose(got, truth[name], atol=1e-6)
    # The printed Table II: RMS of the true errors, before far above after.
    rms_before = np.sqrt(np.mean(truth["before"] ** 2, axis=0))
    rms_after = np.sqrt(np.mean(truth["after"] ** 2, axis=0))
    assert f"{rms_before[0]:.4f}" in run.stdout and f"{rms_after[0]:.4f}" in run.stdout
    assert "root-mean-square" in run.stdout and "3-sigma" in run.stdout
    assert np.all(rms_before > 10 * rms_after)


def test_one_run_prints_its_statistics(verified):
    folder, truth = verified
    run = cli("verify", "--desired", folder / "desired.csv", "--points", folder / "after.csv")
    assert run.returncode == 0, run.stderr
    assert "over 10 poses" in run.stdout
    x = truth["after"][:, 0]
    line, = [t for t in run.stdout.splitlines() if t.startswith("x (um)")]
    assert line.split()[2:4] == [f"{np.sqrt(np.mean(x ** 2)):.4f}", f"{np.max(np.abs(x)):.4f}"]


def test_a_desired_pose_without_points_and_no_home_are_bad_input(verified, tmp_path):
    folder, _ = verified
    desired = np.vstack([np.zeros(6), np.ones((11, 6))])
    write_poses(str(tmp_path / "more.csv"), range(12), desired)
    run = cli("verify", "--desired", tmp_path / "more.csv", "--points", folder / "after.csv",
              "--out", tmp_path / "e.csv")
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"error: {folder / 'after.csv'}: desired pose 11 has no probe points"]
    assert not (tmp_path / "e.csv").exists()
    # Without a home measurement the poses have no reference.
    with open(folder / "after.csv") as f:
        lines = f.read().splitlines()
    header = lines[0]
    columns = header.split(",")
    pose_at = columns.index("pose")
    kept = [header] + [t for t in lines[1:] if t.split(",")[pose_at] != "0"]
    (tmp_path / "nohome.csv").write_text("\n".join(kept) + "\n")
    run = cli("verify", "--desired", folder / "desired.csv", "--points", tmp_path / "nohome.csv")
    assert run.returncode == 2 and "needs a home measurement" in run.stderr


def test_the_output_may_not_be_an_input(verified):
    folder, _ = verified
    before = (folder / "after.csv").read_bytes()
    run = cli("verify", "--desired", folder / "desired.csv", "--points", folder / "after.csv",
              "--out", folder / "after.csv")
    assert run.returncode == 2 and (folder / "after.csv").read_bytes() == before


def test_params_are_not_needed_but_the_rows_keep_their_pose_numbers():
    # The engine call the command makes: no model, h left out.
    from ThreePlanesWorkbench.engine.verify.verification import verify_measured
    twin = make_twin(seed=9, noise_um=0.0)
    desired = np.vstack([np.zeros(6), twin.random_poses(3, rng=np.random.default_rng(1))])
    h = twin.motors_for(desired)
    h[0] = 0.0
    result = verify_measured(None, dict(zip((0, 4, 7, 9), desired)), _renumbered(twin, h))
    assert result.h is None and result.poses == [4, 7, 9]
    assert np.allclose(result.errors, pose_errors(desired[1:], twin.true_pose(h[1:])),
                       atol=1e-6)


def _renumbered(twin, h):
    from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
    numbers = (0, 4, 7, 9)
    m = twin.measure(h)
    return Measurements([PlanePoints(numbers[p.pose], p.label, p.xyz, p.ijk, p.lines, p.source)
                         for p in m.planes])


@pytest.mark.slow
def test_the_readme_flow_with_the_simulated_controller_and_the_twin(tmp_path):
    # README "Driving the robot": two sessions on the desired poses (nominal, then
    # calibrated), exported, then verify on the export folders.
    twin = make_twin(seed=7)
    assert cli("simulate", "--out", tmp_path / "c", "--poses", 20, "--seed", 7).returncode == 0
    assert cli("calibrate", "--points", tmp_path / "c" / "points.csv", "--motors",
               tmp_path / "c" / "motors.csv", "--nominal", tmp_path / "c" / "nominal.json",
               "--out", tmp_path / "R.json").returncode == 0
    desired = np.vstack([np.zeros(6), twin.random_poses(8, rng=np.random.default_rng(4))])
    write_poses(str(tmp_path / "desired.csv"), range(9), desired)
    for run, params in (("before", tmp_path / "c" / "nominal.json"), ("after", tmp_path / "R.json")):
        session = cli("robot", "session", "run", "--port", f"tpsim://verify-{run}?time_factor=0.001",
                      "--params", params, "--poses", tmp_path / "desired.csv", "--journal",
                      tmp_path / f"{run}.jsonl", "--cmm", "twin:7", "--export", tmp_path / run)
        assert session.returncode == 0, session.stderr
    run = cli("verify", "--desired", tmp_path / "desired.csv", "--points", tmp_path / "after",
              "--before-points", tmp_path / "before", "--out", tmp_path / "errors.csv")
    assert run.returncode == 0, run.stderr
    with open(tmp_path / "errors.csv") as f:
        rows = list(csv.DictReader(f))
    errors = {name: np.array([[float(r[c]) for c in ("x", "y", "z")] for r in rows
                              if r["run"] == name]) for name in ("before", "after")}
    rms = {name: float(np.sqrt(np.mean(e ** 2))) for name, e in errors.items()}
    # Before: the nominal's errors (~100 um on this twin); after: the calibration's ~1 um
    # plus each verification pose's own CMM noise (4 points per plane: a few um).
    assert rms["before"] > 50.0 and rms["after"] < 10.0


def test_verify_names_the_poses_it_does_not_verify(campaign, tmp_path):
    desired = open(campaign / "true_poses.csv").read().splitlines()
    (tmp_path / "d3.csv").write_text("\n".join(desired[:4]) + "\n")     # home, 1, 2
    done = run_cli("verify", "--desired", tmp_path / "d3.csv", "--points", campaign / "points.csv")
    assert done.returncode == 0, done.stderr
    assert "over 2 poses" in done.stdout
    warned = [w for w in done.stderr.splitlines() if w.startswith("warning: ")]
    assert len(warned) == 1 and "pose(s) 3, 4, 5, 6 (4 of 7 measured poses) have no desired " \
        "pose and are not verified" in warned[0], done.stderr
    assert str(campaign / "points.csv") in warned[0]


def test_verify_of_one_pose_prints_no_nan(campaign, tmp_path):
    desired = open(campaign / "true_poses.csv").read().splitlines()
    (tmp_path / "d1.csv").write_text("\n".join(desired[:3]) + "\n")     # home and pose 1
    done = run_cli("verify", "--desired", tmp_path / "d1.csv", "--points", campaign / "points.csv")
    assert done.returncode == 0, done.stderr
    assert "nan" not in done.stdout.lower()
    assert "over 1 pose (um, arc-minutes); 3-sigma needs two poses or more" in done.stdout
    table = [line.split() for line in done.stdout.splitlines()[2:]]
    assert len(table) == 6 and all(row[-1] == "-" for row in table)
    done = run_cli("verify", "--desired", tmp_path / "d1.csv", "--points", campaign / "points.csv",
                   "--before-points", campaign / "points.csv")
    assert done.returncode == 0, done.stderr
    assert "nan" not in done.stdout.lower() and "not defined for a single pose" in done.stdout


def test_verify_of_home_alone_is_refused(campaign, tmp_path):
    desired = open(campaign / "true_poses.csv").read().splitlines()
    (tmp_path / "d0.csv").write_text("\n".join(desired[:2]) + "\n")     # home only
    line = one_error_line(run_cli("verify", "--desired", tmp_path / "d0.csv", "--points",
                                  campaign / "points.csv"))
    assert "no pose besides home" in line
