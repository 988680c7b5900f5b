"""A live CMM over I++ DME feeding a measurement session.

The CMM is :mod:`motion.ipp_simulator`, which behaves as I++ DME 1.4.3 says:
it reports the centre of the probe's ball (and ER), holds an error until
ClearAllErrors, refuses motion until homed, stops a move that comes into
the material with 2504 "Collision" and sends events between the lines of
an answer. Its part is the digital twin's corner at the TRUE pose for the
simulated controller's present position; the session sees only what the
I++ client reports. (The response parser's tests: test_motion_ipp_response.py.)
"""
import functools
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from scipy.optimize import nnls

from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.motion import simulator as sim_module
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.ipp import IppClient
from ThreePlanesWorkbench.motion.ipp_source import IppSource
from ThreePlanesWorkbench.motion.ipp_simulator import CornerPart, IppServer, SimulatedCmm
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.session import MeasurementSession, SessionPaused
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# A reply takes microseconds; 1 s leaves room for a loaded machine.
FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}
POSES = 4
PER_POSE = 12          # 4 points on each of the 3 planes
RADIUS = 1.5           # the simulated tool's ball, mm
NOISE_MM = 0.001       # the simulated CMM's noise, 1 sigma per coordinate


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=21, noise_um=0.0)


def true_frame(twin, sim):
    """mTp of the twin's TRUE pose where the simulated robot stands (solved once per h)."""
    @functools.lru_cache(maxsize=16)
    def solved(h):
        return twin.mTb @ twin.true_pose(np.array(h))
    return lambda: solved(tuple(sim.position()))


class Rig:
    """The simulated controller, the CMM standing over the twin's corner, a plan."""

    def __init__(self, twin, tmp_path, name, **cmm_options):
        self.twin = twin
        self.sim = sim_module.named(name, time_factor=0.01)
        self.url = f"tpsim://{name}"
        part = CornerPart(true_frame(twin, self.sim), twin.plane_normals)
        options = dict(homed=True, noise_mm=NOISE_MM, tools={"Probe1": RADIUS, "Star2": 2.5},
                       home_position=twin.mTb[:3, 3] + [0.0, 0.0, 120.0])
        options.update(cmm_options)
        self.cmm = SimulatedCmm(part, **options)
        self.poses = np.vstack([np.zeros(6), twin.random_poses(POSES - 1,
                                                               rng=np.random.default_rng(5))])
        limits = MotionLimits.for_params(twin.nominal, max_feed=3000.0)
        self.header = plan_session(twin.nominal, np.arange(POSES), self.poses, limits)
        self.journal_path = str(tmp_path / f"{name}.jsonl")
        self.touch_points = twin.measure(np.zeros((1, 6)))

    def journal(self):
        return Journal.create(self.journal_path, self.header)

    def source(self, port, **options):
        client = IppClient("127.0.0.1", port, timeout=options.pop("timeout", 5.0),
                           confirm_clear=options.pop("confirm_clear", None))
        return IppSource(client, self.touch_points, self.poses, **options)


def distance_to_corner(points, corner, normals):
    """Distance of each point to the material {y: N (y - o) <= 0}, by Moreau's
    decomposition: the distance to a convex cone is the length of the projection on
    its polar cone, the cone spanned by the normals (a non-negative least squares)."""
    return np.array([np.linalg.norm(normals.T @ nnls(normals.T, p - corner)[0])
                     for p in np.atleast_2d(points)])


def moves_clear(twin, moves, radius, step=0.1):
    """The least distance from the part of the ball's centre over every move (sampled
    every ``step`` mm), independent of the simulator's own collision test."""
    least = np.inf
    for start, end, mTp in moves:
        normals = twin.plane_normals @ mTp[:3, :3].T
        count = max(2, int(np.ceil(np.linalg.norm(end - start) / step)) + 1)
        samples = start + np.linspace(0, 1, count)[:, None] * (end - start)
        least = min(least, distance_to_corner(samples, mTp[:3, 3], normals).min())
    return least


