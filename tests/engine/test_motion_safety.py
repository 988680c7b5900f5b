"""Safety before motion: strokes (from the parameters, else the option), reachability, feed cap."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.serial_link import TrafficLog
from ThreePlanesWorkbench.motion.safety import (MotionLimits, MoveRefused, check_path,
                                                displacements_for_poses, parse_stroke)
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.session import MeasurementSession
from ThreePlanesWorkbench.motion.session_plan import plan_session


def test_strokes_come_from_the_parameters_else_the_option():
    nominal = default_nominal()                    # strokes +-40 mm in the parameters
    assert np.allclose(MotionLimits.for_params(nominal, "-5:5").stroke, [[-40, 40]] * 6)
    bare = nominal.copy()
    bare.stroke = None
    assert np.allclose(MotionLimits.for_params(bare, "-5:10").stroke, [[-5, 10]] * 6)
    with pytest.raises(InputError, match="give no stroke limits: give them with --stroke"):
        MotionLimits.for_params(bare, None, source="R.json")
    for bad in ("5", "a:b", "1:5", "-5:-1"):
        with pytest.raises(InputError, match="--stroke"):
            parse_stroke(bad)


def test_every_link_outside_its_stroke_is_named():
    limits = MotionLimits(np.tile([-10.0, 20.0], (6, 1)))
    limits.check([0, 1, 2, 3, 4, 20.0])
    with pytest.raises(MoveRefused) as info:
        limits.check([-10.5, 0, 0, 0, 25.0, 0], "pose 3")
    text = str(info.value)
    assert text.startswith("pose 3 refused, outside the stroke: ")
    assert "link 1: h = -10.5000 mm outside [-10, 20]" in text
    assert "link 5: h = 25.0000 mm outside [-10, 20]" in text and "link 2" not in text
    with pytest.raises(MoveRefused, match="not finite"):
        limits.check([np.nan, 0, 0, 0, 0, 0])


def test_unreachable_pose_is_refused_with_the_link():
    limits = MotionLimits.for_params(default_nominal())
    with pytest.raises(MoveRefused, match=r"pose 0 \(200,0,0,0,0,0\) is unreachable: link \d"):
        displacements_for_poses(default_nominal(), [[200.0, 0, 0, 0, 0, 0]], limits)


def test_feed_is_capped_at_the_maximum(tmp_path):
    limits = MotionLimits.for_params(default_nominal(), max_feed=450.0)
    assert limits.feed(None) == 450.0 and limits.feed(100.0) == 100.0
    assert limits.feed(5000.0) == 450.0
    with pytest.raises(InputError, match="must be positive"):
        limits.feed(0.0)
    with pytest.raises(InputError, match="must be positive"):
        MotionLimits(np.zeros((6, 2)), max_feed=-1)
    # through a session: the G1 lines carry the capped feed
    journal = Journal.create(str(tmp_path / "j.jsonl"),
                             plan_session(default_nominal(), [0, 1],
                                          [[0] * 6, [1.0, 0, 2, 0, 0, 1]], limits))
    log = TrafficLog()
    controller = open_controller("tpsim://?time_factor=0.01", log=log, reply_timeout=1.0,
                                 poll_interval=0.005)
    session = MeasurementSession(journal, controller, feed=9000.0)
    planned = session.next_pose()
    session.drive(planned)
    controller.close()
    session.close()
    moves = [line for line in log.lines if " > G90 G53 G1 " in line]
    assert moves and all(line.endswith(" F450.0") for line in moves)


def test_path_through_an_unreachable_region_is_refused():
    twin = make_twin(seed=11)
    # Strokes of +-200 mm let the motors ask for what the links cannot do.
    with pytest.raises(MoveRefused, match="singular or unreachable"):
        check_path(twin.nominal, np.zeros(6), np.array([150.0, -150, 150, -150, 150, -150]))
    h = twin.motors_for(np.array([[3.0, -2, 1, 2, -1, 3]]))[0]
    check_path(twin.nominal, np.zeros(6), h)   # an ordinary move passes
