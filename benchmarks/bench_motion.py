"""Motion layer figures: what a measurement session costs besides the robot and the CMM.

Prints
- the pre-flight check of a 21-pose plan (IK, strokes, FK path checks),
- the journal's durable append (write + fsync) per pose,
- the per-pose overhead of a full 21-pose session through the simulator
  (motion time scaled to ~0, so what remains is protocol, polling, journaling
  and the twin's points), on the tpsim:// URL and on a real pseudo-terminal,
  grbl and PI GCS.
"""
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.motion.cmm import TwinSource
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.session import MeasurementSession
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer

POSES = 21


def main():
    twin = make_twin(seed=1)
    numbers = np.arange(POSES)
    poses = np.vstack([np.zeros(6), twin.random_poses(POSES - 1)])
    limits = MotionLimits.for_params(twin.nominal, max_feed=6000.0)

    t = time.perf_counter()
    header = plan_session(twin.nominal, numbers, poses, limits)   # IK, strokes, path checks
    print(f"pre-flight check of {POSES} poses (IK, strokes, 8-sample FK path checks): "
          f"{(time.perf_counter() - t) * 1e3:.1f} ms")

    with tempfile.TemporaryDirectory() as folder:
        journal = Journal.create(os.path.join(folder, "fsync.jsonl"), header)
        record = {"record": "pose", "pose": 0, "planes": twin.measure(np.zeros((1, 6))).planes[0]
                  .xyz.tolist()}
        t = time.perf_counter()
        for _ in range(50):
            journal.append(record)
        print(f"journal append + fsync: {(time.perf_counter() - t) / 50 * 1e3:.2f} ms per record")

        for transport in ("url", "pty"):
            for dialect in ("grbl", "gcs"):
                server = None
                if transport == "pty":
                    server = PtyServer(ControllerSimulator(dialect, time_factor=1e-4)).start()
                    port = server.path
                else:
                    port = f"tpsim://bench-{dialect}?dialect={dialect}&time_factor=1e-4"
                controller = open_controller(port, dialect, reply_timeout=1.0,
                                             poll_interval=0.005)
                journal = Journal.create(os.path.join(folder, f"{transport}-{dialect}.jsonl"),
                                         header)
                session = MeasurementSession(journal, controller, TwinSource(twin))
                t = time.perf_counter()
                session.run()
                elapsed = time.perf_counter() - t
                controller.close()
                if server:
                    server.stop()
                print(f"session of {POSES} poses, {transport:3s} {dialect:4s}: "
                      f"{elapsed:.2f} s, {elapsed / POSES * 1e3:.1f} ms per pose "
                      f"(poll interval 5 ms)")


if __name__ == "__main__":
    main()
