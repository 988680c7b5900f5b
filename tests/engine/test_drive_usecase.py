"""The drive use case (usecases/drive.py): the loop the robot command and the panel share.

Against the project's controller simulator over its pyserial URL (tpsim://), the
probe points measured by the digital twin: connect (origin, identity kept in the
journal), a whole run, Pause (the pose in progress finished), STOP from another
thread (halted mid-move, the position read back, one resume finishes), the
caller's points (waiting, refused, given), a fault, a stop on the run's own
thread (a signal handler: nothing written mid-exchange) and resume_journal.
"""
import threading
import time

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion import simulator as sim_module
from ThreePlanesWorkbench.motion.cmm import TwinSource
from ThreePlanesWorkbench.motion.faults import ControllerStateError
from ThreePlanesWorkbench.motion.grbl import GrblController
from ThreePlanesWorkbench.motion.safety import MotionLimits, MoveRefused
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.usecases import drive
from ThreePlanesWorkbench.usecases.connection import ControllerOptions, connect_controller
from ThreePlanesWorkbench.usecases.drive import (DONE, FAULT, PAUSED, STOPPED, WAITING,
                                                 DriveSession)

TIME_FACTOR = 0.01
FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}
POSES = 6


@pytest.fixture
def simulators():
    names = []
    yield names
    for name in names:
        sim_module.forget(name)


def connect(simulators, name, options="", **kwargs):
    simulators.append(name)
    url = f"tpsim://{name}?time_factor={TIME_FACTOR}{options}"
    return connect_controller(ControllerOptions(url, **FAST, **kwargs))


def header(twin, plan, max_feed=3000.0):
    limits = MotionLimits.for_params(twin.nominal, max_feed=max_feed)
    return plan_session(twin.nominal, *plan, limits, port="test")


def story(path):
    return [r["record"] + str(r.get("pose", "")) for r in Journal.open(path).records
            if r["record"] != "move"]


def test_connect_takes_the_origin_and_the_journal_keeps_it_with_the_identity(
        tmp_path, twin, plan, simulators):
    origin = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    controller = connect(simulators, "drive-origin", origin=origin)
    try:
        assert isinstance(controller, GrblController)
        np.testing.assert_allclose(controller.origin, origin)
        assert controller.origin_given
        journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan),
                                      controller)
        options = Journal.open(journal.path).header["options"]
        assert options["origin"] == origin
        assert options["controller"] == controller.identity()
    finally:
        controller.close()
    # Without an origin none is stored (the controller's 0 is not a given one).
    controller = connect(simulators, "drive-origin")
    try:
        journal = drive.start_journal(str(tmp_path / "k.jsonl"), header(twin, plan),
                                      controller)
        assert journal.header["options"]["origin"] is None
    finally:
        controller.close()
    # A bad dialect is bad input, named as such; nothing is left open.
    with pytest.raises(InputError, match="dialect"):
        connect_controller(ControllerOptions("tpsim://drive-bad", dialect="marlin"))


def test_a_whole_run_returns_done_with_its_callbacks_in_order(tmp_path, twin, plan,
                                                              simulators):
    controller = connect(simulators, "drive-full")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    events = []
    diagnostics = Diagnostics()
    try:
        with DriveSession(journal, controller, TwinSource(twin),
                          diagnostics=diagnostics) as session:
            result = session.run(on_progress=lambda f, m: events.append(("progress", f)),
                                 on_move=lambda n: events.append(("move", n)),
                                 on_reached=lambda n, h: events.append(("reached", n)),
                                 on_recorded=lambda n: events.append(("recorded", n)))
    finally:
        controller.close()
    assert (result.state, result.recorded, result.done, result.total) == \
        (DONE, POSES, POSES, POSES)
    assert result.diagnostics is diagnostics
    assert result.message() == f"All {POSES} poses recorded in {journal.path}."
    steps = [e for e in events if e[0] != "progress"]
    assert steps == [(kind, n) for n in range(POSES) for kind in ("move", "reached", "recorded")]
    fractions = [f for kind, f in events if kind == "progress"]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    # The read-back displacements are the twin's own inverse kinematics of the plan.
    h = np.array([journal.recorded()[n]["h_read"] for n in range(POSES)])
    np.testing.assert_allclose(h, twin.motors_for(plan[1]), atol=6e-4)
    # closed: the journal is free for another session
    DriveSession(Journal.open(journal.path), connect(simulators, "drive-full")).close()


