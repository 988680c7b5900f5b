"""``ik`` and ``fk`` on the command line: real files, SPEC error behaviour (exit 2, nothing written)."""

import numpy as np

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.formats.tables import read_motors, read_poses
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters
from cli_runner import run_cli


def write_poses_csv(path, rows, comment=True):
    lines = ["pose,x,y,z,phi,theta,psi"]
    if comment:
        lines.append("# desired poses")
    lines += [",".join(str(v) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")


def test_ik_then_fk_round_trip(tmp_path):
    params_file = tmp_path / "robot.json"
    write_parameters(str(params_file), default_nominal())
    poses = np.array([[0, 0, 0, 0, 0, 0], [5.0, -3.0, 2.0, 1.5, -2.0, 3.0],
                      [-8.0, 8.0, -8.0, -4.0, 4.0, -4.0]])
    write_poses_csv(tmp_path / "poses.csv", [[k, *row] for k, row in enumerate(poses)])
    out = run_cli("ik", "--params", params_file, "--poses", tmp_path / "poses.csv",
                  "--out", tmp_path / "motors.csv")
    assert out.returncode == 0, out.stderr
    numbers, h = read_motors(str(tmp_path / "motors.csv"))
    assert list(numbers) == [0, 1, 2]
    # The file holds the library's IK (written with round-trip precision).
    assert np.array_equal(h, inverse_kinematics(default_nominal(), pose_to_matrix(poses)))
    out = run_cli("fk", "--params", params_file, "--motors", tmp_path / "motors.csv",
                  "--out", tmp_path / "back.csv")
    assert out.returncode == 0, out.stderr
    numbers, back = read_poses(str(tmp_path / "back.csv"))
    assert list(numbers) == [0, 1, 2]
    # FK solved to 1e-9 mm link residual: the pose comes back to ~1e-9 mm / deg.
    assert np.allclose(back, poses, atol=1e-8)


def test_ik_unreachable_pose_names_line_and_link(tmp_path):
    params_file = tmp_path / "robot.json"
    write_parameters(str(params_file), default_nominal())
    write_poses_csv(tmp_path / "poses.csv", [[0, 0, 0, 0, 0, 0, 0], [7, 90.0, 0, 0, 0, 0, 0]])
    out_file = tmp_path / "motors.csv"
    out = run_cli("ik", "--params", params_file, "--poses", tmp_path / "poses.csv",
                  "--out", out_file)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1
    # Header on line 1, comment on line 2, pose 0 on line 3, pose 7 on line 4.
    assert f"{tmp_path / 'poses.csv'}:4:" in lines[0]
    assert "pose 7 is unreachable: link " in lines[0]
    assert not out_file.exists()


def test_ik_warns_outside_stroke(tmp_path):
    params_file = tmp_path / "robot.json"
    write_parameters(str(params_file), default_nominal())
    # A 45 mm lift moves every carriage by 45 mm, beyond the +-40 mm strokes.
    write_poses_csv(tmp_path / "poses.csv", [[3, 0, 0, 45.0, 0, 0, 0]], comment=False)
    out = run_cli("ik", "--params", params_file, "--poses", tmp_path / "poses.csv",
                  "--out", tmp_path / "motors.csv")
    assert out.returncode == 0, out.stderr
    assert out.stderr.count("warning:") == 6
    assert "poses.csv:2: pose 3: h1 = 45 mm is outside its stroke [-40, 40] mm" in out.stderr


def test_fk_rejects_displacements_no_pose_closes(tmp_path):
    params_file = tmp_path / "robot.json"
    write_parameters(str(params_file), default_nominal())
    motors = tmp_path / "motors.csv"
    motors.write_text("pose,h1,h2,h3,h4,h5,h6\n0,0,0,0,0,0,0\n4,200,-200,0,0,0,0\n")
    out = run_cli("fk", "--params", params_file, "--motors", motors,
                  "--out", tmp_path / "poses.csv")
    assert out.returncode == 2
    assert f"{motors}:3: pose 4: no platform pose closes" in out.stderr
    assert not (tmp_path / "poses.csv").exists()


def test_bad_inputs_exit_2_with_location(tmp_path):
    params_file = tmp_path / "robot.json"
    params_file.write_text('{"links": [\n  {"P": [0, 0, 0]}\n]}\n')
    motors = tmp_path / "motors.csv"
    motors.write_text("pose,h1,h2,h3,h4,h5,h6\n0,0,0,0,0,0,zero\n")
    out = run_cli("fk", "--params", params_file, "--motors", motors, "--out", tmp_path / "p.csv")
    assert out.returncode == 2
    assert f"{params_file}: expected 6 links, found 1" in out.stderr
    good = tmp_path / "good.json"
    write_parameters(str(good), default_nominal())
    out = run_cli("fk", "--params", good, "--motors", motors, "--out", tmp_path / "p.csv")
    assert out.returncode == 2
    assert f"{motors}:2: h6 = 'zero' is not a number" in out.stderr
    assert not (tmp_path / "p.csv").exists()


def test_fk_warns_outside_stroke(tmp_path):
    params_file = tmp_path / "robot.json"
    write_parameters(str(params_file), default_nominal())
    motors = tmp_path / "motors.csv"
    motors.write_text("pose,h1,h2,h3,h4,h5,h6\n2,45,45,45,45,45,45\n")
    out = run_cli("fk", "--params", params_file, "--motors", motors,
                  "--out", tmp_path / "poses.csv")
    assert out.returncode == 0, out.stderr
    assert out.stderr.count("warning:") == 6
    assert f"{motors}:2: pose 2: h1 = 45 mm is outside its stroke [-40, 40] mm" in out.stderr
    # Vertical tracks: equal displacements lift the platform straight up by 45 mm.
    _, back = read_poses(str(tmp_path / "poses.csv"))
    assert np.allclose(back, [[0, 0, 45.0, 0, 0, 0]], atol=1e-8)
