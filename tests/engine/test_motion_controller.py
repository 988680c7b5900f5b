"""The grbl and GCS controllers against the simulator, on a real pseudo-terminal and tpsim://.

Every fault the simulator can inject must surface as the right MotionFault with
a clear message and leave the simulated robot stopped; the stop (feed hold /
HLT) must have been sent whenever the link was still alive.
"""
import io
import itertools
import threading
import re
import time

import numpy as np
import pytest

from ThreePlanesWorkbench.motion import simulator as sim_module
from ThreePlanesWorkbench.motion.controller import DryRunController
from ThreePlanesWorkbench.motion.faults import (ConnectionLost, ControllerAlarm,
                                                ControllerErrorReply, ControllerStateError,
                                                ControllerTimeout, GarbledReply)
from ThreePlanesWorkbench.motion.serial_link import TrafficLog
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.gcs import GcsController
from ThreePlanesWorkbench.motion.grbl import GrblController
from ThreePlanesWorkbench.motion.grbl_replies import parse_status
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer

# Motion is simulated 100x faster than real time; a 20 mm move at 600 mm/min takes 20 ms.
TIME_FACTOR = 0.01
# A reply takes microseconds; 1 s leaves room for a loaded machine.
FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}
TARGET = np.array([1.5, -2.25, 3.0, -4.125, 5.5, -6.0])
_names = itertools.count()


def fresh_name():
    return f"drv{next(_names)}"


class Rig:
    """A simulator and a connected controller on one transport ('url' or 'pty')."""

    def __init__(self, transport, dialect, faults="", log=None, time_factor=TIME_FACTOR,
                 **kwargs):
        self.log = log or TrafficLog()
        self.server = None
        if transport == "url":
            name = fresh_name()
            url = f"tpsim://{name}?dialect={dialect}&time_factor={time_factor}&faults={faults}"
            self.port = url
            self.controller = open_controller(url, dialect, log=self.log, **dict(FAST, **kwargs))
            self.sim = sim_module.named(name)
        else:
            self.sim = ControllerSimulator(dialect, faults=faults, time_factor=time_factor)
            self.server = PtyServer(self.sim).start()
            self.port = self.server.path
            self.controller = open_controller(self.port, dialect, log=self.log, **dict(FAST, **kwargs))

    def close(self):
        self.controller.close()
        if self.server:
            self.server.stop()


def wait_for(condition, timeout=1.0):
    """The pty server thread hands bytes over asynchronously: wait (briefly) for an effect."""
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.002)
    return condition()


@pytest.fixture
def rig_factory():
    rigs = []

    def make(*args, **kwargs):
        rig = Rig(*args, **kwargs)
        rigs.append(rig)
        return rig
    yield make
    for rig in rigs:
        rig.close()


@pytest.mark.parametrize("transport", ["url", "pty"])
@pytest.mark.parametrize("dialect", ["grbl", "gcs"])
def test_move_reads_back_the_target_and_logs_every_line(rig_factory, transport, dialect):
    rig = rig_factory(transport, dialect)
    if transport == "pty":
        assert re.fullmatch(r"/dev/pts/\d+", rig.port)
    h = rig.controller.move_and_wait(TARGET, 600.0, timeout=5.0)
    # grbl reports three decimals, GCS four: read-back within that rounding.
    assert np.allclose(h, TARGET, atol=6e-4)
    assert np.allclose(rig.sim.position(), TARGET)
    assert not rig.sim.is_moving()
    stamp = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}\+00:00"
    assert all(re.match(stamp + r" [<>#] ", line) for line in rig.log.lines)
    sent = [line.split(" ", 2)[2] for line in rig.log.lines if " > " in line]
    if dialect == "grbl":
        assert "G90 G53 G1 X1.5000 Y-2.2500 Z3.0000 A-4.1250 B5.5000 C-6.0000 F600.0" in sent
        assert any(" < ok" in line for line in rig.log.lines)
        assert any(" < <Idle|MPos:1.500,-2.250" in line for line in rig.log.lines)
    else:
        assert "MOV 1 1.5000 2 -2.2500 3 3.0000 4 -4.1250 5 5.5000 6 -6.0000" in sent
        # a set command is always followed by ERR?
        for k, line in enumerate(sent):
            if line.split()[0] in ("MOV", "VEL"):
                assert sent[k + 1] == "ERR?"