def test_pause_from_another_thread_finishes_the_pose_in_progress(tmp_path, twin, plan,
                                                                 simulators):
    controller = connect(simulators, "drive-pause")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    session = DriveSession(journal, controller, TwinSource(twin))

    def pause_during(pose):
        if pose == 2:
            threading.Thread(target=session.pause).start()
            time.sleep(0.05)  # the pause lands while pose 2 moves or is measured
    try:
        result = session.run(on_move=pause_during)
        assert (result.state, result.pose, result.recorded) == (PAUSED, 2, 3)
        assert result.message() == "Paused after pose 2."
        assert session.state == "paused"
        assert "!" not in sim_module.named("drive-pause").received  # nothing was stopped
        result = session.run()
        assert (result.state, result.recorded, result.done) == (DONE, POSES - 3, POSES)
    finally:
        session.close()
        controller.close()
    assert story(journal.path) == [f"pose{n}" for n in range(POSES)]


def test_stop_from_another_thread_halts_mid_move_and_one_resume_finishes(
        tmp_path, twin, plan, simulators):
    """The panel's STOP: sent at once from the GUI thread while the run's thread polls
    the move; the run ends STOPPED with the position the controller reads back, between
    the start and the target of the move; reconnected, one run records the rest."""
    controller = connect(simulators, "drive-stop")
    sim = sim_module.named("drive-stop")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan, 300.0),
                                  controller)
    session = DriveSession(journal, controller, TwinSource(twin), feed=300.0)
    sent = []

    def press_stop():
        deadline = time.monotonic() + 10.0
        while not sim.is_moving() and time.monotonic() < deadline:
            time.sleep(0.001)
        time.sleep(0.05)
        sent.append(session.stop("STOP button"))

    def stop_during(pose):
        # Pose 2's move in real time (seconds at 300 mm/min), long enough to be stopped
        # 50 ms in; the moves before it at the fast factor. The simulator reads its
        # time factor when a move starts, and on_move runs before the move is sent.
        sim.time_factor = 1.0 if pose == 2 else TIME_FACTOR
        if pose == 2:
            threading.Thread(target=press_stop, daemon=True).start()
    try:
        result = session.run(on_move=stop_during)
        assert sent == [True]
        assert (result.state, result.pose, result.recorded) == (STOPPED, 2, 2)
        assert result.stop_reason == "STOP button"
        assert isinstance(result.fault, ControllerStateError)
        assert not sim.is_moving()
        np.testing.assert_allclose(result.h_known, sim.position(), atol=1e-3)
        start = np.asarray(journal.recorded()[1]["h_read"])
        target = journal.plan()[2].h
        assert np.abs(result.h_known - start).max() > 0.01
        assert np.abs(result.h_known - target).max() > 0.01
        text = result.message()
        assert text == ("Stopped during pose 2 (STOP button): motion halted, position read "
                        "back; pose 2 is not recorded. Resume drives it again.")
        # Pause reads otherwise: the difference is the point of the two buttons.
        assert "Paused" not in text
        controller.close()
        sim.time_factor = TIME_FACTOR  # the resumed moves need no real time
        again = connect(simulators, "drive-stop")
        session.reconnect(again)
        try:
            result = session.run()
        finally:
            again.close()
        assert (result.state, result.recorded, result.stop_reason) == (DONE, POSES - 2, None)
    finally:
        session.close()
        controller.close()
    assert story(journal.path) == ["pose0", "pose1", "fault2", "resume"] + \
        [f"pose{n}" for n in range(2, POSES)]


def press_stop_at(session, pose, pressed):
    """``on_reached`` that presses STOP (another thread, waited for) once the robot
    stands at ``pose``: the run's thread then measures it."""
    def reached(number, h_read):
        if number == pose and not pressed:
            button = threading.Thread(
                target=lambda: pressed.append(session.stop("STOP button")))
            button.start()
            button.join()
    return reached


