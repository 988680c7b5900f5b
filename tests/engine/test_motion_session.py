"""Measurement sessions: 21 poses through the simulator (pty and URL), faults, pause, resume.

The probe points come from the digital twin measuring its TRUE pose at the
read-back displacements, so the exported files can be checked against the
twin's truth, which the session never sees.
"""
import threading
import time

import numpy as np
import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors, read_poses
from ThreePlanesWorkbench.motion import simulator as sim_module
from ThreePlanesWorkbench.motion.cmm import TwinSource
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.faults import ConnectionLost, ControllerAlarm
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.serial_link import TrafficLog
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.session import MeasurementSession, PositionLost, SessionPaused
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
from ThreePlanesWorkbench.usecases.session_export import write_session_files

TIME_FACTOR = 0.01
# A reply takes microseconds; 1 s leaves room for a loaded machine.
FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}
POSES = 21


def new_journal(tmp_path, twin, plan, name="session.jsonl"):
    limits = MotionLimits.for_params(twin.nominal, max_feed=3000.0)
    return Journal.create(str(tmp_path / name), plan_session(twin.nominal, *plan, limits,
                                                             port="test"))


def check_complete(journal_path, twin, plan, tmp_path):
    """Every planned pose exactly once; exported CSVs consistent with the twin's truth."""
    journal = Journal.open(journal_path)
    numbers = [r["pose"] for r in journal.records if r["record"] == "pose"]
    assert sorted(numbers) == list(plan[0])        # each pose once, none missing
    # IK of the twin's own (independent) closed form gives the same commands
    commanded = np.array([journal.recorded()[n]["h_commanded"] for n in plan[0]])
    assert np.allclose(commanded, twin.motors_for(plan[1]), atol=1e-9)
    points, motors, poses = (str(tmp_path / n) for n in ("p.csv", "m.csv", "poses.csv"))
    write_session_files(journal, points, motors, poses)
    numbers_m, h = read_motors(motors)
    assert list(numbers_m) == list(plan[0])
    assert np.allclose(h, commanded, atol=6e-4)    # read back with grbl's 3 decimals
    assert np.allclose(read_poses(poses)[1], plan[1])
    # The points of each pose lie on the twin's TRUE planes at the TRUE pose for the
    # read-back h (which the session never sees): the distance of each point to its
    # plane is the CMM noise, N(0, 1 um) along the normal; 6 um is 6 sigma over ~250 points.
    mTp = twin.mTb @ twin.true_pose(h)
    by_pose = read_points(points).by_pose()
    for k, n in enumerate(plan[0]):
        for j, name in enumerate(("alpha", "beta", "gamma")):
            normal = mTp[k, :3, :3] @ twin.plane_normals[j]
            distance = (by_pose[n][name].xyz - mTp[k, :3, 3]) @ normal
            assert np.max(np.abs(distance)) < 6e-3, (n, name)
    return journal


@pytest.mark.parametrize("transport", ["url", "pty"])
def test_full_session_of_21_poses(tmp_path, twin, plan, transport):
    server = None
    if transport == "pty":
        sim = ControllerSimulator("grbl", time_factor=TIME_FACTOR)
        server = PtyServer(sim).start()
        port = server.path
    else:
        port = f"tpsim://full-session?time_factor={TIME_FACTOR}"
    log = TrafficLog(str(tmp_path / "traffic.log"))
    controller = open_controller(port, log=log, **FAST)
    journal = new_journal(tmp_path, twin, plan)
    session = MeasurementSession(journal, controller, TwinSource(twin))
    progress = []
    try:
        assert session.run(progress=lambda f, m: progress.append((f, m))) == POSES
    finally:
        controller.close()
        log.close()
        if server:
            server.stop()
    assert session.state == "done"
    assert progress[-1] == (1.0, "all poses recorded")
    assert [f for f, _ in progress] == sorted(f for f, _ in progress)
    check_complete(journal.path, twin, plan, tmp_path)
    moves = [line for line in open(tmp_path / "traffic.log") if " > G90 G53 G1 " in line]
    assert len(moves) == POSES