def test_gcs_velocities_make_all_axes_arrive_together():
    gcs = GcsController(None)
    lines = gcs.command_lines(TARGET, 600.0, h_from=np.zeros(6))
    velocity = np.array(lines[0].split()[2::2], dtype=float)
    # each axis time = |dh_i| / v_i must be the same, = |dh| / (600 mm/min)
    times = np.abs(TARGET) / velocity
    assert np.allclose(times, np.linalg.norm(TARGET) / 10.0, rtol=1e-3)


def test_axis_letters_and_link_mapping():
    # XYZUVW firmware, link 1 on W, link 6 on X: the controller reports X..W in order.
    log = TrafficLog()
    name = fresh_name()
    controller = open_controller(f"tpsim://{name}?axes=XYZUVW&time_factor={TIME_FACTOR}",
                                 log=log, axis_names="XYZUVW", link_axes="WVUZYX", **FAST)
    try:
        h = controller.move_and_wait(TARGET, 600.0, 5.0)
    finally:
        controller.close()
    assert np.allclose(h, TARGET, atol=6e-4)
    assert np.allclose(sim_module.named(name).position(), TARGET[::-1])
    assert any("G90 G53 G1 W1.5000 V-2.2500 U3.0000 Z-4.1250 Y5.5000 X-6.0000" in line
               for line in log.lines)
    with pytest.raises(ValueError, match="distinct"):
        GrblController(None, link_axes="XXYZAB")


# (fault, expected exception, message fragment, stop sent, did it move at all)
FAULTS = [
    ("error@1", ControllerErrorReply, "error", True, False),
    ("alarm@1", ControllerAlarm, "alarm", True, True),
    ("drop@1", ConnectionLost, "connection lost", False, True),
    ("silence@1", ControllerTimeout, "within", True, True),
    ("garble@1", GarbledReply, "garbled", True, True),
]


@pytest.mark.parametrize("transport", ["url", "pty"])
@pytest.mark.parametrize("dialect", ["grbl", "gcs"])
@pytest.mark.parametrize("fault,error,text,stop_sent,moved", FAULTS,
                         ids=[f[0] for f in FAULTS])
def test_each_fault_stops_the_robot_with_a_clear_message(rig_factory, transport, dialect,
                                                         fault, error, text, stop_sent, moved):
    # A silent controller is only noticed after the reply timeout (1 s): let that move
    # last 3 s (real time) so that the stop catches it part-way; the garbled reply is
    # noticed at once, 0.2 s leave a loaded machine the time to stop it part-way.
    factor = {"silence": 3.0, "garble": 0.2}.get(fault.split("@")[0], TIME_FACTOR)
    # The 1 s reply timeout is what the silent controller tests; every other fault gets
    # 10 s, so that a reply a loaded machine delays (GCS polls ERR?, ONT? and POS?
    # through the pty server's thread) is not taken for a silent controller.
    reply_timeout = 1.0 if fault.startswith("silence") else 10.0
    rig = rig_factory(transport, dialect, faults=fault, time_factor=factor,
                      reply_timeout=reply_timeout)
    with pytest.raises(error) as info:
        rig.controller.move_and_wait(TARGET, 600.0, timeout=5.0)
    assert text in str(info.value).lower()
    assert info.value.stop_sent is stop_sent
    if stop_sent:
        assert "robot stopped" in str(info.value)
        stop = "!" if dialect == "grbl" else "HLT"
        # the pty server's thread hands the stop over when the machine lets it run
        assert wait_for(lambda: stop in rig.sim.received, timeout=10.0), rig.sim.received
    assert not rig.sim.is_moving()
    position = rig.sim.position()
    if moved:
        # stopped part-way: neither at home nor at the target
        assert 0 < np.linalg.norm(position) < np.linalg.norm(TARGET)
    else:
        assert np.allclose(position, 0.0)


def test_simulator_soft_limits_raise_an_alarm_when_safety_is_bypassed(rig_factory):
    rig = rig_factory("url", "grbl")
    with pytest.raises(ControllerAlarm, match="soft limit"):
        rig.controller.move_and_wait(np.array([50.0, 0, 0, 0, 0, 0]), 600.0, timeout=2.0)
    assert rig.sim.state == "Alarm"
    # locked until unlocked
    with pytest.raises(ControllerErrorReply, match="error 9"):
        rig.controller.move_and_wait(TARGET, 600.0, timeout=2.0)
    rig.controller.clear_alarm()
    assert np.allclose(rig.controller.move_and_wait(TARGET, 600.0, 5.0), TARGET, atol=6e-4)


def test_connect_refuses_a_controller_in_alarm():
    name = fresh_name()
    sim = sim_module.named(name, time_factor=TIME_FACTOR)
    sim.receive(b"G1 X99 F100\n")  # beyond the soft limit: ALARM:2
    assert sim.state == "Alarm"
    with pytest.raises(Exception, match="in alarm"):
        open_controller(f"tpsim://{name}", **FAST)


