"""The robot commands against grblHAL's own firmware, as a user runs them.

The peer is grblHAL 1.1f (build 20260817) compiled as its PC simulator with six
axes (``scripts/build-grblhal-sim.sh``, once into build/; skipped when no C
compiler and cmake are there), on a pseudo-terminal (``grblhal_firmware.py``).
Each configuration is a firmware of its own with its settings written at power-up
and restarted; the configurations run in parallel threads (each a firmware process
and CLI subprocesses) so that the module takes about as long as its slowest one.

The firmware's quirks, as measured (SOURCE.md) and worked with here:

- serial input is read at about 50 bytes/s: a G1 line of six axes takes about
  1.2 s to be acknowledged, longer when the machine is busy (the commands run with
  ``--reply-timeout 10``; 5 s in the run whose firmware is killed, which then waits
  for three silent replies), and the plans are short (home and three poses within +-4 mm / +-2 deg);
- there are no limit switches: ``$H`` with the shipped homing cycles ends in
  ALARM:9 once it has searched 1.5 times the travel at the seek rate, about 38 s
  with the shipped 200 mm and 500 mm/min (tested once, with ``$22=5`` and a travel
  of 80 mm: about 15 s, still longer than the reply timeout); a homing that succeeds is
  grblHAL's "manual" homing (``$22`` bit 5, no automatic cycles ``$44-$49=0``);
- after a soft reset (Ctrl-X) the next setting write hangs the firmware: settings
  are written only on a fresh start (``GrblHalFirmware.configure``), and the
  product never writes settings;
- defaults: 250 steps/mm, 500 mm/min, acceleration 10 mm/s^2, travel 200 mm,
  ``$376=7`` (A, B, C rotary), ``$22=0``, ``$10=511`` (MPos reported).

Every session that runs is checked pose by pose: the displacements commanded are
the twin's own closed-form inverse kinematics of the planned pose, and the
displacements read back are within the machine's resolution of them (half a step
plus half the last reported decimal, in mm, converted from inches where reported).
"""

import concurrent.futures
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from grblhal_firmware import FirmwareBuildError, GrblHalFirmware, build_simulator
from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.faults import ControllerStateError, ControllerTimeout
from ThreePlanesWorkbench.motion.grbl_replies import ALARM_TEXT, ERROR_TEXT, is_banner
from ThreePlanesWorkbench.motion.cmm import TwinSource
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.serial_link import TrafficLog
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.usecases.connection import ControllerOptions, connect_controller
from ThreePlanesWorkbench.usecases.drive import DriveSession, start_journal
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters

pytestmark = pytest.mark.slow  # end to end: the firmware's own sessions

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ENV = dict(os.environ, PYTHONPATH=ROOT)
OPTIONS = ["--reply-timeout", "10", "--poll", "0.1"]
LINEAR = [(376, 0)]  # the tracks are linear: A, B, C not rotary
ORIGIN = -45.0       # machine position of h = 0 on a homed machine (soft limits -200..0)


def robot(*args, cwd, timeout=180):
    return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", "robot", *args],
                          cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)


def session_args(port, journal="session.jsonl", *more):
    return ["session", "run", "--port", port, "--params", "nominal.json", "--poses",
            "plan.csv", "--journal", journal, "--cmm", "twin:5", *OPTIONS, *more]


def resolution(steps_per_mm, decimals=3, inch=False):
    """Half a step plus half the last reported decimal (mm)."""
    return 0.5 / steps_per_mm + 0.5 * 10.0 ** -decimals * (25.4 if inch else 1.0) + 1e-6


class Scenario:
    """One firmware configuration: its folder, firmware, campaign files and results."""

    def __init__(self, root, name, binary, twin, poses):
        self.folder = root / name
        self.folder.mkdir()
        write_parameters(str(self.folder / "nominal.json"), twin.nominal)
        write_poses(str(self.folder / "plan.csv"), range(len(poses)), poses)
        self.firmware = GrblHalFirmware(binary, str(self.folder / "firmware"))
        self.port = self.firmware.path
        self.results = {}
        self.started = None

    def run(self, *args, **kwargs):
        return robot(*args, cwd=self.folder, **kwargs)

    def journal(self, name="session.jsonl"):
        return Journal.open(str(self.folder / name), repair=False)

    def log(self, name):
        return (self.folder / name).read_text()

    def machine_position(self, work_offset=0.0):
        """The firmware's MPos (mm), read on a port of its own, without the product
        (WPos + ``work_offset`` when it reports work positions)."""
        import serial
        port = serial.Serial(self.port, 115200, timeout=0.05)
        try:
            port.reset_input_buffer()
            port.write(b"?")
            reply, deadline = b"", time.monotonic() + 5.0
            while b">" not in reply and time.monotonic() < deadline:
                reply += port.read(200)
        finally:
            port.close()
        text = reply.decode("ascii")
        key = "MPos:" if "MPos:" in text else "WPos:"
        field = text[text.index(key) + 5:].split("|")[0].rstrip(">\r\n")
        values = np.array([float(v) for v in field.split(",")])
        return values if key == "MPos:" else values + work_offset


