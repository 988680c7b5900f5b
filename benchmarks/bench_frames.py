"""Benchmark: plane fits + platform frames + relative poses for 1, 100 and 100,000 poses,
the batched normals against per-plane SVDs, measured_frames on 20 and 1000-pose
campaigns, and the pose noise measured by Monte-Carlo against the propagated uncertainty.

Run: /usr/bin/python3 benchmarks/bench_frames.py  (prints its figures; no pass/fail).
Each pose: three planes of 4 probe points (a non-orthogonal convex corner), 1 um noise.
"""
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.engine.measure import frames, pose_uncertainty
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits, measured_frames
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.poses import relative_poses
from ThreePlanesWorkbench.engine.measure.planes import fit_planes
from ThreePlanesWorkbench.engine.measure.rotations import (invert_transform, matrix_to_pose,
                                                           pose_to_matrix)
from ThreePlanesWorkbench.engine.simulate.plane_corner import corner_edges
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints

NORMALS = {"alpha": np.array([0.0, 0.0, 1.0]),
           "beta": np.array([0.0, np.cos(np.radians(17)), np.sin(np.radians(17))]),
           "gamma": np.array([1.0, 0.25, 0.3]) / np.linalg.norm([1.0, 0.25, 0.3])}
SIGMA = 0.001      # mm
POINTS = 4


def face_locations(rng):
    """POINTS probe locations per face of the corner, 5-35 mm along its edges ({p}, mm)."""
    edges = corner_edges(list(NORMALS.values()))
    out = {}
    for name, (e0, e1) in zip(NORMALS, edges):
        st = rng.uniform(5, 35, (POINTS, 2))
        out[name] = st[:, :1] * e0 + st[:, 1:] * e1
    return out


def simulate(locations, mTp, rng):
    """Noisy points {plane: (K, n, 3)} and probe vectors for frames mTp (K, 4, 4)."""
    pts, ijk = {}, {}
    for name, loc in locations.items():
        noisy = loc + rng.normal(0, SIGMA, (len(mTp), POINTS, 1)) * NORMALS[name]
        pts[name] = np.einsum("kij,knj->kni", mTp[:, :3, :3], noisy) + mTp[:, None, :3, 3]
        normal = mTp[:, :3, :3] @ NORMALS[name]
        ijk[name] = np.repeat(normal[:, None, :], POINTS, axis=1)
    return pts, ijk


def measure(pts, ijk):
    """Fit all planes (one batched call per plane name), frames, relative poses (pose 0 home)."""
    fits = {name: fit_planes(pts[name], ijk[name]) for name in NORMALS}
    mTp = frames.platform_frame(*[v for name in ("alpha", "beta", "gamma")
                                  for v in (fits[name].point, fits[name].normal)])
    is_home = np.zeros(len(mTp), bool)
    is_home[0] = True
    return relative_poses(mTp, is_home)