def test_a_controller_found_holding_is_flushed_before_it_is_identified():
    """Found in Hold at connection (a feed hold this connection did not send), grbl reads
    no line, so ``$I`` cannot tell the firmware first: Ctrl-Y (grblHAL's stop, no reset)
    is tried, and the simulator's grbl 1.1, which throws control bytes away, still
    holds; then the soft reset flushes it, and only then ``$I`` goes out. On a pty."""
    sim = ControllerSimulator("grbl", time_factor=TIME_FACTOR)
    sim.receive(b"!")                           # another program's STOP, never completed
    assert sim.state == "Hold"
    log = io.StringIO()
    with PtyServer(sim) as server:
        controller = open_controller(server.path, log=TrafficLog(log), **FAST)
        try:
            assert controller.state == "Idle" and str(controller.firmware).startswith(
                "grbl 1.1h")
            assert np.allclose(controller.move_and_wait(TARGET, 6000.0, 5.0), TARGET,
                               atol=6e-4)
        finally:
            controller.close()
    traffic = log.getvalue()
    assert "found holding (Hold:0) at connection, a feed hold this connection did not " \
           "send" in traffic
    assert "the found hold is flushed by ^X (soft reset): Idle" in traffic
    assert "feed hold sent alone" not in traffic          # no hold was sent, one was found
    received = sim.received
    assert received.index("\x19") < received.index("\x18") < received.index("$I")
    assert "~" not in received                            # a held move is never resumed
    assert "!" not in received[1:]                        # it was held: no hold sent


def test_reconnect_after_a_dropped_connection():
    name = fresh_name()
    url = f"tpsim://{name}?time_factor={TIME_FACTOR}&faults=drop@1"
    controller = open_controller(url, **FAST)
    with pytest.raises(ConnectionLost):
        controller.move_and_wait(TARGET, 600.0, 5.0)
    controller.close()
    again = open_controller(url, **FAST)  # the banner of the restarted controller is skipped
    try:
        assert np.allclose(again.move_and_wait(TARGET, 600.0, 5.0), TARGET, atol=6e-4)
    finally:
        again.close()


def test_feed_hold_and_resume_in_the_simulator():
    t = [0.0]
    sim = ControllerSimulator("grbl", clock=lambda: t[0])
    sim.receive(b"G90 G1 X10 F600\n")       # 10 mm at 10 mm/s: 1 s
    assert sim.poll() == b"ok\r\n"
    t[0] = 0.4
    sim.receive(b"!")
    t[0] = 5.0
    assert sim.state == "Hold" and np.isclose(sim.position()[0], 4.0)
    sim.receive(b"~")
    t[0] = 5.6
    assert sim.state == "Idle" and np.isclose(sim.position()[0], 10.0)
    sim.receive(b"?")
    state, positions, fields = parse_status(sim.poll().decode().strip())
    assert state == "Idle" and positions[0] == 10.0 and fields["FS"] == "0,0"


def test_dry_run_sends_nothing_and_prints_the_lines(capsys):
    dry = DryRunController(GrblController)
    dry.connect()
    dry.move_and_wait(TARGET, 300.0, 5.0)
    out = capsys.readouterr().out
    assert "would send: G90 G53 G1 X1.5000 Y-2.2500 Z3.0000 A-4.1250 B5.5000 C-6.0000 F300.0" in out
    assert np.allclose(dry.position(), TARGET)


def test_grbl_stop_flushes_the_held_move_so_nothing_can_resume_it(rig_factory):
    rig = rig_factory("url", "grbl", faults="garble@1", time_factor=0.2)
    with pytest.raises(GarbledReply):
        rig.controller.move_and_wait(TARGET, 600.0, timeout=5.0)
    # feed hold, then (hold complete) soft reset: the rest of the move is gone
    assert "\x18" in rig.sim.received
    assert rig.sim.received.index("!") < rig.sim.received.index("\x18")
    held = rig.sim.position()
    rig.sim.receive(b"~")                    # a cycle start must not resume anything
    time.sleep(0.05)
    assert rig.sim.state == "Idle" and np.allclose(rig.sim.position(), held)
    assert not np.allclose(held, TARGET)
    # position kept (no ALARM:3), the link is usable at once
    assert np.allclose(rig.controller.move_and_wait(TARGET, 6000.0, 5.0), TARGET, atol=6e-4)