# -- the configurations ------------------------------------------------------------------
def default_settings(s):
    """As shipped: $376=7 (A, B, C rotary) is warned of, the session runs to the end."""
    s.results["session"] = s.run(*session_args(s.port))
    s.results["final MPos"] = s.machine_position()


def steps_80(s):
    """80 steps/mm: 0.0125 mm per step, far above the old fixed 0.002 mm tolerance."""
    s.firmware.configure([(100 + k, 80) for k in range(6)] + LINEAR)
    s.results["session"] = s.run(*session_args(s.port))


def work_offset(s):
    """A G54 offset left by another program, and positions reported as WPos ($10=0).
    (This build keeps no G54 offset across a restart: it is set after power-up.)"""
    s.firmware.configure(LINEAR + [(10, 0)])
    s.firmware.send(["G10 L2 P1 X1 Y-2 Z0.5 A3"])
    s.results["session"] = s.run(*session_args(s.port))
    s.results["final MPos"] = s.machine_position(work_offset=np.array([1, -2, 0.5, 3, 0, 0]))


def homing_required(s):
    """$22=5: starts in ALARM:11; the session refuses, $X is not sent, $H ends in ALARM:9.
    The travel ($130-$135, soft limits off) only bounds the homing's search: 80 mm ends
    it after about 15 s instead of 38 s."""
    s.firmware.configure([(22, 5)] + [(130 + k, 80) for k in range(6)])
    s.results["session"] = s.run(*session_args(s.port))
    s.results["clear"] = s.run("move", "--port", s.port, "--params", "nominal.json",
                               "--pose", "0,0,0,0,0,0", "--clear-alarm", *OPTIONS)
    s.results["home"] = s.run("home", "--port", s.port, "--cycle", *OPTIONS)


def inch_reports(s):
    """$13=1: X, Y, Z reported in inches (4 decimals), A, B, C rotary ($376=7) in degrees."""
    s.firmware.configure([(13, 1)])
    s.results["session"] = s.run(*session_args(s.port))


def kill_and_restart(s):
    """Power cut (SIGKILL) during the move to the third pose, restart, resume."""
    s.firmware.configure(LINEAR)
    journal = s.folder / "session.jsonl"
    process = subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", "robot",
                                *session_args(s.port), "--reply-timeout", "5"], cwd=s.folder,
                               env=ENV,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_text().count('"record": "pose"') >= 2:
            log = s.folder / "session.jsonl.log"
            if log.read_text().count("> G90 G53 G1") >= 3:
                break
        time.sleep(0.05)
    time.sleep(1.5)  # the line is acknowledged, the axes are on their way
    s.firmware.kill()
    s.results["killed"] = process.communicate(timeout=60)
    s.results["killed rc"] = process.returncode
    s.firmware.start()
    s.results["resume"] = s.run("session", "resume", "--journal", "session.jsonl",
                                "--cmm", "twin:5", *OPTIONS)
    s.results["confirmed"] = s.run("session", "resume", "--journal", "session.jsonl",
                                   "--cmm", "twin:5", "--confirm-position", *OPTIONS)


