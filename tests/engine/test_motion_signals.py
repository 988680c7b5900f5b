"""Every signal that ends a driving command stops the robot as Ctrl-C does.

Real subprocesses of ``robot move`` / ``robot home --cycle`` / ``robot session run``
against the project's controller simulator on a real pseudo-terminal, sent a real
signal (SIGINT, SIGTERM, SIGHUP) while the axes move, and a closed terminal: the
command's own controlling terminal hung up (the kernel sends SIGHUP and the
terminal then refuses writes). Each must send the feed hold, leave the axes at
rest short of the target, journal the interruption (sessions) and exit 128 + the
signal's number.
"""
import fcntl
import json
import os
import pty
import signal
import subprocess
import sys
import termios
import time

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ENV = dict(os.environ, PYTHONPATH=ROOT)
# 5 s for a reply: a loaded machine is slow; no test here waits for one to time out
FAST = ["--reply-timeout", "5", "--poll", "0.01"]
SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]


def _default_signals():
    # A test run in the background inherits ignored signals (nohup, CI): give the child
    # the dispositions a terminal's foreground job has.
    for sig in SIGNALS:
        signal.signal(sig, signal.SIG_DFL)


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=5)


@pytest.fixture(scope="module")
def up_20(twin):
    """The motor displacements of the pose 20 mm up (the twin's own closed-form IK)."""
    return twin.motors_for(np.array([[0.0, 0, 20, 0, 0, 0]]))[0]


@pytest.fixture
def folder(tmp_path, twin):
    write_parameters(str(tmp_path / "nominal.json"), twin.nominal)
    # home, then a pose 20 mm up: about 4 s at 300 mm/min in real time
    write_poses(str(tmp_path / "plan.csv"), range(2),
                np.array([np.zeros(6), [0, 0, 20, 0, 0, 0]]))
    return tmp_path


def _start(args, cwd, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", "robot", *args],
                            cwd=cwd, env=ENV, text=True, **kwargs)


def _wait_moving(sim, process, target_axis=2):
    deadline = time.monotonic() + 30
    while not sim.is_moving() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.01)
    assert sim.is_moving(), "the move never started"
    time.sleep(0.2)  # well inside the move


