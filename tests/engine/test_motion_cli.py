"""The ``robot`` command as a user runs it: real subprocesses, a real pseudo-terminal, a
session killed with SIGKILL mid-way and resumed."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import read_motors, write_poses
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ENV = dict(os.environ, PYTHONPATH=ROOT)
# 5 s for a reply: a loaded machine is slow; no test here waits for one to time out
FAST = ["--reply-timeout", "5", "--poll", "0.01"]
POSE = "1,2,3,1,-1,2"


def robot(*args, cwd, timeout=60):
    return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "robot", *args],
                          cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=5)


@pytest.fixture
def files(tmp_path, twin):
    write_parameters(str(tmp_path / "nominal.json"), twin.nominal)
    poses = np.vstack([np.zeros(6), twin.random_poses(20)])
    write_poses(str(tmp_path / "plan.csv"), range(21), poses)
    return tmp_path, poses


def test_move_sends_link_i_on_the_ith_axis_and_logs_with_timestamps(files, twin):
    tmp, _ = files
    out = robot("move", "--port", "tpsim://?time_factor=0.01", "--params", "nominal.json",
                "--pose", POSE, *FAST, cwd=tmp)
    assert out.returncode == 0, out.stderr
    # the twin's own closed-form IK (independent of engine/robot/kinematics.py)
    h = twin.motors_for(np.array([[1.0, 2, 3, 1, -1, 2]]))[0]
    words = " ".join(f"{a}{v:.4f}" for a, v in zip("XYZABC", h))
    log = (tmp / "threeplanes-robot.log").read_text().splitlines()
    assert any(line.endswith(f"> G90 G53 G1 {words} F600.0") for line in log)
    assert any(line.endswith("< ok") for line in log)
    assert all(line[:4] == "2026" or line[:2] == "20" for line in log)
    printed = np.array(out.stdout.split("=")[1].split()[0].split(","), dtype=float)
    assert np.allclose(printed, h, atol=6e-4)


def test_refused_move_exits_2_and_sends_nothing(files):
    tmp, _ = files
    out = robot("move", "--port", "tpsim://?time_factor=0.01", "--params", "nominal.json",
                "--pose", "0,0,60,0,0,0", cwd=tmp)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "outside the stroke: link 1: h = " in lines[0]
    assert not (tmp / "threeplanes-robot.log").exists()   # the port was never opened
    out = robot("move", "--port", "tpsim://", "--params", "nominal.json", "--pose", "1,2", cwd=tmp)
    assert out.returncode == 2 and "is not six numbers" in out.stderr


def test_failed_move_on_a_pty_exits_1_with_the_robot_stopped(files):
    tmp, _ = files
    sim = ControllerSimulator("grbl", faults="alarm@1", time_factor=0.01)
    with PtyServer(sim) as server:
        out = robot("move", "--port", server.path, "--params", "nominal.json", "--pose", POSE,
                    *FAST, cwd=tmp)
    assert out.returncode == 1
    line, = out.stderr.strip().splitlines()
    assert line.startswith(f"error: {server.path}: controller alarm 1: hard limit")
    assert line.endswith("robot stopped (stop sent to the controller)")
    assert "!" in sim.received and not sim.is_moving()


def test_home_and_gcs_dialect(files):
    tmp, _ = files
    out = robot("home", "--port", "tpsim://?dialect=gcs&time_factor=0.01", "--dialect", "gcs",
                *FAST, cwd=tmp)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "h = " + ",".join(["0.0000"] * 6) + " mm"
    assert robot("ports", cwd=tmp).returncode == 0
    out = robot("home", "--port", "/nonexistent/ttyUSB9", cwd=tmp)
    assert out.returncode == 1
    line, = out.stderr.strip().splitlines()
    assert line.startswith("error: /nonexistent/ttyUSB9: cannot open the port")


def test_session_dry_run_prints_and_writes_nothing(files):
    tmp, _ = files
    out = robot("session", "run", "--dry-run", "--params", "nominal.json", "--poses",
                "plan.csv", "--journal", "j.jsonl", cwd=tmp)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("would send: G90 G53 G1 X") == 21
    assert not (tmp / "j.jsonl").exists() and not (tmp / "j.jsonl.log").exists()


def wait_for_poses(path, count, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(path):
            with open(path, "rb") as f:
                if f.read().count(b'"record": "pose"') >= count:
                    return
        time.sleep(0.005)
    raise AssertionError(f"the session did not record {count} poses in {timeout} s")


def test_session_killed_mid_way_resumes_and_records_every_pose_once(files, twin):
    tmp, poses = files
    # Motion at 1/20 of real time: a typical 15 mm move at 600 mm/min takes ~75 ms, so the
    # kill lands while the robot is moving or being measured.
    sim = ControllerSimulator("grbl", time_factor=0.05)
    journal = str(tmp / "session.jsonl")
    with PtyServer(sim) as server:
        common = ["--port", server.path, "--journal", journal, "--cmm", "twin:5", *FAST]
        first = subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", "robot",
                                  "session", "run", "--params", "nominal.json", "--poses",
                                  "plan.csv", *common], cwd=tmp, env=ENV,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            wait_for_poses(journal, 7)
            time.sleep(0.03)
        finally:
            first.send_signal(signal.SIGKILL)   # the process this test started
            first.communicate()
        assert first.returncode == -signal.SIGKILL
        recorded_before = len(Journal.open(journal, repair=False).recorded())
        assert 7 <= recorded_before < 21
        sim.time_factor = 0.01  # only the killed run needs moves that last
        second = robot("session", "resume", *common, "--export", "out", cwd=tmp)
        # nothing left to do; the port comes from the journal
        third = robot("session", "resume", "--journal", journal, "--cmm", "twin:5", *FAST,
                      cwd=tmp)
    assert second.returncode == 0, second.stderr
    assert f"recorded {21 - recorded_before} poses (21 of 21)" in second.stdout
    final = Journal.open(journal)
    numbers = [r["pose"] for r in final.records if r["record"] == "pose"]
    assert sorted(numbers) == list(range(21))          # every pose exactly once
    assert [r["record"] for r in final.records].count("resume") == 2
    pose_numbers, h = read_motors(str(tmp / "out" / "motors.csv"))
    assert list(pose_numbers) == list(range(21))
    assert np.allclose(h, twin.motors_for(poses), atol=6e-4)
    header = json.loads(open(journal).readline())
    assert header["options"]["port"] == server.path
    assert third.returncode == 0 and "recorded 0 poses (21 of 21)" in third.stdout


def test_session_fault_exits_1_and_names_the_resume(files):
    tmp, _ = files
    port = "tpsim://?time_factor=0.01&faults=garble@3"
    out = robot("session", "run", "--port", port, "--params", "nominal.json", "--poses",
                "plan.csv", "--journal", "j.jsonl", "--cmm", "twin:5", *FAST, cwd=tmp)
    assert out.returncode == 1
    last = out.stderr.strip().splitlines()[-1]
    assert "session paused at pose 2" in last and "garbled" in last
    assert "2 of 21 poses recorded" in last and "robot session resume --journal j.jsonl" in last
    assert sorted(Journal.open(str(tmp / "j.jsonl")).recorded()) == [0, 1]
    again = robot("session", "run", "--port", port, "--params", "nominal.json", "--poses",
                  "plan.csv", "--journal", "j.jsonl", "--cmm", "twin:5", cwd=tmp)
    assert again.returncode == 2 and "exists already" in again.stderr


def test_simulator_command_serves_a_pty_any_program_can_open(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", "robot",
                             "simulator", "--time-factor", "0.01"], cwd=tmp_path, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/pts/")
        controller = open_controller(path, reply_timeout=1.0, poll_interval=0.01)
        target = np.array([1.0, 2, 3, 4, 5, 6])
        assert np.allclose(controller.move_and_wait(target, 600.0, 5.0), target)
        controller.close()
    finally:
        proc.send_signal(signal.SIGTERM)       # the process this test started
        proc.communicate(timeout=10)
    assert proc.returncode == 0


def test_ctrl_c_during_a_move_stops_the_robot(files):
    tmp, _ = files
    sim = ControllerSimulator("grbl", time_factor=1.0)     # real time: the move takes ~4 s
    with PtyServer(sim) as server:
        proc = subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", "robot", "move",
                                 "--port", server.path, "--params", "nominal.json", "--pose",
                                 "0,0,20,0,0,0", "--feed", "300", *FAST], cwd=tmp, env=ENV,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                # A run started in the background (CI, nohup) inherits an
                                # ignored SIGINT: give the child the default, as a terminal has.
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        deadline = time.monotonic() + 30
        while not sim.is_moving() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sim.is_moving()
        proc.send_signal(signal.SIGINT)       # the process this test started
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 130, err
        assert "interrupted" in err
        assert "!" in sim.received and not sim.is_moving()
        assert 0 < sim.position()[0] < 20


def test_a_simulator_url_names_the_dialect_and_a_contradiction_is_refused(files):
    folder, _ = files
    url = "tpsim://dialect-cli?dialect=gcs&time_factor=0.01"
    run = robot("move", "--port", url, "--params", "nominal.json", "--pose", POSE, *FAST,
                cwd=folder)
    assert run.returncode == 0, run.stderr
    run = robot("move", "--port", url, "--dialect", "grbl", "--params", "nominal.json",
                "--pose", POSE, *FAST, cwd=folder)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"error: the dialect is grbl but the simulated controller of {url} speaks gcs: "
        f"give one of the two"]


def test_a_controller_of_the_other_dialect_is_named(files):
    folder, _ = files
    server = PtyServer(ControllerSimulator("gcs", time_factor=0.01)).start()
    try:
        run = robot("move", "--port", server.path, "--params", "nominal.json", "--pose", POSE,
                    "--reply-timeout", "0.3", "--poll", "0.01", cwd=folder)
    finally:
        server.stop()
    assert run.returncode == 1
    assert "is it a gcs controller? the dialect spoken was grbl" in run.stderr


def test_bad_simulator_limits_name_their_option(tmp_path):
    run = robot("simulator", "--limits", "5:4", cwd=tmp_path)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        "error: --limits '5:4': LO <= 0 <= HI and LO < HI required (mm; home is h = 0)"]


def test_session_run_and_resume_on_a_pi_gcs_controller(files, twin):
    """A PI controller's identity is its *IDN? text (no steps/mm to compare): the journal
    is started and resumed on it as on grbl (it once failed with a TypeError)."""
    tmp, poses = files
    write_poses(str(tmp / "three.csv"), range(3), poses[:3])
    url = "tpsim://cli-gcs-session?dialect=gcs&time_factor=0.01"
    out = robot("session", "run", "--port", url, "--dialect", "gcs", "--params", "nominal.json",
                "--poses", "three.csv", "--journal", "gcs.jsonl", "--cmm", "twin:5", *FAST,
                cwd=tmp)
    assert out.returncode == 0, out.stderr
    assert "recorded 3 poses (3 of 3)" in out.stdout
    journal = Journal.open(str(tmp / "gcs.jsonl"))
    assert journal.header["options"]["dialect"] == "gcs"
    assert "controller" not in journal.header["options"]
    # A new process: a new simulated controller at h = 0, not where the robot was left.
    out = robot("session", "resume", "--journal", "gcs.jsonl", "--cmm", "twin:5", *FAST,
                cwd=tmp)
    assert out.returncode == 1 and "its position is lost" in out.stderr, out.stderr
    out = robot("session", "resume", "--journal", "gcs.jsonl", "--cmm", "twin:5",
                "--confirm-position", *FAST, cwd=tmp)
    assert out.returncode == 0, out.stderr
    assert "recorded 0 poses (3 of 3)" in out.stdout
    assert [r["record"] for r in Journal.open(str(tmp / "gcs.jsonl")).records][-2:] == \
        ["resume", "resume"]


def test_home_cycle_on_a_pi_controller_reports_its_end(files):
    """FRF on a PI controller: the command's progress line comes once, at the end (it
    once failed with a TypeError: GCS's home_cycle took no progress)."""
    tmp, _ = files
    out = robot("home", "--cycle", "--port", "tpsim://?dialect=gcs&time_factor=0.01",
                "--dialect", "gcs", *FAST, cwd=tmp)
    assert out.returncode == 0, out.stderr
    assert out.stderr.strip().splitlines()[-1].startswith("homing: referenced, h = 0.0000,")
    assert out.stdout.startswith("h = 0.0000,")
