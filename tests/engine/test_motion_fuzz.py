"""Whatever bytes a controller sends back, the drivers fail clearly: a MotionFault, never
another exception, never a hang (every read has a deadline)."""
import numpy as np
import serial
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from ThreePlanesWorkbench.motion.faults import MotionFault
from ThreePlanesWorkbench.motion.serial_link import SerialLink
from ThreePlanesWorkbench.motion.gcs import GcsController
from ThreePlanesWorkbench.motion.grbl import GrblController

# Replies built from protocol fragments and noise, so that near-valid lines are common.
FRAGMENTS = st.sampled_from([b"ok", b"error:", b"ALARM:", b"<Idle|MPos:", b"<Run|MPos:",
                             b"<Hold:0|MPos:", b"1.000,2.000,3.000,4.000,5.000,6.000", b"|FS:0,0>",
                             b">", b"[MSG:x]", b"Grbl 1.1h", b"1=", b"2=0.5 ", b"0", b"-1024",
                             b"\r\n", b"\n", b" ", b",", b"9", b"nan", b"inf", b"nan,2,3,4,5,inf", b"1=nan", b"\xff", b"\x00"])
REPLIES = st.lists(st.one_of(FRAGMENTS, st.binary(max_size=8)), max_size=30).map(b"".join)


class ScriptedPort:
    """The pyserial calls SerialLink makes, answering from a fixed byte string: a loop://
    port would echo the commands back, a scripted one plays a controller's reply."""

    def __init__(self, reply):
        self.reply = bytearray(reply)
        self.port = "scripted"

    @property
    def in_waiting(self):
        return len(self.reply)

    def read(self, size=1):
        data = bytes(self.reply[:size])
        del self.reply[:size]
        return data

    def write(self, data):
        return len(data)

    def flush(self):
        pass

    def reset_input_buffer(self):
        pass

    def close(self):
        pass


FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(REPLIES)
@example(b"<Idle|MPos:nan,2,3,4,5,6|FS:0,0>\r\n")
def test_grbl_status_and_commands_fail_clearly(reply):
    for action in ("status", "command", "move"):
        controller = GrblController(SerialLink(ScriptedPort(reply)), reply_timeout=0.001,
                                    poll_interval=0.0)
        try:
            if action == "status":
                state, h = controller.status()
                assert h.shape == (6,) and np.all(np.isfinite(h))
            elif action == "command":
                controller._command("G21 G90")
            else:
                controller.move_and_wait(np.zeros(6), 600.0, timeout=0.002)
        except MotionFault as fault:
            assert str(fault)


@FUZZ
@given(REPLIES)
@example(b"1=nan \n2=0 \n3=0 \n4=0 \n5=0 \n6=inf\n")
def test_gcs_queries_fail_clearly(reply):
    for action in ("error", "position", "move"):
        controller = GcsController(SerialLink(ScriptedPort(reply)), reply_timeout=0.001,
                                   poll_interval=0.0)
        try:
            if action == "error":
                assert isinstance(controller.error_code(), int)
            elif action == "position":
                h = controller.position()
                assert h.shape == (6,) and np.all(np.isfinite(h))
            else:
                controller.move_and_wait(np.zeros(6), 600.0, timeout=0.002)
        except MotionFault as fault:
            assert str(fault)


def test_a_vanishing_port_is_a_lost_connection():
    class Vanishing(ScriptedPort):
        def read(self, size=1):
            raise serial.SerialException("device reports readiness to read but returned no data")
    link = SerialLink(Vanishing(b""), name="/dev/ttyUSB0")
    controller = GrblController(link, reply_timeout=0.05)
    try:
        controller.status()
    except MotionFault as fault:
        assert fault.kind == "connection" and "/dev/ttyUSB0: connection lost" in str(fault)
        assert not link.alive
    else:
        raise AssertionError("no fault")