def surface_distances(twin, journal):
    """Distance of every recorded point from its true plane at the true pose of its h."""
    out = []
    for record in journal.recorded().values():
        mTp = twin.mTb @ twin.true_pose(np.array(record["h_read"]))
        for j, plane in enumerate(record["planes"]):
            normal = mTp[:3, :3] @ twin.plane_normals[j]
            out.extend((np.array(plane["xyz"]) - mTp[:3, 3]) @ normal)
    return np.array(out)


# -- the simulated CMM as the specification says -------------------------------------------
def test_simulator_holds_errors_refuses_unhomed_and_stops_a_move_through_the_part(tmp_path,
                                                                                   twin):
    rig = Rig(twin, tmp_path, "ipp-spec", homed=False)
    corner = twin.mTb[:3, 3]
    normals = twin.plane_normals @ twin.mTb[:3, :3].T
    above = [corner + 15.0 * n + 12.0 * np.cross(n, normals[(k + 1) % 3])
             for k, n in enumerate(normals)]
    with IppServer(rig.cmm) as server:
        client = IppClient("127.0.0.1", server.port, timeout=2.0)
        client.open()
        with pytest.raises(CmmError, match="Protocol error"):
            client.command("StartSession()")
        with pytest.raises(CmmError, match="Use ClearAllErrors to continue"):
            client.command("IsHomed()")
        client.command("ClearAllErrors()")
        assert client.is_homed() is False
        with pytest.raises(CmmError, match="not homed"):
            client.go_to(above[0])
        client.command("ClearAllErrors()")
        client.command("Home()")
        assert client.is_homed() is True
        client.go_to(above[0] + 40 * normals[0])
        assert rig.cmm.collisions == []
        # straight through the corner: the old client's alpha -> beta move
        through = corner - 0.5 * normals.sum(axis=0)
        with pytest.raises(CmmError, match="'Collision' \\(2504, severity 3\\)"):
            client.go_to(through)
        assert len(rig.cmm.collisions) == 1
        # stopped at the last free sample before the ball came into the part
        assert distance_to_corner(rig.cmm.position, corner, normals)[0] == pytest.approx(
            RADIUS, abs=0.06)
        # the error is held, also for a new connection, until ClearAllErrors
        client.close()
        other = IppClient("127.0.0.1", server.port, timeout=2.0)
        with pytest.raises(CmmError, match="holds an error.*--clear-errors"):
            other.open()
        other.confirm_clear = lambda text: "Collision" in text or "error" in text
        other.open()
        assert other.is_homed() is True
        # events between the lines of an answer are logged, not taken as the answer
        other.command("OnPtMeasReport(ER(), IJK(), X(), Y(), Z())")
        other.go_to(corner + 10 * normals[0] + 8 * np.cross(normals[0], normals[1]))
        touch = other.pt_meas(corner + 8 * np.cross(normals[0], normals[1]), normals[0])
        other.close()
    assert touch.radius == RADIUS and np.allclose(touch.ijk, normals[0], atol=1e-5)
    assert distance_to_corner(touch.centre, corner, normals)[0] == pytest.approx(RADIUS,
                                                                                abs=0.01)
    assert any(" event E0000: # GoTo(X(" in line for line in other.log.lines)