def test_stop_while_measuring_leaves_grbl_ready_for_the_next_run_and_move(
        tmp_path, twin, plan):
    """The panel's STOP while a pose is measured sends the feed hold at once. grbl
    (and the simulator, as grbl does) then holds from Idle, Hold:0, and reads no line:
    without completing the stop, Resume's next move got no 'ok'. The run records the
    pose measured at rest, ends Paused and completes the stop on its own thread (feed
    hold, then, held, the flush: Ctrl-X on grbl 1.1); the next run and a move work."""
    sim = sim_module.ControllerSimulator("grbl", time_factor=TIME_FACTOR)
    with sim_module.PtyServer(sim) as server:
        controller = connect_controller(ControllerOptions(server.path, **FAST))
        journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan),
                                      controller)
        session = DriveSession(journal, controller, TwinSource(twin))
        pressed = []
        try:
            result = session.run(on_reached=press_stop_at(session, 2, pressed))
            assert pressed == [True]                          # the hold went out at once
            assert (result.state, result.pose, result.recorded) == (PAUSED, 2, 3)
            assert result.stop_reason == "STOP button"
            state_after_stop = sim.state
            flushed = "\x18" in sim.received[sim.received.index("!"):]
            result = session.run()                             # Resume
            assert (result.state, result.recorded) == (DONE, POSES - 3)
            h = drive.move_to(controller, np.zeros(6), 3000.0)
            np.testing.assert_allclose(h, 0.0, atol=6e-4)
        finally:
            session.close()
            controller.close()
    # the first run left the controller ready: held, then flushed, on the run's thread
    assert (state_after_stop, flushed) == ("Idle", True)
    assert story(journal.path) == [f"pose{n}" for n in range(POSES)]


def test_a_stop_between_moves_is_completed_by_the_next_command(twin, simulators):
    """The panel's STOP while its worker is busy but polls no move (a jog just ended):
    ``stop_now`` writes the feed hold alone and grbl holds from Idle; the next move,
    whichever thread sends it, completes the stop first (hold complete, then Ctrl-X)
    and then runs."""
    controller = connect(simulators, "drive-hold-between")
    sim = sim_module.named("drive-hold-between")
    target = twin.motors_for(np.array([[1.0, 2, 3, 1, -1, 2]]))[0]
    try:
        assert drive.stop_now(controller, "STOP button", busy=True)
        assert sim.state == "Hold" and controller.hold_pending
        h = drive.move_to(controller, target, 3000.0)
        np.testing.assert_allclose(h, target, atol=6e-4)
        held = sim.received.index("!")
        assert sim.received[held:].index("\x18") < sim.received[held:].index(
            next(line for line in sim.received[held:] if " G1 " in line))
        assert not controller.hold_pending
    finally:
        controller.close()


def test_a_stop_just_before_a_move_line_ends_the_run_stopped_not_on_a_timeout(
        tmp_path, twin, plan, simulators):
    """The panel's STOP landing after the run's move to pose 2 has begun and before its
    line is written (forced: the link presses it, on another thread, waited for): grbl
    holds from Idle before it reads the line and never answers it. The run ends STOPPED
    at once, as a STOP during the move does (not a fault on a missing 'ok' after the
    reply timeout), the stop completed, nothing moved; the same session's next run
    records the rest."""
    controller = connect(simulators, "drive-stop-before-line")
    sim = sim_module.named("drive-stop-before-line")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    session = DriveSession(journal, controller, TwinSource(twin))
    send_line, moves, pressed = controller.link.send_line, [], []

    def send(text, *args, **kwargs):
        if " G1 " in text:
            moves.append(text)
            if len(moves) == 3:                   # pose 2's move: the STOP lands now
                button = threading.Thread(
                    target=lambda: pressed.append(session.stop("STOP button")))
                button.start()
                button.join()
                pressed.append(time.monotonic())
        return send_line(text, *args, **kwargs)
    controller.link.send_line = send
    try:
        result = session.run()
        elapsed = time.monotonic() - pressed.pop()
        assert pressed == [True]
        assert (result.state, result.pose, result.recorded) == (STOPPED, 2, 2)
        assert "a feed hold was sent meanwhile" in str(result.fault)
        assert elapsed < controller.reply_timeout
        assert sim.state == "Idle" and not controller.hold_pending
        np.testing.assert_allclose(result.h_known, journal.recorded()[1]["h_read"],
                                   atol=1e-3)                       # nothing moved
        result = session.run()
        assert (result.state, result.recorded) == (DONE, POSES - 2)
    finally:
        session.close()
        controller.close()
    assert story(journal.path) == ["pose0", "pose1", "fault2"] + \
        [f"pose{n}" for n in range(2, POSES)]


