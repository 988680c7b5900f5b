"""A live CMM over I++ DME (a tiny server on 127.0.0.1) feeding a measurement session.

The server touches the digital twin's TRUE planes at the TRUE pose for the
simulated controller's present position; the session only sees what the
I++ client reports.
"""
import os
import subprocess
import sys

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.twin import make_twin
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.motion import simulator as sim_module
from ThreePlanesWorkbench.motion.cmm import IppSource
from ThreePlanesWorkbench.motion.driver import open_controller
from ThreePlanesWorkbench.motion.ipp import (CmmError, IppClient, IppServer, parse_items,
                                             planes_touch)
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.session import (Journal, MeasurementSession, SessionPaused,
                                                 plan_session)
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# A reply takes microseconds; 1 s leaves room for a loaded machine.
FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}
POSES = 6


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=21, noise_um=0.0)


def on_true_planes(twin, journal, atol=1e-3):
    """Every recorded point on its true plane at the true pose of its read-back h.
    The server touches at the exact simulated position, the journal holds grbl's
    read-back with 3 decimals (0.5 um per axis): 1 um covers that rounding."""
    for record in journal.recorded().values():
        mTp = twin.mTb @ twin.true_pose(np.array(record["h_read"]))
        for j, plane in enumerate(record["planes"]):
            normal = mTp[:3, :3] @ twin.plane_normals[j]
            d = (np.array(plane["xyz"]) - mTp[:3, 3]) @ normal
            assert np.max(np.abs(d)) < atol


def test_parse_items():
    assert parse_items("X(75.00000), Y(-50), Z(+4e1), IJK(0,0,1)") == {
        "X": [75.0], "Y": [-50.0], "Z": [40.0], "IJK": [0.0, 0.0, 1.0]}


def test_session_measured_live_over_ipp(tmp_path, twin):
    sim = sim_module.named("ipp-session", time_factor=0.01)
    touch = planes_touch(lambda: twin.mTb @ twin.true_pose(sim.position()), twin.plane_normals)
    plan = (np.arange(POSES), np.vstack([np.zeros(6), twin.random_poses(POSES - 1)]))
    limits = MotionLimits.for_params(twin.nominal, max_feed=3000.0)
    journal = Journal.create(str(tmp_path / "j.jsonl"),
                             plan_session(twin.nominal, *plan, limits))
    home_targets = twin.measure(np.zeros((1, 6)))
    with IppServer(touch, errors={17: "No touch"}) as server:
        client = IppClient("127.0.0.1", server.port, timeout=5.0)
        controller = open_controller("tpsim://ipp-session", **FAST)
        session = MeasurementSession(journal, controller, IppSource(client, home_targets))
        # 12 touches a pose: the 17th fails on pose 1 -> paused, pose 0 kept
        with pytest.raises(SessionPaused, match="pose 1: .*No touch"):
            session.run()
        assert sorted(Journal.open(journal.path).recorded()) == [0]
        session.reconnect(controller)
        assert session.run() == POSES - 1
        controller.close()
        sent = [line for line in client.log.lines if " > " in line]
        client.close()
    assert sent[0].endswith("> 00001 StartSession()")
    assert any("PtMeas(X(" in line for line in sent)
    assert server.measured == 12 * POSES + 5
    on_true_planes(twin, Journal.open(journal.path))


def test_client_errors_name_the_cmm():
    with IppServer(lambda p, n: (p, n)) as server:
        port = server.port
        client = IppClient("127.0.0.1", port, timeout=2.0)
        with pytest.raises(CmmError, match=r"ipp://127.0.0.1:\d+: the CMM refused 'Frobnicate\(\)'"):
            client.command("Frobnicate()")
        client.close()
    with pytest.raises(CmmError, match="cannot connect to the CMM"):
        IppClient("127.0.0.1", port, timeout=1.0)


def test_cli_session_with_a_live_cmm(tmp_path, twin):
    sim = ControllerSimulator("grbl", time_factor=0.01)
    touch = planes_touch(lambda: twin.mTb @ twin.true_pose(sim.position()), twin.plane_normals)
    twin.nominal.write(str(tmp_path / "nominal.json"))
    write_poses(str(tmp_path / "plan.csv"), range(4),
                np.vstack([np.zeros(6), twin.random_poses(3)]))
    write_points_csv(str(tmp_path / "touch.csv"), twin.measure(np.zeros((1, 6))))
    with PtyServer(sim) as pty_server, IppServer(touch) as ipp_server:
        out = subprocess.run(
            [sys.executable, "-m", "ThreePlanesWorkbench", "robot", "session", "run",
             "--port", pty_server.path, "--params", "nominal.json", "--poses", "plan.csv",
             "--journal", "j.jsonl", "--cmm", f"ipp://127.0.0.1:{ipp_server.port}",
             "--touch-points", "touch.csv", "--reply-timeout", "1", "--poll", "0.01"],
            cwd=tmp_path, env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True,
            text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    journal = Journal.open(str(tmp_path / "j.jsonl"))
    assert sorted(journal.recorded()) == [0, 1, 2, 3]
    on_true_planes(twin, journal)
    log = (tmp_path / "j.jsonl.log").read_text()
    assert "cmm > 00003 PtMeas(" in log and " > G90 G1 X" in log
