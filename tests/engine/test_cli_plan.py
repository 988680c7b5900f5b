"""The ``plan`` command (SPEC.md section 3): the poses file, the limits, bad input."""
import json
import os
import subprocess
import sys

import numpy as np
from cli_runner import run_cli

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.formats.tables import read_motors, read_poses

# Small runs: few candidates and random plans keep each call to a second or two.
FAST = ["--candidates", "150", "--random-plans", "2"]


def run_plan(*args):
    return run_cli("plan", *args)


def write_nominal(path, stroke=True):
    data = default_nominal().to_dict()
    if not stroke:
        for link in data["links"]:
            del link["stroke"]
    path.write_text(json.dumps(data))
    return str(path)


def test_plan_writes_home_first_within_every_limit(tmp_path):
    nominal = write_nominal(tmp_path / "nominal.json")
    out, motors = tmp_path / "poses.csv", tmp_path / "motors.csv"
    r = run_plan("--nominal", nominal, "--count", "12", "--out", str(out), "--translation", "6",
                 "--rotation", "3", "--stroke=-7:7", "--motors-out", str(motors), *FAST)
    assert r.returncode == 0, r.stderr
    numbers, poses = read_poses(str(out))
    assert numbers.tolist() == list(range(12))
    assert np.all(poses[0] == 0.0)
    assert len({tuple(p) for p in poses}) == 12                      # no pose twice
    assert np.all(np.abs(poses[:, :3]) <= 6 + 1e-9)
    assert np.all(np.abs(poses[:, 3:]) <= 3 + 1e-9)
    h = kinematics.inverse_kinematics(default_nominal(), pose_to_matrix(poses))
    assert np.all(np.abs(h) <= 7 + 1e-9)
    # The tight 7 mm stroke binds: a D-optimal plan goes to the edge of the workspace.
    assert np.max(np.abs(h)) > 6.5
    m_numbers, m_h = read_motors(str(motors))
    assert m_numbers.tolist() == list(range(12))
    np.testing.assert_allclose(m_h, h, atol=1e-9)
    assert "predicted post-calibration pose error" in r.stdout
    assert "planned:" in r.stdout and "random:" in r.stdout
    assert "criterion: I-optimal" in r.stdout


def test_plan_is_reproducible_with_a_seed(tmp_path):
    nominal = write_nominal(tmp_path / "nominal.json")
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    for out in (a, b):
        r = run_plan("--nominal", nominal, "--count", "11", "--out", str(out), "--seed", "5",
                     *FAST)
        assert r.returncode == 0, r.stderr
    assert a.read_text() == b.read_text()


def test_stroke_comes_from_the_nominal_or_the_option(tmp_path):
    nominal = write_nominal(tmp_path / "bare.json", stroke=False)
    out = tmp_path / "poses.csv"
    r = run_plan("--nominal", nominal, "--count", "11", "--out", str(out), *FAST)
    assert r.returncode == 2
    assert "stroke" in r.stderr and "bare.json" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
    r = run_plan("--nominal", nominal, "--count", "11", "--out", str(out), "--stroke=-40,40",
                 *FAST)
    assert r.returncode == 0, r.stderr
    assert out.exists()


def test_bad_input_exits_2_and_writes_nothing(tmp_path):
    nominal = write_nominal(tmp_path / "nominal.json")
    out = tmp_path / "poses.csv"
    out.write_text("previous content\n")
    broken = tmp_path / "broken.json"
    broken.write_text('{"links": [')
    cases = [
        (["--nominal", str(broken), "--count", "10"], "broken.json"),
        (["--nominal", str(tmp_path / "missing.json"), "--count", "10"], "missing.json"),
        (["--nominal", nominal, "--count", "1"], "--count 1"),
        (["--nominal", nominal, "--count", "10", "--stroke=5,10"], "--stroke"),
        (["--nominal", nominal, "--count", "10", "--stroke=abc"], "--stroke"),
        (["--nominal", nominal, "--count", "10", "--rotation", "120"], "rotation"),
        # Strokes of 1 um leave no pose but home within +-8 mm / +-4 deg.
        (["--nominal", nominal, "--count", "10", "--stroke=-0.001,0.001"], "reachable"),
    ]
    for args, needle in cases:
        r = run_plan(*args, "--out", str(out), *FAST)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], \
            (args, r.stderr)
        assert out.read_text() == "previous content\n"
    assert sorted(os.listdir(tmp_path)) == ["broken.json", "nominal.json", "poses.csv"]


def test_too_few_poses_or_too_narrow_limits_are_warned_about(tmp_path):
    nominal = write_nominal(tmp_path / "nominal.json")
    out = tmp_path / "poses.csv"
    # 5 poses x 12 probe points cannot determine 57 unknowns.
    r = run_plan("--nominal", nominal, "--count", "5", "--out", str(out), *FAST)
    assert r.returncode == 0, r.stderr
    assert "planned: unbounded" in r.stdout
    # I-optimality needs finite variances: the plan stays D_s and says so.
    assert "D-optimal (D_s on the robot's parameters) (not I" in r.stdout
    assert "warning: 5 poses cannot determine every combination" in r.stderr
    # Translations only: the orientation-related combinations stay undetermined.
    r = run_plan("--nominal", nominal, "--count", "15", "--out", str(out), "--rotation", "0",
                 *FAST)
    assert r.returncode == 0, r.stderr
    assert "determine only" in r.stderr and "of the 57 unknowns" in r.stderr
    assert np.all(read_poses(str(out))[1][:, 3:] == 0.0)
    assert "(not I" in r.stdout
    # Asked for, D_s is what runs.
    r = run_plan("--nominal", nominal, "--count", "12", "--out", str(out), "--criterion", "D",
                 *FAST)
    assert r.returncode == 0, r.stderr
    assert "criterion: D-optimal (D_s on the robot's parameters);" in r.stdout


def test_refused_second_output_leaves_no_first_one(tmp_path):
    """SPEC 3: nothing written on bad input, also when the bad output is the second one."""
    import json
    import subprocess
    import sys
    from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    nominal = tmp_path / "nominal.json"
    nominal.write_text(json.dumps(default_nominal().to_dict()))
    out = subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "plan", "--nominal",
                          str(nominal), "--count", "4", "--out", str(tmp_path / "p.csv"),
                          "--motors-out", str(tmp_path / "no" / "m.csv")],
                         cwd=root, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "m.csv" in out.stderr
    assert not (tmp_path / "p.csv").exists()
