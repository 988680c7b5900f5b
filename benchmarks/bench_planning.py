"""Benchmark of pose planning (issue 9) on the digital twin.

For K = 10, 20, 40 poses (home included) and several twins: calibrate with
the full method from K planned poses (the default criterion, I-optimal, and
the D_s-optimal design it starts from, both from the same candidates) and
from K random poses within the same limits (+-8 mm, +-4 deg, the strokes,
condition <= 10), then drive the true robot (the twin's own solver) to
held-out desired poses with the identified parameters and measure the pose
error (RMS over all held-out poses, over ``--repeats`` measurements of the
same poses with fresh CMM noise, and over x, y, z / phi, theta, psi, in um
and arc-minutes). One measurement's error is a noisy draw (a quadratic form
of the parameters' Gaussian error, ~25 % spread): the repeats let a 10 %
difference between criteria show. Also prints the planner's prediction and
the time it takes.

Run: /usr/bin/python3 benchmarks/bench_planning.py [--twins N] [--held-out J] [--repeats R]
     [--layout spread|random]
"""

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: stable CPU times on a shared machine
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.plan import planning, workspace
from ThreePlanesWorkbench.engine.simulate.plane_corner import LAYOUTS
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.engine.verify.verification import verify

COUNTS = (10, 20, 40)
ARCMIN_PER_RAD = 60.0 * 180.0 / np.pi


def post_calibration_error(twin, h, desired, repeats):
    """Calibrate (full method) from the twin measured at ``h``, ``repeats`` times with fresh
    noise; RMS pose error on ``desired`` over all of them (um, arc-minutes)."""
    squares = []
    for _ in range(repeats):
        measurements = twin.measure(h)
        result = calibrate(twin.nominal, measurements, (np.arange(len(h)), h), method="full")
        squares.append(verify(result.params, desired, twin.true_pose).statistics["rms"] ** 2)
    ms = np.mean(squares, axis=0)
    return np.sqrt(np.mean(ms[:3])), np.sqrt(np.mean(ms[3:]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twins", type=int, default=5)
    parser.add_argument("--held-out", type=int, default=50)
    parser.add_argument("--candidates", type=int, default=workspace.DEFAULT_CANDIDATES)
    parser.add_argument("--repeats", type=int, default=4)
    parser.add_argument("--layout", choices=LAYOUTS, default="spread",
                        help="the twin's probe-point layout (default spread)")
    args = parser.parse_args()

    results = {k: {"planned": [], "D_s": [], "random": [], "predicted": [],
                   "predicted_D_s": [], "predicted_random": []} for k in COUNTS}
    plan_times = {k: [] for k in COUNTS}
    for seed in range(1, args.twins + 1):
        twin = make_twin(seed=seed, layout=args.layout)
        limits = workspace.WorkspaceLimits(stroke=twin.nominal.stroke)
        rng = np.random.default_rng(1000 + seed)
        desired = twin.random_poses(args.held_out, limits.translation, limits.rotation, rng)
        for k in COUNTS:
            # Both criteria choose from the same candidates (same generator state).
            plan_seed = int(rng.integers(2 ** 32))
            t0 = time.process_time()
            plan = planning.plan_poses(twin.nominal, k, limits,
                                       rng=np.random.default_rng(plan_seed),
                                       candidates=args.candidates, random_plans=5)
            plan_times[k].append(time.process_time() - t0)
            plan_d = planning.plan_poses(twin.nominal, k, limits,
                                         rng=np.random.default_rng(plan_seed),
                                         candidates=args.candidates, random_plans=0,
                                         criterion="D")
            _, h_random = workspace.random_feasible_poses(twin.nominal, limits, k - 1, rng)
            h_random = np.vstack([np.zeros((1, 6)), h_random])
            r = results[k]
            r["planned"].append(post_calibration_error(twin, plan.h, desired, args.repeats))
            r["D_s"].append(post_calibration_error(twin, plan_d.h, desired, args.repeats))
            r["random"].append(post_calibration_error(twin, h_random, desired, args.repeats))
            for key, p in (("predicted", plan), ("predicted_D_s", plan_d)):
                r[key].append((p.predicted.position_rms_mm * 1000,
                               p.predicted.orientation_rms_rad * ARCMIN_PER_RAD))
            r["predicted_random"].append((
                np.median([p.position_rms_mm for p in plan.random_predicted]) * 1000,
                np.median([p.orientation_rms_rad for p in plan.random_predicted]) * ARCMIN_PER_RAD))
            print(f"twin {seed} K={k:2d}: planned {r['planned'][-1][0]:6.2f} um "
                  f"{r['planned'][-1][1]:6.3f}'   D_s {r['D_s'][-1][0]:6.2f} um "
                  f"{r['D_s'][-1][1]:6.3f}'   random {r['random'][-1][0]:6.2f} um "
                  f"{r['random'][-1][1]:6.3f}'   (plan {plan_times[k][-1]:.1f} s CPU)",
                  flush=True)

    print()
    print(f"Post-calibration RMS pose error on {args.held_out} held-out poses x {args.repeats} "
          f"measurements per twin, {args.twins} twins, {args.layout} probe points, full "
          f"method; mean over twins "
          f"(position um, orientation '); planned = {planning.DEFAULT_CRITERION}-optimal")
    print(f"{'K':>3}  {'planned':>16}  {'D_s-optimal':>16}  {'random':>16}  {'ratio':>11}  "
          f"{'predicted plan':>16}  {'predicted D_s':>16}  {'predicted random':>16}  "
          f"plan CPU s")
    for k in COUNTS:
        r = {name: np.mean(v, axis=0) for name, v in results[k].items()}
        ratio = r["random"] / r["planned"]
        print(f"{k:3d}  {r['planned'][0]:7.2f} {r['planned'][1]:7.3f}'  "
              f"{r['D_s'][0]:7.2f} {r['D_s'][1]:7.3f}'  "
              f"{r['random'][0]:7.2f} {r['random'][1]:7.3f}'  "
              f"{ratio[0]:5.2f} {ratio[1]:5.2f}  "
              f"{r['predicted'][0]:7.2f} {r['predicted'][1]:7.3f}'  "
              f"{r['predicted_D_s'][0]:7.2f} {r['predicted_D_s'][1]:7.3f}'  "
              f"{r['predicted_random'][0]:7.2f} {r['predicted_random'][1]:7.3f}'  "
              f"{np.mean(plan_times[k]):6.1f}")
    print()
    for half, full in ((10, 20), (20, 40)):
        q = np.mean(results[full]["random"], axis=0)
        for name in ("planned", "D_s"):
            p = np.mean(results[half][name], axis=0)
            print(f"{name} K={half} vs random K={full}: {p[0]:.2f} um {p[1]:.3f}' vs "
                  f"{q[0]:.2f} um {q[1]:.3f}' ({name}/random {p[0] / q[0]:.2f}, "
                  f"{p[1] / q[1]:.2f})")


if __name__ == "__main__":
    main()