FAULTS = [("error@4", "error 33"), ("alarm@4", "alarm 1"), ("drop@4", "connection lost"),
          ("silence@4", "no 'ok'"), ("garble@4", "garbled")]


@pytest.mark.parametrize("fault,text", FAULTS, ids=[f for f, _ in FAULTS])
def test_fault_pauses_with_journal_intact_then_resumes(tmp_path, twin, plan, fault, text):
    name = f"fault-{fault}"
    url = f"tpsim://{name}?time_factor={TIME_FACTOR}&faults={fault}"
    controller = open_controller(url, **FAST)
    journal = new_journal(tmp_path, twin, plan)
    session = MeasurementSession(journal, controller, TwinSource(twin))
    with pytest.raises(SessionPaused) as info:
        session.run()
    sim = sim_module.named(name)
    assert session.state == "paused"
    assert f"paused at pose 3: " in str(info.value) and text in str(info.value)
    assert not sim.is_moving()
    if not fault.startswith("drop"):
        assert "!" in sim.received            # feed hold sent on the live link
        assert "robot stopped" in str(info.value)
    # The journal on disk: the three poses before the fault and the fault itself.
    reopened = Journal.open(journal.path)
    assert sorted(reopened.recorded()) == [0, 1, 2]
    assert reopened.faults()[-1]["pose"] == 3
    assert reopened.faults()[-1]["stop_sent"] is (not fault.startswith("drop"))
    # Resume: reconnect (after an alarm the operator checks the robot and unlocks it).
    controller.close()
    again = open_controller(url, **FAST) if not fault.startswith("alarm") else None
    if again is None:
        with pytest.raises(Exception, match="in alarm"):
            open_controller(url, **FAST)
        sim.receive(b"$X\n")
        again = open_controller(url, **FAST)
    session.reconnect(again)
    try:
        if fault.startswith(("alarm", "drop")):
            # ALARM:1 (hard limit), or the controller losing its host, stopped the axes
            # part-way: the position is in doubt until the operator confirms it (or homes
            # the machine).
            with pytest.raises(PositionLost, match="position is unknown since the fault at "
                                                   "pose 3 "):
                session.run()
            session.check_position(confirm=True)
        assert session.run() == POSES - 3
    finally:
        again.close()
    check_complete(journal.path, twin, plan, tmp_path)


def test_stop_during_a_move_pauses_once_and_resume_runs_to_the_end(tmp_path, twin, plan):
    """The GUI's STOP: request_pause() and a feed hold written from another thread while
    pose 3 moves. The hold faults the move; that fault fulfils the pause request, so the
    run after reconnecting records every remaining pose (not one, then pause again)."""
    # Pose 3's move in real time (~0.1-0.3 s), long enough to hold it; the others at the
    # fast factor (the simulator reads it when a move starts; "moving" comes before the
    # move is sent). 7 poses of the plan keep the test short.
    url = f"tpsim://stop-resume?time_factor={TIME_FACTOR}"
    controller = open_controller(url, **FAST)
    sim = sim_module.named("stop-resume")
    poses = 7
    journal = new_journal(tmp_path, twin, (plan[0][:poses], plan[1][:poses]))
    session = MeasurementSession(journal, controller, TwinSource(twin))

    def press_stop():
        deadline = time.monotonic() + 10.0
        while not sim.is_moving() and time.monotonic() < deadline:
            time.sleep(0.001)
        controller.link.write(b"!", note="! (STOP)")

    def progress(fraction, message):
        if message.startswith("pose 3 ") and message.endswith("moving"):
            sim.time_factor = 1.0
            session.request_pause()
            threading.Thread(target=press_stop, daemon=True).start()
    with pytest.raises(SessionPaused, match="paused at pose 3: .*went to Hold"):
        session.run(progress=progress)
    assert session.state == "paused"
    controller.close()
    sim.time_factor = TIME_FACTOR
    again = open_controller(url, **FAST)
    session.reconnect(again)
    try:
        assert session.run() == poses - 3
    finally:
        again.close()
        sim_module.forget("stop-resume")
    assert session.state == "done"
    kinds = [r["record"] + str(r.get("pose", "")) for r in Journal.open(journal.path).records]
    assert kinds == [f"{r}{n}" for n in range(3) for r in ("move", "pose")] + \
        ["move3", "fault3", "resume"] + [f"{r}{n}" for n in range(3, poses) for r in ("move", "pose")]