# -- sessions ------------------------------------------------------------------------------
def test_session_over_ipp_measures_the_true_surfaces_without_touching_the_part(tmp_path,
                                                                              twin):
    rig = Rig(twin, tmp_path, "ipp-session")
    with IppServer(rig.cmm) as server:
        source = rig.source(server.port)
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)
        assert session.run() == POSES
        controller.close()
        source.close()
    journal = Journal.open(rig.journal_path)
    distances = surface_distances(twin, journal)
    # noise 1 um per coordinate, grbl's read-back h rounded to 0.5 um: 6 um is > 5 sigma
    assert np.abs(distances).max() < 0.006, np.abs(distances).max()
    # the ball's centres, 1.5 mm out along the normal, are journaled beside the points
    for record in journal.recorded().values():
        for plane in record["planes"]:
            offsets = np.array(plane["centre"]) - np.array(plane["xyz"])
            assert np.allclose(offsets, RADIUS * np.array(plane["ijk"]), atol=1e-9)
            assert plane["radius"] == [RADIUS] * 4 and plane["tool"] == "Probe1"
    assert rig.cmm.collisions == [] and rig.cmm.pt_meas_count == PER_POSE * POSES
    least = moves_clear(twin, rig.cmm.moves, RADIUS)
    assert least >= RADIUS - 1e-6, least          # the ball touches only where it measures
    # the straight move the old client made from alpha to beta crosses the part at every pose
    for record in journal.recorded().values():
        mTp = twin.mTb @ twin.true_pose(np.array(record["h_read"]))
        normals = twin.plane_normals @ mTp[:3, :3].T
        alpha, beta = record["planes"][0], record["planes"][1]
        start = np.array(alpha["xyz"][-1]) + 2.0 * normals[0]
        end = np.array(beta["xyz"][0]) + 4.0 * normals[1]
        samples = start + np.linspace(0, 1, 200)[:, None] * (end - start)
        assert distance_to_corner(samples, mTp[:3, 3], normals).min() < RADIUS
    log = "\n".join(source.client.log.lines)
    assert "> 00001 StartSession()" in log and "EndSession()" in log
    assert "tool Probe1, radius 1.5 mm" in log and "event E0000" in log


def test_unhomed_cmm_is_refused_before_anything_moves_or_homed_when_asked(tmp_path, twin):
    rig = Rig(twin, tmp_path, "ipp-unhomed", homed=False)
    with IppServer(rig.cmm) as server:
        with pytest.raises(CmmError, match=r"not homed \(IsHomed\(\) = 0\): nothing was moved"):
            rig.source(server.port)
        assert rig.cmm.moves == [] and not rig.cmm.homed
        source = rig.source(server.port, home=True, tool="Star2")
        assert rig.cmm.homed and rig.cmm.tool == "Star2"
        assert "tool Star2, radius 2.5 mm" in source.describe()
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)
        assert session.run() == POSES
        controller.close()
        source.close()
        # a tool the CMM does not have is refused before ChangeTool could put it in error
        with pytest.raises(CmmError, match=r"no tool 'Star3' \(EnumTools\(\): Probe1, Star2\)"):
            rig.source(server.port, tool="Star3")
        assert rig.cmm.error is None and rig.cmm.tool == "Star2"
    sent = [line.split(" > ", 1)[1] for line in source.client.log.lines if " > " in line]
    assert sent[1:6] == ["00002 IsHomed()", "00003 Home()", "00004 IsHomed()",
                         "00005 EnumTools()", '00006 ChangeTool("Star2")']
    journal = Journal.open(rig.journal_path)
    assert np.abs(surface_distances(twin, journal)).max() < 0.006
    assert {p["tool"] for r in journal.recorded().values() for p in r["planes"]} == {"Star2"}


def test_an_emergency_stop_answering_an_optional_query_is_not_cleared_without_the_operator(
        tmp_path, twin):
    # the CMM answers EnumTools() with an emergency stop: only the operator may clear it
    rig = Rig(twin, tmp_path, "ipp-estop-query", faults={"EnumTools": "0500"})
    with IppServer(rig.cmm) as server:
        with pytest.raises(CmmError, match=r"holds an error .*Emergency stop.*--clear-errors"):
            rig.source(server.port, tool="Star2")
        assert rig.cmm.error == ("0500", 3, "Emergency stop") and rig.cmm.tool == "Probe1"
        # the same again, the operator asked this time (the machine's own error reset first)
        rig.cmm.error, rig.cmm.faults["EnumTools"] = None, "0500"
        answers = []
        source = rig.source(server.port, tool="Star2",
                            confirm_clear=lambda text: answers.append(text) or True)
        assert "tool Star2" in source.describe()
        source.close()
    assert len(answers) == 1 and "Emergency stop" in answers[0]
    sent = [line.split(" > ", 1)[1].split(" ", 1)[1] for line in source.client.log.lines
            if " > " in line]
    assert sent[:6] == ["StartSession()", "IsHomed()", "EnumTools()", "ClearAllErrors()",
                        "EnumTools()", 'ChangeTool("Star2")']