def test_a_hold_from_idle_takes_no_line_until_resumed_or_reset():
    """The simulator as grbl 1.1 and grblHAL (measured on its firmware): ``!`` in Idle
    holds (Hold:0); a line sent then is not read (no ok) until ``~`` reads it, and a
    soft reset drops it."""
    t = [0.0]
    sim = sim_module.ControllerSimulator("grbl", clock=lambda: t[0])
    sim.receive(b"!?")
    assert sim.poll().startswith(b"<Hold:0|MPos:0.000,")
    sim.receive(b"G90 G1 X10 F600\n")
    t[0] = 5.0
    assert sim.poll() == b"" and sim.state == "Hold" and sim.position()[0] == 0.0
    sim.receive(b"~")
    assert sim.poll() == b"ok\r\n" and sim.state == "Run"
    t[0] = 10.0
    assert sim.state == "Idle" and np.isclose(sim.position()[0], 10.0)
    sim.receive(b"!G90 G1 X0\n\x18")
    t[0] = 15.0
    assert sim.poll().startswith(b"\r\nGrbl 1.1h") and sim.state == "Idle"
    assert np.isclose(sim.position()[0], 10.0)           # the held line was dropped


def test_stop_on_the_runs_own_thread_writes_nothing_mid_exchange(tmp_path, twin, plan,
                                                                 simulators):
    """A signal handler runs on the thread it interrupts: stop() only marks the stop (the
    handler's exception then stops the move); between runs stop() sends nothing."""
    controller = connect(simulators, "drive-own-thread")
    sim = sim_module.named("drive-own-thread")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    session = DriveSession(journal, controller, TwinSource(twin))
    try:
        assert session.stop("SIGTERM") is False  # between runs

        def interrupt(pose):
            if pose == 1:
                assert session.stop("SIGTERM") is False
                raise KeyboardInterrupt("SIGTERM")
        with pytest.raises(KeyboardInterrupt):
            session.run(on_move=interrupt)
        assert "!" not in sim.received
        assert not session.running
    finally:
        session.close()
        controller.close()
    assert story(journal.path) == ["pose0"]


def test_a_signal_inside_runs_locked_blocks_does_not_hang_stop(tmp_path, twin, plan,
                                                                simulators):
    """A signal handler may interrupt run() inside its short locked blocks, on the same
    thread; its stop() must not wait for the lock that thread holds (a hang until
    SIGKILL). Run on a thread of its own so that a hang fails the test, not the suite."""
    controller = connect(simulators, "drive-locked-signal")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    session = DriveSession(journal, controller, TwinSource(twin))
    answers = []

    def handler_inside_the_lock():
        with session._lock:  # where run() stands when the signal comes
            answers.append(session.stop("SIGTERM"))
    try:
        worker = threading.Thread(target=handler_inside_the_lock, daemon=True)
        worker.start()
        worker.join(10)
        assert not worker.is_alive() and answers == [False]
    finally:
        session.close()
        controller.close()


def test_points_given_by_the_caller_pose_by_pose(tmp_path, twin, plan, simulators):
    controller = connect(simulators, "drive-points", "&dialect=gcs", dialect="gcs")
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    session = DriveSession(journal, controller)
    try:
        with pytest.raises(InputError, match="no pose is waiting"):
            session.give_points(twin.measure(np.zeros((1, 6))))
        result = session.run()
        assert (result.state, result.pose, result.recorded) == (WAITING, 0, 0)
        assert "Pose 0 reached" in result.message()
        h = session.waiting[1]
        incomplete = twin.measure(h[None])
        incomplete.planes = incomplete.planes[:2]
        with pytest.raises(InputError, match="gamma missing"):
            session.give_points(incomplete)
        assert session.waiting is not None           # corrected points may follow
        assert session.give_points(twin.measure(h[None])) is False
        assert session.waiting is None
        result = session.run()
        assert (result.state, result.pose) == (WAITING, 1)
        session.pause()                               # pressed while the CMM measures
        assert session.give_points(twin.measure(session.waiting[1][None])) is True
        assert sorted(journal.recorded()) == [0, 1]
    finally:
        session.close()
        controller.close()


