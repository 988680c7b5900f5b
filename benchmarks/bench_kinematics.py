"""Kinematics benchmark: IK and FK time for 1, 1,000 and 100,000 poses, FK iterations and accuracy.

Poses uniform within +-8 mm / +-4 deg on the embedded default robot; FK
starts from home (cold) and, for the warm figure, from the desired pose
perturbed by 10 um / 0.01 deg (a previous solution nearby). Accuracy is the
FK pose against the pose whose IK gave the displacements.
Single-threaded BLAS. Run: /usr/bin/python3 benchmarks/bench_kinematics.py
"""
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: stable figures on a shared machine
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics as kin
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal

SPAN = np.array([8.0, 8.0, 8.0, 4.0, 4.0, 4.0])


def best_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    params = default_nominal()
    rng = np.random.default_rng(0)
    print("IK / FK on the default robot, poses within +-8 mm, +-4 deg; best of repeats")
    print(f"{'poses':>8} {'IK ms':>9} {'IK us/pose':>11} {'FK ms':>9} {'FK us/pose':>11} "
          f"{'iter max':>8} {'iter mean':>9} {'pos err mm':>11} {'ang err deg':>11} "
          f"{'warm FK ms':>10} {'warm iter':>9}")
    for n in (1, 1000, 100000):
        repeat = 50 if n == 1 else (10 if n == 1000 else 2)
        poses = rng.uniform(-1, 1, (n, 6)) * SPAN
        T = pose_to_matrix(poses)
        t_ik, h = best_time(lambda: kin.inverse_kinematics(params, T), repeat)
        t_fk, (T_fk, info) = best_time(
            lambda: kin.forward_kinematics(params, h, full_output=True), repeat)
        err = np.abs(matrix_to_pose(T_fk) - poses)
        near = pose_to_matrix(poses + rng.normal(0, 1, (n, 6)) * 0.01)
        t_warm, (_, warm) = best_time(
            lambda: kin.forward_kinematics(params, h, T0=near, full_output=True), repeat)
        assert np.all(info["converged"]) and np.all(warm["converged"])
        print(f"{n:>8} {t_ik * 1e3:>9.3f} {t_ik / n * 1e6:>11.3f} {t_fk * 1e3:>9.3f} "
              f"{t_fk / n * 1e6:>11.3f} {info['iterations'].max():>8d} "
              f"{info['iterations'].mean():>9.2f} {err[:, :3].max():>11.2e} "
              f"{err[:, 3:].max():>11.2e} {t_warm * 1e3:>10.3f} {warm['iterations'].mean():>9.2f}")
    poses = rng.uniform(-1, 1, (10000, 6)) * SPAN
    cond = kin.jacobian_condition(params, pose_to_matrix(poses))
    print(f"scaled Jacobian condition (length {kin.characteristic_length(params):.1f} mm): "
          f"home {kin.jacobian_condition(params):.3f}, workspace min {cond.min():.3f}, "
          f"median {np.median(cond):.3f}, max {cond.max():.3f} over 10,000 poses")
    _, info = kin.forward_kinematics(params, kin.inverse_kinematics(params, pose_to_matrix(poses)),
                                     full_output=True)
    print(f"FK final link residual over 10,000 poses: max {info['residual'].max():.2e} mm "
          f"(tolerance 1e-9 mm)")


if __name__ == "__main__":
    main()