def test_surface_not_found_pauses_and_resume_clears_and_measures_every_pose_once(tmp_path,
                                                                                 twin):
    # the 17th touch is pose 1's first point of beta
    rig = Rig(twin, tmp_path, "ipp-fault", faults={PER_POSE + 5: "1006"})
    answers = []
    with IppServer(rig.cmm) as server:
        source = rig.source(server.port)
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)
        with pytest.raises(SessionPaused, match=r"pose 1: ipp://127.0.0.1:\d+: pose 1, plane beta, point 1 \(.*\): "
                                                r"the CMM refused PtMeas: 'Surface not found' "
                                                r"\(1006, severity 2\)"):
            session.run()
        assert sorted(Journal.open(rig.journal_path).recorded()) == [0]
        # resuming without the operator's word leaves the error standing
        session.reconnect(controller)
        with pytest.raises(SessionPaused, match="holds an error .*Surface not found.*clear"):
            session.run()
        assert rig.cmm.error is not None and rig.cmm.pt_meas_count == PER_POSE + 5
        # the operator agrees: ClearAllErrors, pose 1 measured again from its first point
        source.client.confirm_clear = lambda text: answers.append(text) or True
        session.reconnect(controller)
        assert session.run() == POSES - 1
        controller.close()
        source.close()
    assert len(answers) == 1 and "Surface not found" in answers[0]
    journal = Journal.open(rig.journal_path)
    assert sorted(journal.recorded()) == list(range(POSES))
    assert rig.cmm.pt_meas_count == PER_POSE * POSES + 5
    assert rig.cmm.collisions == []
    assert moves_clear(twin, rig.cmm.moves, RADIUS) >= RADIUS - 1e-6
    assert np.abs(surface_distances(twin, journal)).max() < 0.006
    assert [f["pose"] for f in journal.faults()] == [1, 1]


def test_timeouts_drops_and_event_errors_pause_and_lose_nothing(tmp_path, twin):
    faults = {5: "silence", PER_POSE + 3: "drop", 2 * PER_POSE + 7: "estop"}
    rig = Rig(twin, tmp_path, "ipp-link", faults=faults)
    with IppServer(rig.cmm) as server:
        source = rig.source(server.port, timeout=30.0, confirm_clear=lambda text: True)
        # 0.5 s for the silenced PtMeas (the 5th) alone: 30 s for every other line, so a
        # loaded machine pauses the session at the three faults and nowhere else
        client, pt_meas, calls = source.client, source.client.pt_meas, []

        def pt_meas_short_when_silenced(point, ijk):
            calls.append(point)
            client.timeout = 0.5 if len(calls) == 5 else 30.0
            try:
                return pt_meas(point, ijk)
            finally:
                client.timeout = 30.0

        client.pt_meas = pt_meas_short_when_silenced
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)
        messages = []
        for _ in range(3):
            with pytest.raises(SessionPaused) as paused:
                session.run()
            messages.append(str(paused.value))
            session.reconnect(controller)
        assert session.run() == POSES - 1
        controller.close()
        source.close()
    assert "pose 0, plane beta, point 1" in messages[0]
    assert "no answer from the CMM within 0.5 s" in messages[0] and "pose 0" in messages[0]
    assert "closed the connection" in messages[1] and "pose 0" in messages[1]
    assert "'Emergency stop' (0500, severity 3) by itself" in messages[2]
    journal = Journal.open(rig.journal_path)
    assert sorted(journal.recorded()) == list(range(POSES))
    assert rig.cmm.collisions == []
    assert np.abs(surface_distances(twin, journal)).max() < 0.006