def main():
    rng = np.random.default_rng(2026)
    locations = face_locations(rng)
    mTb = pose_to_matrix([400, 300, 150, 20, -10, 75])
    print("timing: fit 3 planes x 4 points per pose, build mTp, relative poses bTp "
          "(best of 3; CPU = this process's CPU time, the machine may be shared)")
    print(f"{'poses':>8} {'wall (s)':>10} {'CPU (s)':>10} {'CPU per pose (us)':>18}")
    for count in (1, 100, 100_000):
        moves = np.column_stack([rng.uniform(-5, 5, (count, 3)), rng.uniform(-8, 8, (count, 3))])
        moves[0] = 0
        pts, ijk = simulate(locations, mTb @ pose_to_matrix(moves), rng)
        wall = cpu = np.inf
        for _ in range(3):
            start, start_cpu = time.perf_counter(), time.process_time()
            measure(pts, ijk)
            wall = min(wall, time.perf_counter() - start)
            cpu = min(cpu, time.process_time() - start_cpu)
        print(f"{count:>8} {wall:>10.4f} {cpu:>10.4f} {1e6 * cpu / count:>18.2f}")
    # The batched fit (closed-form scatter eigenvector for large stacks) against an
    # SVD of each plane's centred points, on the 100,000 poses just timed.
    worst = 0.0
    for name in NORMALS:
        normal = fit_planes(pts[name], ijk[name]).normal
        _, _, vt = np.linalg.svd(pts[name] - pts[name].mean(axis=1, keepdims=True),
                                 full_matrices=False)
        worst = max(worst, float(np.max(np.linalg.norm(np.cross(normal, vt[:, 2]), axis=1))))
    print(f"batched normals vs per-plane SVD over {3 * count} planes: max angle {worst:.2e} rad")

    # The path the CLI, calibration and document take: Measurements -> {pose: mTp}.
    # (Its own random stream, so that the Monte-Carlo figures below stay comparable.)
    campaign_rng = np.random.default_rng(7)
    print(f"{'poses':>8} {'measured_frames CPU (s)':>24}")
    for count in (20, 1000):
        mTp = mTb @ pose_to_matrix(np.column_stack([campaign_rng.uniform(-5, 5, (count, 3)),
                                                    campaign_rng.uniform(-8, 8, (count, 3))]))
        pts, ijk = simulate(locations, mTp, campaign_rng)
        m = Measurements()
        for k in range(count):
            for name in NORMALS:
                m.add(PlanePoints(k, name, pts[name][k], ijk[name][k]))
        cpu = np.inf
        for _ in range(3):
            start_cpu = time.process_time()
            measured_frames(m)
            cpu = min(cpu, time.process_time() - start_cpu)
        print(f"{count:>8} {cpu:>24.4f}")

    print()
    trials = 20000
    pose = pose_to_matrix([3, -4, 5, 6, -7, 8])
    home_pts, home_ijk = simulate(locations, np.repeat(mTb[None], trials, 0), rng)
    pose_pts, pose_ijk = simulate(locations, np.repeat((mTb @ pose)[None], trials, 0), rng)
    fits = [{n: fit_planes(p[n], q[n]) for n in NORMALS}
            for p, q in ((home_pts, home_ijk), (pose_pts, pose_ijk))]
    mTp = [frames.platform_frame(*[v for n in ("alpha", "beta", "gamma")
                                   for v in (f[n].point, f[n].normal)]) for f in fits]
    measured = matrix_to_pose(invert_transform(mTp[0]) @ mTp[1])
    spread = measured.std(axis=0, ddof=1)

    m = Measurements()
    for k, T in enumerate((mTb, mTb @ pose)):
        for name, loc in locations.items():
            m.add(PlanePoints(k, name, loc @ T[:3, :3].T + T[:3, 3],
                              np.tile(T[:3, :3] @ NORMALS[name], (POINTS, 1))))
    plane_fits = measured_planes(m)
    cov = pose_uncertainty.pose_covariances(plane_fits, frames_from_fits(plane_fits),
                                            [True, False], sigma=SIGMA)
    u = pose_uncertainty.pose_standard_uncertainties(cov)[1]
    print(f"pose noise of bTp(1) for probe noise {1000 * SIGMA:g} um, {POINTS} points per "
          f"plane, {trials} Monte-Carlo trials")
    print(f"{'':>6} {'measured std':>13} {'propagated':>11} {'ratio':>7}")
    units = ["um"] * 3 + ["'"] * 3
    scale = [1000] * 3 + [60] * 3
    for k, name in enumerate(["x", "y", "z", "phi", "theta", "psi"]):
        print(f"{name:>6} {spread[k] * scale[k]:>10.4f} {units[k]:<2} {u[k] * scale[k]:>8.4f} "
              f"{units[k]:<2} {spread[k] / u[k]:>7.3f}")
    # Same with the noise estimated from the residuals (pooled) instead of known.
    one = [fits[0][n].take(0) for n in NORMALS], [fits[1][n].take(0) for n in NORMALS]
    estimate = pose_uncertainty.pooled_sigma({k: dict(zip(NORMALS, planes))
                                              for k, planes in enumerate(one)})
    print(f"pooled noise estimate from one measured pair (6 planes, 6 dof): "
          f"{1000 * estimate:.3f} um (true {1000 * SIGMA:g} um)")


if __name__ == "__main__":
    main()