def homed_origin_and_stop(s):
    """Manual homing with soft limits: origin required, checked against the travel; a
    stop (Ctrl-C) keeps the machine homed and out of Alarm. Hard limits are on ($21=1)
    with a 10 mm pull-off ($27): the firmware shrinks its envelope by it only for axes
    in a homing cycle, none here, so the stroke reaching machine -5 mm is not refused."""
    s.firmware.configure([(22, 33), (20, 1), (21, 1), (27, 10)]
                         + [(44 + k, 0) for k in range(6)] + LINEAR)
    s.results["no origin"] = s.run(*session_args(s.port))
    s.results["home"] = s.run("home", "--port", s.port, "--cycle", *OPTIONS)
    s.results["origin here"] = s.run(*session_args(s.port, "here.jsonl", "--origin", "here"))
    origin = ",".join([str(ORIGIN)] * 6)
    s.results["to origin"] = s.run("home", "--port", s.port, "--origin", origin, *OPTIONS)
    s.results["session"] = s.run(*session_args(s.port, "session.jsonl", "--origin", origin))
    s.results["final MPos"] = s.machine_position()
    # Ctrl-C, then SIGTERM (timeout, service managers) and SIGHUP (a closed terminal):
    # each mid-move, each must stop the firmware and leave it homed.
    for sig, name in ((signal.SIGINT, "stop"), (signal.SIGTERM, "term"),
                      (signal.SIGHUP, "hup")):
        interrupted_move(s, origin, sig, name)


def interrupted_move(s, origin, sig, name):
    """``robot move`` sent ``sig`` once the firmware acknowledged the move line, then a
    move back to home: results ``name``, ``name rc``, ``after name``; log ``name.log``."""
    process = subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", "robot", "move",
                                "--port", s.port, "--params", "nominal.json", "--origin", origin,
                                "--pose", "0,0,6,0,0,0", "--log", f"{name}.log",
                                # slow enough (about 12 s) that the signal always finds the
                                # axes moving, however loaded the machine is
                                "--feed", "30", *OPTIONS],
                               cwd=s.folder, env=ENV, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: [signal.signal(g, signal.SIG_DFL) for g in
                                                   (signal.SIGINT, signal.SIGHUP)])
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # until the move line is acknowledged
        path = s.folder / f"{name}.log"
        if path.exists() and "< ok" in path.read_text().partition("> G90 G53 G1")[2]:
            break
        time.sleep(0.05)
    time.sleep(0.3)
    process.send_signal(sig)  # the process this test started
    s.results["stopped" if name == "stop" else name] = process.communicate(timeout=60)
    s.results[f"{'stopped' if name == 'stop' else name} rc"] = process.returncode
    s.results[f"after {name}"] = s.run("move", "--port", s.port, "--params", "nominal.json",
                                       "--origin", origin, "--pose", "0,0,0,0,0,0", *OPTIONS)


def protocol(s):
    """Identification, code tables, the reset banner and the re-poll, on the Python API."""
    controller = open_controller(s.port, reply_timeout=3.0)
    try:
        s.results["firmware"] = controller.firmware
        s.results["warnings"] = list(controller.warnings)
        for command, key in (("$EE", "errors"), ("$EA", "alarms")):
            listing = []
            controller._command(command, collect=listing)
            s.results[key] = {int(line.split(":")[1].split("|")[0]): line for line in listing
                              if line.startswith(("[ERRORCODE:", "[ALARMCODE:"))}
        s.firmware.lose_status_reports(1)
        s.results["one lost"] = controller.status()
        s.firmware.lose_status_reports(2)
        try:
            controller.status()
        except ControllerTimeout as exc:
            s.results["two lost"] = exc
        s.results["lost"] = s.firmware.lost_reports
        s.results["log"] = list(controller.log.lines)
        controller.reset()
        try:
            controller._command("G4 P0", timeout=5.0)
        except Exception as exc:  # the test asserts what it is
            s.results["reset"] = exc
    finally:
        controller.close()


#: Longest first (seconds measured on a loaded 2-core machine: 65, 46, 45 with the shipped
#: travel, 17, 17, 15, 13, 11), so that the two at a time end together rather than one
#: long one last.
SCENARIOS = [homed_origin_and_stop, kill_and_restart, homing_required, steps_80, work_offset,
             inch_reports, default_settings, protocol]


def test_a_broken_firmware_build_fails_with_its_output_and_only_missing_tools_skip(
        tmp_path, monkeypatch):
    script = tmp_path / "build.sh"
    script.write_text("#!/bin/sh\necho 'protocol.c:12: error: expected ;' >&2\nexit 1\n")
    script.chmod(0o755)
    with pytest.raises(FirmwareBuildError, match=r"exit 1\):\nprotocol.c:12: error"):
        build_simulator(str(script))
    monkeypatch.setenv("PATH", str(tmp_path))  # neither cmake nor cc: a skip, not a failure
    binary, why = build_simulator(str(script))
    assert binary is None and why.startswith("cmake and cc not found")