def test_an_interrupt_during_ptmeas_aborts_the_cmm_is_journaled_and_resumes(tmp_path, twin):
    # PtMeas 5 never finishes (the CMM still busy): a real SIGINT arrives meanwhile
    rig = Rig(twin, tmp_path, "ipp-abort", faults={5: "silence"})
    with IppServer(rig.cmm) as server:
        source = rig.source(server.port, timeout=60.0)
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)

        def interrupt_when_busy():
            deadline = time.monotonic() + 60
            while rig.cmm.pt_meas_count < 5 and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(0.2)  # the client waits inside PtMeas 5
            # To the main thread itself: a signal sent to the process may be taken by any
            # of its threads (the simulators', the test runner's), and the main thread's
            # wait for the CMM would then not be interrupted until its 60 s timeout.
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

        if threading.current_thread() is not threading.main_thread():
            pytest.skip("a signal reaches only the main thread; this test runs in another")
        # Python's own Ctrl-C handler, whatever the test runner's worker set (a pytest-xdist
        # worker may start with SIGINT ignored, and the signal then never arrives).
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        sender = threading.Thread(target=interrupt_when_busy)
        started = time.monotonic()
        sender.start()
        try:
            with pytest.raises(KeyboardInterrupt):
                session.run()
        finally:
            sender.join()
            signal.signal(signal.SIGINT, previous)
        assert time.monotonic() - started < 30  # not the 60 s reply timeout
        assert rig.cmm.aborts == 1 and rig.cmm.pt_meas_count == 5
        fault, = Journal.open(rig.journal_path).faults()
        assert fault["pose"] == 0 and fault["kind"] == "interrupted" and fault["stop_sent"]
        session.reconnect(controller)
        assert session.run() == POSES
        controller.close()
        source.close()
    sent = [line.split(" > ", 1)[1] for line in source.client.log.lines if " > " in line]
    assert [line for line in sent if "AbortE" in line] == ["E0001 AbortE()"]
    journal = Journal.open(rig.journal_path)
    assert sorted(journal.recorded()) == list(range(POSES))
    assert np.abs(surface_distances(twin, journal)).max() < 0.006


def test_radius_from_the_tool_without_er_else_refused(tmp_path, twin):
    rig = Rig(twin, tmp_path, "ipp-no-er", report_er=False)
    with IppServer(rig.cmm) as server:
        source = rig.source(server.port)
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)
        assert session.run() == POSES
        controller.close()
        source.close()
    assert np.abs(surface_distances(twin, Journal.open(rig.journal_path))).max() < 0.006
    rig = Rig(twin, tmp_path, "ipp-no-radius", report_er=False, avr_radius=False)
    with IppServer(rig.cmm) as server:
        source = rig.source(server.port)
        assert "radius unknown" in source.describe()
        controller = open_controller(rig.url, **FAST)
        session = MeasurementSession(rig.journal(), controller, source)
        with pytest.raises(SessionPaused, match="no effective radius ER.*cannot be "
                                                "compensated"):
            session.run()
        controller.close()
        source.close()
    assert Journal.open(rig.journal_path).recorded() == {}


def test_client_errors_name_the_cmm(tmp_path, twin):
    rig = Rig(twin, tmp_path, "ipp-names")
    with IppServer(rig.cmm) as server:
        port = server.port
        client = IppClient("127.0.0.1", port, timeout=2.0)
        client.open()
        with pytest.raises(CmmError, match=r"ipp://127.0.0.1:\d+: the CMM refused "
                                           r"Frobnicate\(\): 'Unsupported command: Frobnicate' \(0501"):
            client.command("Frobnicate()")
        client.close()
    with pytest.raises(CmmError, match="cannot connect to the CMM"):
        IppClient("127.0.0.1", port, timeout=1.0).open()


# -- the command line ----------------------------------------------------------------------
def _robot(tmp_path, *args):
    return subprocess.run(
        [sys.executable, "-m", "ThreePlanesWorkbench", "robot", "session", *args,
         "--reply-timeout", "1", "--poll", "0.01"],
        cwd=tmp_path, env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True, text=True,
        timeout=120, stdin=subprocess.DEVNULL)