def test_pause_request_is_taken_once_by_the_step_api(tmp_path, twin, plan):
    controller = open_controller(f"tpsim://take-pause?time_factor={TIME_FACTOR}", **FAST)
    session = MeasurementSession(new_journal(tmp_path, twin, plan), controller)
    try:
        assert session.take_pause_request() is False
        session.request_pause()
        assert session.take_pause_request() is True and session.state == "paused"
        assert session.take_pause_request() is False   # honoured once
        # a fault (refused points) fulfils a pending request
        planned = session.next_pose()
        h = session.drive(planned)
        session.request_pause()
        incomplete = twin.measure(h[None])
        incomplete.planes = incomplete.planes[:2]
        with pytest.raises(SessionPaused, match="gamma missing"):
            session.record(planned, h, incomplete)
        assert session.take_pause_request() is False
    finally:
        controller.close()
        sim_module.forget("take-pause")


def test_step_api_with_points_given_by_the_caller(tmp_path, twin, plan):
    """The GUI's way: next_pose / drive / record with points it got itself."""
    journal = new_journal(tmp_path, twin, plan)
    controller = open_controller(f"tpsim://steps?dialect=gcs&time_factor={TIME_FACTOR}",
                                 dialect="gcs", **FAST)
    session = MeasurementSession(journal, controller)
    planned = session.next_pose()
    h = session.drive(planned)
    assert session.state == "measuring"
    incomplete = twin.measure(h[None])
    incomplete.planes = incomplete.planes[:2]
    with pytest.raises(SessionPaused, match="gamma missing"):
        session.record(planned, h, incomplete)
    # A file of several poses (a whole campaign given as this pose's points): renumbered,
    # its poses' planes would replace each other; refused, nothing recorded.
    several = twin.measure(np.vstack([h, h]))
    with pytest.raises(SessionPaused, match=r"the points hold 2 poses \(0, 1\), expected "
                                            r"this pose's alone"):
        session.record(planned, h, several)
    assert planned.number not in Journal.open(journal.path).recorded()
    session.record_points(twin.measure(h[None]))
    with pytest.raises(InputError, match="no pose is waiting for its points"):
        session.record_points(twin.measure(h[None]))
    assert session.next_pose().number == 1
    with pytest.raises(InputError, match="in use by another running session"):
        MeasurementSession(Journal.open(journal.path), controller)
    session.request_pause()
    session.source = TwinSource(twin)
    assert session.run() == 1 and session.state == "paused"
    controller.close()
    assert sorted(Journal.open(journal.path).recorded()) == [0, 1]


def test_drop_reported_as_connection_lost_through_a_pty(tmp_path, twin, plan):
    sim = ControllerSimulator("grbl", faults="drop@2", time_factor=TIME_FACTOR)
    with PtyServer(sim) as server:
        controller = open_controller(server.path, **FAST)
        session = MeasurementSession(new_journal(tmp_path, twin, plan), controller,
                                     TwinSource(twin))
        with pytest.raises(SessionPaused) as info:
            session.run()
        controller.close()
    assert isinstance(info.value.fault, ConnectionLost)
    assert not sim.is_moving() and "!" not in sim.received
    assert sorted(Journal.open(session.journal.path).recorded()) == [0]


def test_alarm_fault_is_journaled_with_its_kind(tmp_path, twin, plan):
    controller = open_controller(f"tpsim://alarm-kind?time_factor={TIME_FACTOR}&faults=alarm@1",
                                 **FAST)
    session = MeasurementSession(new_journal(tmp_path, twin, plan), controller, TwinSource(twin))
    with pytest.raises(SessionPaused) as info:
        session.run()
    controller.close()
    assert isinstance(info.value.fault, ControllerAlarm)
    fault = Journal.open(session.journal.path).faults()[0]
    assert fault["kind"] == "alarm" and "hard limit" in fault["message"]
