"""The robot commands with a drive model in the parameters: commands from where the robot
stands (sequence aware), and a pose the model cannot reach refused before anything moves."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.drive_model import DriveModel
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.session import MeasurementSession
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ENV = dict(os.environ, PYTHONPATH=ROOT)
FAST = ["--reply-timeout", "1", "--poll", "0.01"]
BACKLASH_MM = 6e-3
#: Commands are sent with 4 decimals (mm).
SENT_MM = 6e-5


def robot(*args, cwd, timeout=60):
    return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "robot", *args],
                          cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def drive_params(tmp_path):
    """A parameters file: the twin's nominal geometry with a drive model (added key)."""
    twin = make_twin(seed=5)
    data = twin.nominal.to_dict()
    drive = DriveModel(5.0, np.linspace(-1.5e-3, 1.5e-3, 6), np.full((6, 1), 2e-3),
                       np.full((6, 1), -1e-3), np.full(6, BACKLASH_MM))
    data["drive_model"] = drive.to_dict()
    (tmp_path / "drive.json").write_text(json.dumps(data))
    params = read_parameters(str(tmp_path / "drive.json"))
    return tmp_path, params, drive


def sent_commands(log_path):
    """The G1 targets (n, 6) mm in the traffic log, in order."""
    out = []
    for line in log_path.read_text().splitlines():
        if "> G90 G53 G1 " in line:
            words = line.split("G1 ")[1].split()[:6]
            out.append([float(w[1:]) for w in words])
    return np.array(out)


def test_session_run_refuses_a_pose_within_the_backlash_before_the_first_move(drive_params):
    tmp, _, _ = drive_params
    write_poses(str(tmp / "plan.csv"), [0, 1], [[0, 0, 1.0, 0, 0, 0], [0, 0, 0.999, 0, 0, 0]])
    out = robot("session", "run", "--port", "tpsim://?time_factor=0.01", "--params",
                "drive.json", "--poses", "plan.csv", "--journal", "j.jsonl", "--cmm", "twin:5",
                *FAST, cwd=tmp)
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "pose 1" in lines[0] and "backlash" in lines[0], out.stderr
    assert "plan.csv" in lines[0]
    assert not (tmp / "j.jsonl").exists()


def test_robot_move_commands_the_drive_models_inverse_from_where_the_robot_stands(
        drive_params):
    tmp, params, drive = drive_params
    first, second = [0.0, 0.0, 4.0, 0.0, 0.0, 0.0], [1.0, -1.0, 2.0, 0.5, -0.5, 1.0]
    sim = ControllerSimulator("grbl", time_factor=0.01)
    with PtyServer(sim) as server:
        outs = [robot("move", "--port", server.path, "--params", "drive.json", "--pose",
                      ",".join(map(str, pose)), *FAST, cwd=tmp) for pose in (first, second)]
    for out in outs:
        assert out.returncode == 0, out.stderr
    sent = sent_commands(tmp / "threeplanes-robot.log")
    assert len(sent) == 2
    carriages = inverse_kinematics(params, pose_to_matrix(np.array([first, second])))
    # The second move from where the first left the robot (its read-back): the drive's
    # forward map of what was sent puts the carriages where the geometry wants them (each
    # motor's direction that of its move; slope ~1: the rounding of the words).
    stood = np.array(outs[0].stdout.split("=")[1].split()[0].split(","), dtype=float)
    up = np.where(sent[1] > stood, 1.0, 0.0)
    np.testing.assert_allclose(drive.carriage(sent[1], up), carriages[1], atol=SENT_MM)
    # ... the commands of the sequence-aware inverse
    # the first from home, every direction unknown (all motors move)
    expected_first, ok = drive.commands_for(carriages[:1], np.zeros(6), np.full(6, np.nan))
    assert ok.all()
    np.testing.assert_allclose(sent[0], expected_first[0], atol=SENT_MM)
    expected_second, ok = drive.commands_for(carriages[1:], stood, np.full(6, np.nan))
    assert ok.all()
    np.testing.assert_allclose(sent[1], expected_second[0], atol=SENT_MM)
    # ... which differs from the commands of the two poses driven from home by a backlash
    from_home, _ = drive.commands_for(carriages[1:])
    assert np.abs(from_home[0] - expected_second[0]).max() > BACKLASH_MM / 2


def test_a_session_started_away_from_home_commands_from_where_the_robot_is(drive_params):
    tmp, params, drive = drive_params
    twin = make_twin(seed=5)
    vectors = twin.random_poses(3, rng=np.random.default_rng(8))
    limits = MotionLimits.for_params(params, "-40:40")
    journal = Journal.create(str(tmp / "j.jsonl"),
                             plan_session(params, [0, 1, 2], vectors, limits))
    controller = open_controller("tpsim://away?time_factor=0.01", reply_timeout=1.0,
                                 poll_interval=0.005)
    try:
        # the robot was moved elsewhere (after a fault, by hand...) before the session
        elsewhere = journal.plan()[1].h + 0.5
        controller.move_and_wait(elsewhere, 600.0, 30.0)
        stood = np.asarray(controller.position(), dtype=float)
        session = MeasurementSession(journal, controller)
        planned = session.next_pose()
        h_read = session.drive(planned)
        carriage = inverse_kinematics(params, pose_to_matrix(vectors[:1]))
        moves = [r for r in journal.records if r["record"] == "move"]
        up = np.where(np.array(moves[0]["h"]) > stood, 1.0, 0.0)
        np.testing.assert_allclose(drive.carriage(moves[0]["h"], up), carriage[0], atol=1e-9)
        assert moves[0]["up"] == up.tolist()
        expected, ok = drive.commands_for(carriage, stood, np.full(6, np.nan))
        assert ok.all()
        np.testing.assert_allclose(moves[0]["h"], expected[0], atol=1e-9)
        np.testing.assert_allclose(h_read, expected[0], atol=1e-3)
        assert np.abs(expected[0] - journal.plan()[0].h).max() > BACKLASH_MM / 2
        session.close()
    finally:
        controller.close()