def test_cli_session_with_a_live_cmm(tmp_path, twin):
    sim = ControllerSimulator("grbl", time_factor=0.01)
    part = CornerPart(true_frame(twin, sim), twin.plane_normals)
    cmm = SimulatedCmm(part, homed=False, noise_mm=NOISE_MM,
                       home_position=twin.mTb[:3, 3] + [0.0, 0.0, 120.0],
                       faults={PER_POSE + 5: "1006"})
    write_parameters(str(tmp_path / "nominal.json"), twin.nominal)
    write_poses(str(tmp_path / "plan.csv"), range(POSES),
                np.vstack([np.zeros(6), twin.random_poses(POSES - 1)]))
    write_points_csv(str(tmp_path / "touch.csv"), twin.measure(np.zeros((1, 6))))
    with PtyServer(sim) as pty_server, IppServer(cmm) as ipp_server:
        cmm_options = ["--cmm", f"ipp://127.0.0.1:{ipp_server.port}", "--touch-points",
                       "touch.csv", "--clearance", "12", "--tool", "Probe1"]
        run = ["run", "--port", pty_server.path, "--params", "nominal.json", "--poses",
               "plan.csv", "--journal", "j.jsonl", *cmm_options]
        refused = _robot(tmp_path, *run)
        assert refused.returncode == 2, refused.stderr
        assert "not homed" in refused.stderr and "--home-cmm" in refused.stderr
        assert not (tmp_path / "j.jsonl").exists() and cmm.moves == []
        paused = _robot(tmp_path, *run, "--home-cmm")
        assert paused.returncode == 1, paused.stderr
        assert "pose 1, plane beta, point 1" in paused.stderr
        assert "Surface not found" in paused.stderr
        resume = ["resume", "--port", pty_server.path, "--journal", "j.jsonl", *cmm_options]
        held = _robot(tmp_path, *resume)
        assert held.returncode == 2, held.stderr
        assert "holds an error" in held.stderr and "--clear-errors" in held.stderr
        done = _robot(tmp_path, *resume, "--clear-errors", "--export", "out")
        assert done.returncode == 0, done.stderr
    journal = Journal.open(str(tmp_path / "j.jsonl"))
    assert sorted(journal.recorded()) == list(range(POSES))
    assert cmm.collisions == [] and cmm.pt_meas_count == PER_POSE * POSES + 5
    exported = read_points(str(tmp_path / "out" / "points.csv"))
    assert len(exported.planes) == 3 * POSES
    assert np.abs(surface_distances(twin, journal)).max() < 0.006
    log = (tmp_path / "j.jsonl.log").read_text()
    assert "cmm > 00003 Home()" in log and "ClearAllErrors()" in log
    assert " > G90 G53 G1 X" in log and "tool Probe1, radius 1.5 mm" in log
    # every run whose session started ended it (the one refused at StartSession had none)
    assert log.count("EndSession()") == 3


# -- the clearance path ----------------------------------------------------------------------
def test_park_point_stays_clear_at_every_planned_pose_and_the_rule_refuses_a_shortcut(twin):
    from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
    from ThreePlanesWorkbench.core.errors import InputError
    from ThreePlanesWorkbench.motion.probe_path import CornerPath
    mTb = twin.mTb
    normals = twin.plane_normals @ mTb[:3, :3].T
    poses = np.vstack([np.zeros(6), twin.random_poses(6, rng=np.random.default_rng(3))])
    motions = [mTb @ pose_to_matrix(p) @ invert_transform(mTb) for p in poses]
    path = CornerPath(mTb[:3, 3], normals, 10.0, motions)
    for D in motions:
        # the park point is 10 mm above all three planes of the moved corner ...
        assert path.heights(path.park, D).min() >= 10.0 - 1e-9
        corner, moved = path.at(D)
        assert distance_to_corner(path.park, corner, moved)[0] >= 10.0 - 1e-9
    # ... and no nearer than it must be: at one pose it is exactly 10 mm above a plane
    assert min(path.heights(path.park, D).min() for D in motions) == pytest.approx(10.0)
    # a move from above alpha to above beta straight over the edge is refused
    on_face = 12.0 * twin.edges.sum(axis=1) @ mTb[:3, :3].T + mTb[:3, 3]   # (3, 3) {m}
    over_alpha = on_face[0] + 10.0 * normals[0]
    over_beta = on_face[1] + 10.0 * normals[1]
    assert not path.segment_clear(over_alpha, over_beta, np.eye(4))
    with pytest.raises(InputError, match="is not 10 mm above one plane at both ends"):
        path.check([path.park, over_alpha, over_beta], np.eye(4), "pose 0")
    path.check([path.park, over_alpha, path.park, over_beta], np.eye(4), "pose 0")