def firmware_and_campaign(count):
    """The built simulator (skipped, saying why, when it cannot be built), the twin and
    a short plan: home and ``count`` poses within +-4 mm / +-2 deg."""
    binary, why = build_simulator()
    if binary is None:
        pytest.skip(f"grblHAL simulator not built: {why}")
    twin = make_twin(seed=5)
    poses = np.vstack([np.zeros(6), twin.random_poses(count, translation=4.0, rotation=2.0,
                                                      rng=np.random.default_rng(14))])
    return binary, twin, poses


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    binary, twin, poses = firmware_and_campaign(3)
    root = tmp_path_factory.mktemp("grblhal")
    scenarios = {f.__name__: Scenario(root, f.__name__, binary, twin, poses)
                 for f in SCENARIOS}

    def run(function):
        scenario = scenarios[function.__name__]
        scenario.started = time.monotonic()
        try:
            scenario.firmware.start()
            function(scenario)
        except Exception as exc:  # reported by the scenario's test
            scenario.results["crash"] = exc
        scenario.results["seconds"] = time.monotonic() - scenario.started
        return scenario
    # Two firmware processes at a time: each busy-waits at about 40 % of a core, and a
    # starved simulator was seen to end a move a step short ("idle but not at the
    # target", 0.0044 mm) when three ran beside the other pytest worker on 2 cores.
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            list(pool.map(run, SCENARIOS))
    finally:
        for scenario in scenarios.values():
            scenario.firmware.close()
    for name, scenario in scenarios.items():
        print(f"grblHAL {name}: {scenario.results['seconds']:.1f} s")
    return {"twin": twin, "poses": poses, **scenarios}


def result(runs, name):
    scenario = runs[name]
    assert "crash" not in scenario.results, repr(scenario.results.get("crash"))
    return scenario


def assert_every_pose_at_its_ik(runs, scenario, tolerance, journal="session.jsonl"):
    recorded = scenario.journal(journal).recorded()
    assert sorted(recorded) == list(range(len(runs["poses"])))
    ik = runs["twin"].motors_for(runs["poses"])  # the twin's own closed form
    gaps = []
    for k, record in recorded.items():
        assert np.allclose(record["h_commanded"], ik[k], atol=1e-6)
        gaps.append(np.abs(np.array(record["h_read"]) - ik[k]))
    gaps = np.array(gaps)
    assert np.all(gaps <= tolerance), gaps.max()
    return gaps