@pytest.mark.parametrize("dialect", ["grbl", "gcs"])
def test_a_simulator_url_sets_the_dialect_when_none_is_given(dialect):
    url = f"tpsim://{fresh_name()}?dialect={dialect}&time_factor={TIME_FACTOR}"
    controller = open_controller(url, **FAST)
    try:
        assert controller.dialect == dialect
        controller.move_and_wait(TARGET, feed=600.0, timeout=10.0)
        assert np.allclose(controller.position(), TARGET, atol=1e-3)
    finally:
        controller.close()


def test_a_dialect_contradicting_the_simulator_url_is_refused():
    url = f"tpsim://{fresh_name()}?dialect=gcs"
    with pytest.raises(ValueError, match="speaks gcs"):
        open_controller(url, "grbl", **FAST)


@pytest.mark.parametrize("spoken, served", [("grbl", "gcs"), ("gcs", "grbl")])
def test_a_controller_of_the_other_dialect_is_named_on_a_real_pty(spoken, served):
    simulator = ControllerSimulator(served, time_factor=TIME_FACTOR)
    server = PtyServer(simulator).start()
    try:
        with pytest.raises((ControllerTimeout, GarbledReply)) as caught:
            open_controller(server.path, spoken, reply_timeout=0.3, poll_interval=0.005)
        assert f"is it a {served} controller?" in str(caught.value)
    finally:
        server.stop()


@pytest.mark.parametrize("dialect", ["grbl", "gcs"])
def test_positions_read_back_during_a_move_reach_the_callback(dialect):
    # 0.2 of real time: a 30 mm move at 600 mm/min takes 0.6 s, polled every 10 ms.
    url = f"tpsim://{fresh_name()}?dialect={dialect}&time_factor=0.2"
    controller = open_controller(url, reply_timeout=1.0, poll_interval=0.01)
    seen = []
    controller.on_position = seen.append
    target = np.array([30.0, -30.0, 15.0, 0.0, 5.0, -5.0])
    try:
        final = controller.move_and_wait(target, feed=600.0, timeout=10.0)
    finally:
        controller.close()
    seen = np.array(seen)
    assert len(seen) >= 5
    # On the way: strictly between home and the target at some poll, never beyond it,
    # the largest axis moving monotonically, and the last read-back is the final one.
    along = seen[:, 0] / target[0]
    assert np.any((along > 0.05) & (along < 0.95))
    assert np.all(np.diff(along) >= -1e-9) and np.all(along <= 1 + 1e-6)
    assert np.allclose(seen[-1], final)


def press_stop_before_the_move_line(controller, log):
    """Make the link press STOP (``feed_hold`` on another thread, waited for) after the
    command has begun and before its move line is written: the interleaving of a STOP
    that lands between completing a pending hold and sending the line, forced."""
    send_line = controller.link.send_line

    def send(text, *args, **kwargs):
        if " G1 " in text and not log:
            button = threading.Thread(target=lambda: log.append(controller.feed_hold("STOP")))
            button.start()
            button.join()
        return send_line(text, *args, **kwargs)
    controller.link.send_line = send


@pytest.mark.parametrize("transport", ["url", "pty"])
def test_a_stop_landing_just_before_the_move_line_ends_as_a_stop(rig_factory, transport):
    """The ``!`` reaches grbl before the move line, so grbl holds from Idle and never
    answers the line: the wait sees the feed hold sent meanwhile and ends at once as a
    hold (not "no 'ok' within" the reply timeout), the stop completed (Ctrl-X after the
    hold), nothing moved; the next move runs."""
    rig = rig_factory(transport, "grbl", reply_timeout=5.0)
    pressed = []
    press_stop_before_the_move_line(rig.controller, pressed)
    start = time.monotonic()
    with pytest.raises(ControllerStateError) as info:
        rig.controller.move_and_wait(TARGET, 600.0, timeout=5.0)
    elapsed = time.monotonic() - start
    assert pressed == [None]
    assert "went to hold before answering 'g90 g53 g1" in str(info.value).lower()
    assert "a feed hold was sent meanwhile" in str(info.value)
    assert info.value.stop_sent and elapsed < rig.controller.reply_timeout
    assert wait_for(lambda: rig.sim.state == "Idle") and np.allclose(rig.sim.position(), 0)
    received = rig.sim.received
    move = next(k for k, line in enumerate(received) if " G1 " in line)
    assert received.index("!") < move < received.index("\x18")
    assert not rig.controller.hold_pending
    assert np.allclose(rig.controller.move_and_wait(TARGET, 6000.0, 5.0), TARGET, atol=6e-4)