def _assert_stopped_short(sim, target):
    """Feed hold sent, the axes at rest, each strictly between home (0) and ``target``."""
    assert "!" in sim.received, "no feed hold sent"
    time.sleep(0.3)
    assert not sim.is_moving()
    reached = np.asarray(sim.position(), float)
    target = np.asarray(target, float)
    assert np.all(np.abs(target) > 1.0)
    assert np.all((np.minimum(0, target) < reached) & (reached < np.maximum(0, target))), \
        (reached, target)


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: s.name)
def test_a_signal_during_robot_move_stops_the_robot_and_exits_128_plus_its_number(folder, up_20, sig):
    sim = ControllerSimulator("grbl", time_factor=1.0)
    with PtyServer(sim) as server:
        process = _start(["move", "--port", server.path, "--params", "nominal.json",
                          "--pose", "0,0,20,0,0,0", "--feed", "300", *FAST], folder,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=_default_signals)
        try:
            _wait_moving(sim, process)
            process.send_signal(sig)  # the process this test started
            _, err = process.communicate(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 128 + sig, err
        assert err.strip().splitlines()[-1] == (f"error: interrupted by {sig.name}; a stop "
                                                f"was sent to the controller")
        _assert_stopped_short(sim, up_20)
        log = (folder / "threeplanes-robot.log").read_text()
        assert f"stopping after: interrupted by {sig.name}" in log


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: s.name)
def test_a_signal_during_a_session_move_stops_it_and_is_journaled(folder, up_20, sig):
    sim = ControllerSimulator("grbl", time_factor=1.0)
    with PtyServer(sim) as server:
        process = _start(["session", "run", "--port", server.path, "--params", "nominal.json",
                          "--poses", "plan.csv", "--journal", "j.jsonl", "--cmm", "twin:5",
                          "--feed", "300", *FAST], folder,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=_default_signals)
        try:
            # pose 0 (home) does not move; wait for the move to pose 1
            _wait_moving(sim, process)
            process.send_signal(sig)  # the process this test started
            _, err = process.communicate(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 128 + sig, err
        _assert_stopped_short(sim, up_20)
    records = [json.loads(line) for line in (folder / "j.jsonl").read_text().splitlines()]
    faults = [r for r in records if r.get("record") == "fault"]
    assert faults == [dict(faults[0], pose=1, kind="interrupted",
                           message=f"interrupted by {sig.name}", stop_sent=True)]
    assert [r["pose"] for r in records if r.get("record") == "pose"] == [0]


def test_a_session_stopped_part_way_by_a_signal_resumes_and_records_every_pose_once(folder,
                                                                                   up_20):
    sim = ControllerSimulator("grbl", time_factor=1.0)
    with PtyServer(sim) as server:
        process = _start(["session", "run", "--port", server.path, "--params", "nominal.json",
                          "--poses", "plan.csv", "--journal", "j.jsonl", "--cmm", "twin:5",
                          "--feed", "300", *FAST], folder,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=_default_signals)
        try:
            _wait_moving(sim, process)
            process.send_signal(signal.SIGTERM)  # the process this test started
            _, err = process.communicate(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 143, err
        _assert_stopped_short(sim, up_20)
        held = np.asarray(sim.position(), float)
        sim.time_factor = 0.01  # only the stopped move needs real time, not the resume's
        resumed = subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "robot",
                                  "session", "resume", "--port", server.path, "--journal",
                                  "j.jsonl", "--cmm", "twin:5", *FAST], cwd=folder, env=ENV,
                                 text=True, capture_output=True, timeout=120)
        assert resumed.returncode == 0, resumed.stderr
        np.testing.assert_allclose(sim.position(), up_20, atol=0.01)
    records = [json.loads(line) for line in (folder / "j.jsonl").read_text().splitlines()]
    fault, = [r for r in records if r.get("record") == "fault"]
    # where the robot was held, read back after the stop (grbl reports 0.001 mm)
    np.testing.assert_allclose(fault["h_known"], held, atol=0.001)
    assert [r["pose"] for r in records if r.get("record") == "pose"] == [0, 1]


def test_sigterm_during_a_homing_cycle_stops_it(folder):
    sim = ControllerSimulator("grbl", time_factor=1.0)
    with PtyServer(sim) as server:
        controller = open_controller(server.path, reply_timeout=1.0, poll_interval=0.01)
        controller.move_and_wait(np.full(6, 30.0), 6000.0, 30.0)
        controller.close()
        process = _start(["home", "--port", server.path, "--cycle", *FAST], folder,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=_default_signals)
        try:
            _wait_moving(sim, process)
            process.send_signal(signal.SIGTERM)  # the process this test started
            _, err = process.communicate(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 143, err
        assert "interrupted by SIGTERM; a stop was sent" in err
        _assert_stopped_short(sim, [30.0] * 6)


def test_a_closed_terminal_stops_the_robot(folder, up_20):
    """The command runs on its own terminal (session leader, the terminal its stdin,
    stdout and stderr); closing the terminal's master side is a hang-up: SIGHUP, and
    every later write to the terminal fails (EIO). It must still stop and exit 129."""
    sim = ControllerSimulator("grbl", time_factor=1.0)
    master, slave = pty.openpty()

    def own_terminal():
        _default_signals()
        os.setsid()
        fcntl.ioctl(0, termios.TIOCSCTTY, 0)

    with PtyServer(sim) as server:
        process = _start(["move", "--port", server.path, "--params", "nominal.json",
                          "--pose", "0,0,20,0,0,0", "--feed", "300", *FAST], folder,
                         stdin=slave, stdout=slave, stderr=slave, preexec_fn=own_terminal)
        os.close(slave)
        try:
            _wait_moving(sim, process)
            os.close(master)  # the terminal closes: the kernel hangs it up
            process.wait(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 129
        _assert_stopped_short(sim, up_20)
    assert "stopping after: interrupted by SIGHUP" in (folder / "threeplanes-robot.log").read_text()
