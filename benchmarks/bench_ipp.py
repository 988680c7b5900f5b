"""A live CMM over I++ DME: what the compensated, collision-free session measures.

A 21-pose session on the controller simulator, the CMM being the I++ DME
simulator (``motion.ipp_simulator``: ball radius 1.5 mm, 1 um noise per
coordinate) standing over the digital twin's corner at its TRUE pose. Prints

- the exported points' distance from the true planes (RMS, maximum), and that
  of the raw ball centres the client used to take as points;
- the relative poses bTp(k) from the measured frames against the twin's truth,
  compensated and from the raw centres (the constant 1.5 mm offset of the three
  planes moves the frame origin and errs by offset x angle);
- the least distance of the ball's centre from the part over every move
  (independent of the simulator: NNLS projection on the polar cone), and how
  deep the straight alpha -> beta move of the old client would have gone;
- the CMM commands and the path length per pose, and the seconds per pose.
"""
import functools
import os
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import nnls

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.motion import simulator as sim_module
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.ipp import IppClient
from ThreePlanesWorkbench.motion.ipp_source import IppSource
from ThreePlanesWorkbench.motion.ipp_simulator import (CornerPart, IppServer,
                                                       SimulatedCmm)
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.session import MeasurementSession
from ThreePlanesWorkbench.motion.session_plan import plan_session

POSES = 21
RADIUS = 1.5


def distance_to_corner(points, corner, normals):
    return np.array([np.linalg.norm(normals.T @ nnls(normals.T, p - corner)[0])
                     for p in np.atleast_2d(points)])


def main():
    twin = make_twin(seed=3, noise_um=0.0)
    sim = sim_module.named("bench-ipp", time_factor=1e-3)

    @functools.lru_cache(maxsize=8)
    def solved(h):
        return twin.mTb @ twin.true_pose(np.array(h))
    part = CornerPart(lambda: solved(tuple(sim.position())), twin.plane_normals)
    cmm = SimulatedCmm(part, tools={"Probe1": RADIUS}, noise_mm=0.001,
                       home_position=twin.mTb[:3, 3] + [0.0, 0.0, 120.0])
    poses = np.vstack([np.zeros(6), twin.random_poses(POSES - 1)])
    limits = MotionLimits.for_params(twin.nominal, max_feed=6000.0)
    header = plan_session(twin.nominal, np.arange(POSES), poses, limits)
    with tempfile.TemporaryDirectory() as folder, IppServer(cmm) as server:
        client = IppClient("127.0.0.1", server.port, timeout=10.0)
        source = IppSource(client, twin.measure(np.zeros((1, 6))), poses)
        controller = open_controller("tpsim://bench-ipp", reply_timeout=1.0,
                                     poll_interval=0.005)
        session = MeasurementSession(Journal.create(os.path.join(folder, "j.jsonl"), header),
                                     controller, source)
        t = time.perf_counter()
        session.run()
        elapsed = time.perf_counter() - t
        controller.close()
        source.close()
        journal = Journal.open(session.journal.path)
    records = [journal.recorded()[n] for n in range(POSES)]
    true_mTp = [twin.mTb @ twin.true_pose(np.array(r["h_read"])) for r in records]

    def off_plane(key):
        out = []
        for record, mTp in zip(records, true_mTp):
            for j, plane in enumerate(record["planes"]):
                normal = mTp[:3, :3] @ twin.plane_normals[j]
                out.extend((np.array(plane[key]) - mTp[:3, 3]) @ normal)
        return np.array(out) * 1e3
    for key, what in (("xyz", "compensated points"), ("centre", "raw ball centres")):
        d = off_plane(key)
        print(f"{what:20s}: distance from the true planes RMS {np.sqrt(np.mean(d ** 2)):8.2f} um,"
              f" max {np.abs(d).max():8.2f} um ({len(d)} points)")

    def pose_errors(key):
        measurements = Measurements()
        for record in records:
            for plane in record["planes"]:
                measurements.add(PlanePoints(record["pose"], plane["plane"],
                                             np.array(plane[key]), np.array(plane["ijk"])))
        frames = measured_frames(measurements)
        home = invert_transform(frames[0])
        true_home = invert_transform(true_mTp[0])
        return np.array([np.linalg.norm((home @ frames[n])[:3, 3] -
                                        (true_home @ true_mTp[n])[:3, 3]) for n in range(POSES)])
    for key, what in (("xyz", "compensated points"), ("centre", "raw ball centres")):
        e = pose_errors(key) * 1e3
        print(f"{what:20s}: relative pose bTp(k) position error RMS {np.sqrt(np.mean(e ** 2)):7.2f}"
              f" um, max {e.max():7.2f} um")

    least = np.inf
    for start, end, mTp in cmm.moves:
        normals = twin.plane_normals @ mTp[:3, :3].T
        count = max(2, int(np.ceil(np.linalg.norm(end - start) / 0.1)) + 1)
        samples = start + np.linspace(0, 1, count)[:, None] * (end - start)
        least = min(least, distance_to_corner(samples, mTp[:3, 3], normals).min())
    print(f"least distance of the ball's centre from the part over {len(cmm.moves)} moves: "
          f"{least:.4f} mm (ball radius {RADIUS} mm; {len(cmm.collisions)} collisions)")
    depths = []
    for record, mTp in zip(records, true_mTp):
        normals = twin.plane_normals @ mTp[:3, :3].T
        start = np.array(record["planes"][0]["centre"][-1]) + 2.0 * normals[0]
        end = np.array(record["planes"][1]["xyz"][0]) + 4.0 * normals[1]
        samples = start + np.linspace(0, 1, 400)[:, None] * (end - start)
        # how deep the ball's centre goes inside all three planes (0: it stays out)
        heights = (samples - mTp[:3, 3]) @ normals.T
        depths.append(max(0.0, -heights.max(axis=1).min()))
    print(f"the old straight alpha -> beta move: the ball's centre {np.min(depths):.2f} to "
          f"{np.max(depths):.2f} mm inside the part at {sum(d > 0 for d in depths)} of {POSES} "
          f"poses")
    length = sum(np.linalg.norm(e - s) for s, e, _ in cmm.moves)
    print(f"per pose: {cmm.pt_meas_count / POSES:.0f} PtMeas, {len(cmm.moves) / POSES:.1f} "
          f"straight moves, {length / POSES:.0f} mm of probe path; "
          f"{elapsed / POSES * 1e3:.0f} ms per pose with the simulators")


if __name__ == "__main__":
    main()
