"""Benchmark of pose planning (issue 9) on the digital twin.

For K = 10, 20, 40 poses (home included) and several twins: calibrate with
the full method from K planned poses and from K random poses within the same
limits (+-8 mm, +-4 deg, the strokes, condition <= 10), then drive the true
robot (the twin's own solver) to held-out desired poses with the identified
parameters and measure the pose error (RMS over all held-out poses and over
x, y, z / phi, theta, psi, in um and arc-minutes). Also prints the planner's
prediction and the time it takes.

Run: /usr/bin/python3 benchmarks/bench_planning.py [--twins N] [--held-out J]
"""

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: stable CPU times on a shared machine
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.engine import planning  # noqa: E402
from ThreePlanesWorkbench.engine.identification import calibrate  # noqa: E402
from ThreePlanesWorkbench.engine.twin import make_twin  # noqa: E402
from ThreePlanesWorkbench.engine.verification import verify  # noqa: E402

COUNTS = (10, 20, 40)
ARCMIN_PER_RAD = 60.0 * 180.0 / np.pi


def post_calibration_error(twin, h, desired):
    """Calibrate (full method) from the twin measured at ``h``; RMS pose error on ``desired``."""
    measurements = twin.measure(h)
    result = calibrate(twin.nominal, measurements, (np.arange(len(h)), h), method="full")
    stats = verify(result.params, desired, twin.true_pose).statistics
    rms = stats["rms"]
    return np.sqrt(np.mean(rms[:3] ** 2)), np.sqrt(np.mean(rms[3:] ** 2))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twins", type=int, default=5)
    parser.add_argument("--held-out", type=int, default=50)
    parser.add_argument("--candidates", type=int, default=planning.DEFAULT_CANDIDATES)
    args = parser.parse_args()

    results = {k: {"planned": [], "random": [], "predicted": [], "predicted_random": []}
               for k in COUNTS}
    plan_times = {k: [] for k in COUNTS}
    for seed in range(1, args.twins + 1):
        twin = make_twin(seed=seed)
        limits = planning.WorkspaceLimits(stroke=twin.nominal.stroke)
        rng = np.random.default_rng(1000 + seed)
        desired = twin.random_poses(args.held_out, limits.translation, limits.rotation, rng)
        for k in COUNTS:
            t0 = time.process_time()
            plan = planning.plan_poses(twin.nominal, k, limits, rng=rng,
                                       candidates=args.candidates, random_plans=5)
            plan_times[k].append(time.process_time() - t0)
            _, h_random = planning.random_feasible_poses(twin.nominal, limits, k - 1, rng)
            h_random = np.vstack([np.zeros((1, 6)), h_random])
            r = results[k]
            r["planned"].append(post_calibration_error(twin, plan.h, desired))
            r["random"].append(post_calibration_error(twin, h_random, desired))
            r["predicted"].append((plan.predicted.position_rms * 1000,
                                   plan.predicted.orientation_rms * ARCMIN_PER_RAD))
            r["predicted_random"].append((
                np.median([p.position_rms for p in plan.random_predicted]) * 1000,
                np.median([p.orientation_rms for p in plan.random_predicted]) * ARCMIN_PER_RAD))
            print(f"twin {seed} K={k:2d}: planned {r['planned'][-1][0]:6.2f} um "
                  f"{r['planned'][-1][1]:6.3f}'   random {r['random'][-1][0]:6.2f} um "
                  f"{r['random'][-1][1]:6.3f}'   (plan {plan_times[k][-1]:.1f} s CPU)",
                  flush=True)

    print()
    print(f"Post-calibration RMS pose error on {args.held_out} held-out poses per twin, "
          f"{args.twins} twins, full method; mean over twins (position um, orientation ')")
    print(f"{'K':>3}  {'planned':>16}  {'random':>16}  {'ratio':>11}  "
          f"{'predicted plan':>16}  {'predicted random':>16}  plan CPU s")
    for k in COUNTS:
        r = {name: np.mean(v, axis=0) for name, v in results[k].items()}
        ratio = r["random"] / r["planned"]
        print(f"{k:3d}  {r['planned'][0]:7.2f} {r['planned'][1]:7.3f}'  "
              f"{r['random'][0]:7.2f} {r['random'][1]:7.3f}'  "
              f"{ratio[0]:5.2f} {ratio[1]:5.2f}  "
              f"{r['predicted'][0]:7.2f} {r['predicted'][1]:7.3f}'  "
              f"{r['predicted_random'][0]:7.2f} {r['predicted_random'][1]:7.3f}'  "
              f"{np.mean(plan_times[k]):6.1f}")
    print()
    for half, full in ((10, 20), (20, 40)):
        p = np.mean(results[half]["planned"], axis=0)
        q = np.mean(results[full]["random"], axis=0)
        print(f"planned K={half} vs random K={full}: {p[0]:.2f} um {p[1]:.3f}' vs "
              f"{q[0]:.2f} um {q[1]:.3f}' (planned/random {p[0] / q[0]:.2f}, {p[1] / q[1]:.2f})")


if __name__ == "__main__":
    main()