def one_error_line(completed):
    lines = [line for line in completed.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, completed.stderr
    return lines[0]


# -- the firmware named, its codes known ---------------------------------------------------
def test_firmware_identified_and_its_error_and_alarm_codes_known(runs):
    s = result(runs, "protocol")
    assert s.results["firmware"].family == "grblHAL"
    assert s.results["firmware"].axes == "XYZABC"
    assert set(s.results["errors"]) - {0} <= set(ERROR_TEXT), \
        sorted(set(s.results["errors"]) - set(ERROR_TEXT))
    assert set(s.results["alarms"]) <= set(ALARM_TEXT)
    assert "Home machine" in s.results["errors"][46] and "home" in ERROR_TEXT[46]
    assert "Homing required" in s.results["alarms"][11] and "homing required" in ALARM_TEXT[11]


def test_a_reset_is_recognised_by_its_grblhal_banner(runs):
    s = result(runs, "protocol")
    reset = s.results["reset"]
    assert type(reset).__name__ == "ControllerStateError" and "was reset" in str(reset)
    assert "GrblHAL 1.1f" in str(reset) and reset.position_lost
    assert is_banner("GrblHAL 1.1f ['$' or '$HELP' for help]")


# -- one re-poll before a lost status reply is a fault ------------------------------------
def test_one_lost_status_report_is_polled_again_two_are_a_fault(runs):
    s = result(runs, "protocol")
    assert s.results["one lost"][0] == "Idle"
    assert isinstance(s.results["two lost"], ControllerTimeout)
    assert "twice" in str(s.results["two lost"])
    assert s.results["lost"] == 3
    assert sum("polling once more" in line for line in s.results["log"]) == 2


# -- settings at connect; shipped defaults ----------------------------------------------
def test_default_settings_run_to_the_end_with_the_rotary_axes_warned_of(runs):
    s = result(runs, "default_settings")
    out = s.results["session"]
    assert out.returncode == 0, out.stderr
    warnings = [line for line in out.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "$376=7" in warnings[0] and "set $376=0" in warnings[0]
    assert_every_pose_at_its_ik(runs, s, resolution(250))
    last = runs["twin"].motors_for(runs["poses"][-1:])[0]
    assert np.all(np.abs(s.results["final MPos"] - last) <= resolution(250))


# -- arrival tolerance from steps/mm --------------------------------------------------------
def test_80_steps_per_mm_runs_to_the_end_within_half_a_step(runs):
    s = result(runs, "steps_80")
    out = s.results["session"]
    assert out.returncode == 0, out.stderr
    gaps = assert_every_pose_at_its_ik(runs, s, resolution(80))
    assert gaps.max() > 0.002  # the old fixed tolerance would have refused these arrivals
    assert "arrival tolerance 0.0068" in s.log("session.jsonl.log")


# -- machine coordinates, whatever the work offsets --------------------------------------
def test_a_g54_offset_and_work_positions_do_not_shift_the_moves(runs):
    s = result(runs, "work_offset")
    out = s.results["session"]
    assert out.returncode == 0, out.stderr
    assert_every_pose_at_its_ik(runs, s, resolution(250))
    log = s.log("session.jsonl.log")
    assert "work offset G54+G92+TLO = 1, -2, 0.5, 3, 0, 0 mm" in log
    last = runs["twin"].motors_for(runs["poses"][-1:])[0]
    assert np.all(np.abs(s.results["final MPos"] - last) <= resolution(250))


# -- inch reports converted, rotary axes not ----------------------------------------------
def test_inch_reports_are_converted_and_the_session_runs_to_the_end(runs):
    s = result(runs, "inch_reports")
    out = s.results["session"]
    assert out.returncode == 0, out.stderr
    # X, Y, Z in inches (0.0001 in), A, B, C rotary, in "degrees" with three decimals
    tolerance = np.r_[[resolution(250, 4, inch=True)] * 3, [resolution(250)] * 3]
    assert_every_pose_at_its_ik(runs, s, tolerance)


# -- homing required ------------------------------------------------------------------------
def test_homing_required_refuses_before_any_move_and_homing_alarms_are_named(runs):
    s = result(runs, "homing_required")
    session = s.results["session"]
    assert session.returncode == 1
    line = one_error_line(session)
    assert "must be homed first" in line and "robot home --cycle" in line
    assert not (s.folder / "session.jsonl").exists()
    assert "G1" not in s.log("session.jsonl.log")
    clear = s.results["clear"]
    assert clear.returncode == 1 and "robot home --cycle" in one_error_line(clear)
    assert "> $X" not in s.log("threeplanes-robot.log")  # error 46 is not asked for
    home = s.results["home"]
    assert home.returncode == 1
    assert "homing: Home" in home.stderr  # progress while the cycle runs
    line = one_error_line(home)
    assert "alarm 9" in line and "could not find the limit switch" in line


# -- origin, homing that succeeds, 8: stops that keep a homed machine homed ----------------
def test_homed_machine_origin_checked_session_runs_and_a_stop_keeps_it_homed(runs):
    s = result(runs, "homed_origin_and_stop")
    assert "--origin" in one_error_line(s.results["no origin"])
    assert s.results["home"].returncode == 0, s.results["home"].stderr
    here = one_error_line(s.results["origin here"])
    assert "soft limits" in here and "$130" in here
    assert s.results["to origin"].returncode == 0, s.results["to origin"].stderr
    out = s.results["session"]
    assert out.returncode == 0, out.stderr
    assert s.journal().header["options"]["origin"] == [ORIGIN] * 6
    assert_every_pose_at_its_ik(runs, s, resolution(250))
    last = runs["twin"].motors_for(runs["poses"][-1:])[0]
    assert np.all(np.abs(s.results["final MPos"] - ORIGIN - last) <= resolution(250))
    assert s.results["stopped rc"] == 130, s.results["stopped"]
    log = s.log("stop.log")
    assert "^Y (stop" in log and "^X" not in log and "Grbl" not in log.split("^Y")[1]
    after = s.results["after stop"]
    assert after.returncode == 0, after.stderr  # still homed, not in Alarm
    for sig, name in ((signal.SIGTERM, "term"), (signal.SIGHUP, "hup")):
        assert s.results[f"{name} rc"] == 128 + sig, s.results[name]
        assert f"interrupted by {sig.name}; a stop was sent" in s.results[name][1]
        log = s.log(f"{name}.log")
        assert f"stopping after: interrupted by {sig.name}" in log and "^Y (stop" in log
        assert "^X" not in log
        after = s.results[f"after {name}"]
        assert after.returncode == 0, after.stderr  # stopped short, homed, not in Alarm
        assert "< ok" in log.partition("> G90 G53 G1")[2]


# -- a power cut mid-session ------------------------------------------------------------
def test_resume_after_a_power_cut_refuses_until_confirmed_then_finishes(runs):
    s = result(runs, "kill_and_restart")
    assert s.results["killed rc"] == 1, s.results["killed"]
    resume = s.results["resume"]
    assert resume.returncode == 1
    line = one_error_line(resume)
    assert "position is unknown" in line and "--confirm-position" in line
    confirmed = s.results["confirmed"]
    assert confirmed.returncode == 0, confirmed.stderr
    assert_every_pose_at_its_ik(runs, s, resolution(250))
    records = [json.loads(line) for line in (s.folder / "session.jsonl").read_text().splitlines()]
    assert any(r.get("confirmed_position") is not None for r in records)
    assert sum(r["record"] == "pose" for r in records) == len(runs["poses"])


# -- STOP while a pose is measured --------------------------------------------------------
def test_stop_while_measuring_leaves_the_firmware_ready_for_the_next_run(tmp_path):
    """The panel's STOP while the robot stands at a pose being measured: the feed hold
    goes out at once and grblHAL holds from Idle (Hold:0), reading no line after it (as
    measured: a G1 then gets no 'ok'). The run records the pose measured at rest, ends
    Paused and completes the stop on its own thread (Ctrl-Y: Idle, position kept); the
    resumed run then drives the last pose to its IK. Its own firmware, apart from the
    module's scenarios, so that it runs alone."""
    binary, twin, poses = firmware_and_campaign(2)
    limits = MotionLimits.for_params(twin.nominal, max_feed=500.0)
    header = plan_session(twin.nominal, range(len(poses)), poses, limits, port="grblHAL")
    pressed = []
    with GrblHalFirmware(binary, str(tmp_path / "firmware")) as firmware:
        firmware.start()
        told = Diagnostics()
        controller = connect_controller(ControllerOptions(firmware.path, reply_timeout=10.0,
                                                          poll_interval=0.1), diagnostics=told)
        try:
            assert controller.firmware.family == "grblHAL"
            journal = start_journal(str(tmp_path / "j.jsonl"), header, controller)
            with DriveSession(journal, controller, TwinSource(twin)) as session:
                def reached(pose, h_read):
                    if pose == 1 and not pressed:
                        button = threading.Thread(
                            target=lambda: pressed.append(session.stop("STOP button")))
                        button.start()
                        button.join()
                first = session.run(on_reached=reached)
                held = controller.link.log.lines[:]
                state_after_stop, _ = controller.status()
                resumed = session.run()
        finally:
            controller.close()
    assert [item.message for item in told] == [
        "$376=7: the controller treats axes A, B, C (links 4, 5, 6) as rotary (degrees); "
        "the tracks are linear: set $376=0"]
    assert pressed == [True]
    assert (first.state, first.pose, first.recorded) == ("paused", 1, 2)
    assert (resumed.state, resumed.recorded) == ("done", 1), resumed.message()
    traffic = "\n".join(held)
    assert "> ! (feed hold, STOP button)" in traffic and "<Hold:0|" in traffic
    assert "^Y" in traffic.partition("<Hold:0|")[2]             # flushed once held
    assert state_after_stop == "Idle"
    recorded = Journal.open(str(tmp_path / "j.jsonl")).recorded()
    ik = twin.motors_for(poses)  # the twin's own closed form
    for k, record in recorded.items():
        assert np.allclose(record["h_read"], ik[k], atol=resolution(250))
    assert sorted(recorded) == [0, 1, 2]


# -- 8: a controller found holding; a STOP just before a move line ------------------------
def realtime_reply(firmware, data, until):
    """Write the real-time bytes ``data`` on a port of its own (another program) and
    return what the firmware answers, up to the line containing ``until``."""
    import serial
    port = serial.Serial(firmware.path, 115200, timeout=0.05)
    try:
        port.reset_input_buffer()
        port.write(data)
        reply, deadline = b"", time.monotonic() + 5.0
        while until not in reply or not reply.endswith(b"\n"):
            if time.monotonic() > deadline:
                raise RuntimeError(f"grblHAL: no {until!r} after {data!r}: {reply!r}")
            reply += port.read(200)
    finally:
        port.close()
    return reply.decode("ascii")


def test_a_firmware_found_holding_is_flushed_by_its_stop_and_stays_homed(tmp_path):
    """grblHAL homed (manual homing), then held from Idle by another program's STOP that
    never completed it: the product, connecting, finds Hold:0; held, the firmware reads
    no line, so no $I can say it is grblHAL. Ctrl-Y (its stop) flushes the hold and the
    next report says Idle, so no soft reset goes out: the machine stays homed (H:1 in
    its full report; a Ctrl-X there, as measured, leaves H:0)."""
    binary, why = build_simulator()
    if binary is None:
        pytest.skip(f"grblHAL simulator not built: {why}")
    log = io.StringIO()
    with GrblHalFirmware(binary, str(tmp_path / "firmware")) as firmware:
        firmware.start()
        firmware.configure([(22, 33)] + [(n, 0) for n in range(44, 50)] + LINEAR)
        firmware.send(["$H"])
        assert "|H:1|" in realtime_reply(firmware, b"\x87", b"FW:")
        assert "<Hold:0|" in realtime_reply(firmware, b"!?", b"Hold")
        controller = open_controller(firmware.path, log=TrafficLog(log), reply_timeout=10.0,
                                     poll_interval=0.1)
        try:
            family, state = controller.firmware.family, controller.state
        finally:
            controller.close()
        report = realtime_reply(firmware, b"\x87", b"FW:")
    traffic = log.getvalue()
    assert (family, state) == ("grblHAL", "Idle")
    assert "found holding (Hold:0) at connection" in traffic
    assert "the found hold is flushed by ^Y (grblHAL): Idle" in traffic
    assert "> ^X" not in traffic and "feed hold sent alone" not in traffic
    assert traffic.index("^Y") < traffic.index("> $I")
    assert report.startswith("<Idle|") and "|H:1|" in report      # still homed


def test_a_stop_just_before_a_move_line_ends_as_a_stop_on_the_firmware(tmp_path):
    """The STOP's ``!`` overtakes the move line in grblHAL's input (it reads lines at
    about 50 bytes/s, real-time bytes at once), which holds from Idle and never answers
    the line: the command's wait ends as a hold well within the 10 s reply timeout, the
    stop is completed with Ctrl-Y (the held line dropped, nothing moved), and the next
    move reaches its target."""
    binary, why = build_simulator()
    if binary is None:
        pytest.skip(f"grblHAL simulator not built: {why}")
    target = np.array([0.5, -0.5, 1.0, -1.0, 0.25, 0.75])
    log = io.StringIO()
    pressed = []
    with GrblHalFirmware(binary, str(tmp_path / "firmware")) as firmware:
        firmware.start()
        controller = open_controller(firmware.path, log=TrafficLog(log), reply_timeout=10.0,
                                     poll_interval=0.1)
        send_line = controller.link.send_line

        def send(text, *args, **kwargs):
            if " G1 " in text and not pressed:  # STOP from another thread, waited for
                button = threading.Thread(
                    target=lambda: pressed.append(controller.feed_hold("STOP")))
                button.start()
                button.join()
            return send_line(text, *args, **kwargs)
        controller.link.send_line = send
        try:
            start = time.monotonic()
            with pytest.raises(ControllerStateError) as info:
                controller.move_and_wait(target, 500.0, timeout=30.0)
            elapsed = time.monotonic() - start
            state, h_stopped = controller.status()
            h = controller.move_and_wait(target, 500.0, timeout=30.0)
        finally:
            controller.close()
    traffic = log.getvalue()
    assert pressed == [None]
    assert "a feed hold was sent meanwhile" in str(info.value) and info.value.stop_sent
    assert elapsed < 10.0
    stop = traffic.partition("> ! (STOP)")[2]
    assert "<Hold:0|" in stop and "^Y" in stop.partition("<Hold:0|")[2]
    assert state == "Idle" and np.allclose(h_stopped, 0.0)           # nothing moved
    assert np.allclose(h, target, atol=resolution(250))