def test_a_fault_ends_the_run_with_the_fault_and_resume_journal_goes_on(
        tmp_path, twin, plan, simulators):
    name = "drive-fault"
    url = f"tpsim://{name}?time_factor={TIME_FACTOR}&faults=error@3"
    simulators.append(name)
    controller = connect_controller(ControllerOptions(url, **FAST))
    journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan), controller)
    assert drive.paused_since(journal) is None
    session = DriveSession(journal, controller, TwinSource(twin))
    try:
        result = session.run()
    finally:
        session.close()
        controller.close()
    assert (result.state, result.pose, result.recorded) == (FAULT, 2, 2)
    assert "error 33" in str(result.fault) and result.stop_reason is None
    assert result.message().startswith("Paused at pose 2: ")
    assert result.message().endswith("Fix the cause, then Resume.")
    assert result.h_known is not None                  # read back after the stop
    # The command line's resume: the journal reopened, the same controller checked.
    reopened = Journal.open(journal.path)
    fault_time = reopened.faults()[-1]["time"]
    assert abs(drive.paused_since(reopened) - np.datetime64(fault_time[:23]).astype(
        "datetime64[ms]").astype(float) / 1000.0) < 1e-3
    again = connect_controller(ControllerOptions(url, **FAST))
    try:
        drive.resume_journal(reopened, again)
        with DriveSession(reopened, again, TwinSource(twin)) as resumed:
            assert resumed.run().state == DONE
    finally:
        again.close()
    assert story(journal.path) == ["pose0", "pose1", "fault2", "resume"] + \
        [f"pose{n}" for n in range(2, POSES)]


def test_move_to_checks_the_strokes_and_the_path_before_sending(twin, simulators):
    controller = connect(simulators, "drive-move")
    sim = sim_module.named("drive-move")
    limits = MotionLimits.for_params(twin.nominal, max_feed=3000.0)
    target = twin.motors_for(np.array([[1.0, 2, 3, 1, -1, 2]]))[0]
    try:
        h = drive.move_to(controller, target, 3000.0, params=twin.nominal, limits=limits)
        np.testing.assert_allclose(h, target, atol=6e-4)
        moves = sim.moves
        outside = target.copy()
        outside[0] = limits.stroke[0, 1] + 1.0
        with pytest.raises(MoveRefused, match="link 1"):
            drive.move_to(controller, outside, 3000.0, limits=limits, what="the jog")
        assert sim.moves == moves                        # nothing sent
        h = drive.move_to(controller, np.zeros(6), 3000.0, params=twin.nominal)
        np.testing.assert_allclose(h, 0.0, atol=6e-4)
    finally:
        controller.close()


def test_a_resumed_session_keeps_its_journals_origin(tmp_path, twin, plan, simulators):
    origin = [0.5, 0.0, -1.0, 2.0, 0.0, 0.0]
    controller = connect(simulators, "drive-journal-origin", origin=origin)
    try:
        journal = drive.start_journal(str(tmp_path / "j.jsonl"), header(twin, plan),
                                      controller)
    finally:
        controller.close()
    np.testing.assert_allclose(drive.journal_origin(journal), origin)
    np.testing.assert_allclose(drive.journal_origin(journal, np.array(origin)), origin)
    for other in ("here", [0.0] * 6):
        with pytest.raises(InputError, match=r"--origin X differs from the session's origin "
                                             r"0.5,0,-1,2,0,0: leave it out"):
            drive.journal_origin(journal, other, what="--origin X", remedy="leave it out")
    # A journal without one: the origin given, whatever it is.
    plain = Journal.create(str(tmp_path / "k.jsonl"), header(twin, plan))
    assert drive.journal_origin(plain, "here") == "here"
    assert drive.journal_origin(plain) is None


def test_a_dry_run_goes_through_the_plan_and_sends_nothing(twin, plan):
    import io
    from ThreePlanesWorkbench.motion.controller import DryRunController
    out = io.StringIO()
    controller = DryRunController(GrblController, out=out)
    told = []
    count = drive.dry_run_session(header(twin, plan), controller, feed=600.0,
                                  on_move=lambda pose, target, h: told.append((pose, h)),
                                  on_reached=lambda pose: told.append(pose))
    assert count == POSES
    assert [t for t in told if not isinstance(t, tuple)] == list(range(POSES))
    np.testing.assert_allclose([h for t in told if isinstance(t, tuple) for h in [t[1]]],
                               twin.motors_for(plan[1]), atol=1e-9)
    sent = [line for line in out.getvalue().splitlines() if " G1 " in line]
    assert len(sent) == POSES and all(line.startswith("would send: ") for line in sent)
    # A plan whose move from one pose to the next leaves the reachable region: refused
    # (a resumed plan's moves are checked here, all at once).
    bad = header(twin, plan)
    bad["plan"][2]["h"] = [150.0, -150, 150, -150, 150, -150]
    with pytest.raises(MoveRefused, match="the move to pose 2: .*singular or unreachable"):
        drive.dry_run_session(bad, DryRunController(GrblController, out=io.StringIO()))
