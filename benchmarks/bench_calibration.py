"""Calibration benchmark of issue 4 on the digital twin: accuracy, statistical efficiency, speed.

Run: /usr/bin/python3 benchmarks/bench_calibration.py [--twins N] [--quick]

1. Accuracy, for each probe layout of the twin: "spread" (a CMM program's
   fixed pattern near each face's corners, jittered per pose; the twin's
   default) and "random" (uniform on each face, sometimes nearly collinear),
   and for two designs of the campaign: 20 random poses within +-8 mm /
   +-4 deg plus home (the issue's figures), and 20 poses plus home planned
   by engine.plan.planning within the same limits (what the product recommends).
   Per twin (seed s): 4 points per plane, 1 um noise; calibrate with the full
   method and with the paper's (seed) method on the same data; then drive
   to 50 random held-out desired poses with the inverse kinematics of each
   parameter set (nominal, seed, full) and compare the TRUE pose reached
   (the twin's own solver) with the desired one. RMS over all held-out poses
   of all twins, per component (um, arc-minutes) and pooled (position over
   x, y, z; angle over phi, theta, psi). The seed/full ratio comes with a
   90% bootstrap interval over the twins, and is said to meet the 5x goal
   only when the whole interval does. A third row runs the paper's method
   with a noise-free home measurement: not a method, a split of its loss.
2. Statistical efficiency. The full method's covariance sigma^2 (J^T J)^-1
   propagated to each held-out pose by the pose sensitivity at fixed motor
   displacements (error_propagation.pose_sensitivity) predicts the RMS error; the
   ratio actual / predicted over the repeated twins should be 1 (goal: within
   25%). Compared as twists (dt in um, rotation vector in arc-minutes).
3. Speed on one core: the full method on 21 and on 1001 poses; the analytic
   Jacobian against scipy's finite differences of the same residuals.
"""

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # "on one core" (issue 4)
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import warnings

import numpy as np
from scipy.optimize._numdiff import approx_derivative
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.identify import full
from ThreePlanesWorkbench.engine.identify.full_model import FullModel
from ThreePlanesWorkbench.engine.identify.point_data import gather_points
from ThreePlanesWorkbench.engine.identify.unknowns import ROBOT_UNKNOWNS, UNKNOWNS, track_axes
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.plan.planning import plan_poses
from ThreePlanesWorkbench.engine.plan.workspace import WorkspaceLimits
from ThreePlanesWorkbench.engine.robot.error_propagation import (pose_sensitivity,
                                                                 predicted_pose_error)
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.engine.verify.verification import pose_errors

ARCMIN = np.degrees(1.0) * 60.0   # arc-minutes per radian


def twist_errors(desired_T, reached_T):
    """(K, 6): dt in um, rotation vector of R_reached R_desired^T in arc-minutes."""
    dt = (reached_T[:, :3, 3] - desired_T[:, :3, 3]) * 1e3
    R = np.einsum("kab,kcb->kac", reached_T[:, :3, :3], desired_T[:, :3, :3])
    return np.hstack([dt, Rotation.from_matrix(R).as_rotvec() * ARCMIN])


def pooled(errors):
    """RMS per component (6,), and pooled position / angle RMS."""
    rms = np.sqrt(np.mean(errors ** 2, axis=0))
    return rms, float(np.sqrt(np.mean(rms[:3] ** 2))), float(np.sqrt(np.mean(rms[3:] ** 2)))


def exact_home(twin, h, measurements):
    """``measurements`` with the home pose's points replaced by noise-free ones.

    Only to split the paper's method's loss: how much of it is the home pose
    taken as exact (its noise then biases every pose) and how much the rest.
    """
    noise, twin.noise_um = twin.noise_um, 0.0
    try:
        clean_home = twin.measure(h[:1])
    finally:
        twin.noise_um = noise
    out = type(measurements)()
    for plane in measurements.planes:
        if plane.pose != 0:
            out.add(plane)
    for plane in clean_home.planes:
        out.add(plane)
    return out


def one_twin(seed, layout, design_h=None, poses=20, held_out=50):
    """One twin's campaign and held-out errors. ``design_h`` (K, 6) are the
    nominal motor displacements (home first) of a planned design; default:
    home and ``poses`` random poses."""
    twin = make_twin(seed=seed, noise_um=1.0, points_per_plane=4, layout=layout)
    h = twin.calibration_motors(poses) if design_h is None else design_h
    measurements = twin.measure(h)
    motors = (np.arange(len(h)), h)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result_full = calibrate(twin.nominal, measurements, motors, method="full")
        result_seed = calibrate(twin.nominal, measurements, motors, method="seed")
        result_seed_home = calibrate(twin.nominal, exact_home(twin, h, measurements), motors,
                                     method="seed")
    desired = twin.random_poses(held_out, rng=np.random.default_rng(10_000 + seed))
    desired_T = pose_to_matrix(desired)
    out = {"outliers": len(result_full.outliers)}
    for name, params in (("nominal", twin.nominal), ("seed", result_seed.params),
                         ("seed_home", result_seed_home.params), ("full", result_full.params)):
        h_cmd = inverse_kinematics(params, desired_T)
        reached = twin.true_pose(h_cmd)
        out[name] = pose_errors(desired, reached)
        if name in ("seed", "full"):
            out[name + "_twist"] = twist_errors(desired_T, reached)
        if name == "full":
            G = pose_sensitivity(params, desired_T, h_cmd)
            prediction = predicted_pose_error(result_full.details.covariance, G)
            out["predicted_var"] = prediction.per_axis ** 2   # (6,) mm^2, rad^2
    return out


LAYOUT_NOTES = {
    "spread": "a CMM program's spread pattern near each face's corners (the twin's default)",
    "random": "points uniformly at random on each face (sometimes nearly collinear)",
}
DESIGN_NOTES = {
    "random": "20 random poses + home",
    "planned": "20 poses + home planned by engine.plan.planning (I-optimal, the `plan` command)",
}
#: Bootstrap resamples of the twins for the ratios' confidence intervals.
BOOTSTRAP = 4000


def position_angle(mean_squares):
    """Pooled position (um) and angle (') RMS from per-component mean squares (..., 6)."""
    return (np.sqrt(np.mean(mean_squares[..., :3], axis=-1)),
            np.sqrt(np.mean(mean_squares[..., 3:], axis=-1)))


def ratio_interval(runs, numerator, denominator, rng):
    """The pooled RMS ratio numerator/denominator (position, angle) and its 90%
    bootstrap interval over the twins (each twin's held-out poses resampled together)."""
    a = np.array([np.mean(r[numerator] ** 2, axis=0) for r in runs])     # (twins, 6)
    b = np.array([np.mean(r[denominator] ** 2, axis=0) for r in runs])
    picks = rng.integers(0, len(runs), (BOOTSTRAP, len(runs)))
    ratios = np.stack(position_angle(a[picks].mean(axis=1)), -1) / \
        np.stack(position_angle(b[picks].mean(axis=1)), -1)               # (BOOTSTRAP, 2)
    point = np.array(position_angle(a.mean(axis=0))) / np.array(position_angle(b.mean(axis=0)))
    return point, np.percentile(ratios, [5, 95], axis=0)


def accuracy(twins, layout, design="random", design_h=None):
    print(f"== 1-2. Accuracy, {layout} probe layout: {LAYOUT_NOTES[layout]};")
    print(f"   {DESIGN_NOTES[design]}")
    print(f"   {twins} twins: 4 points/plane, 1 um, poses within +-8 mm / +-4 deg; "
          f"50 random held-out poses each")
    runs = [one_twin(seed, layout, design_h) for seed in range(twins)]
    header = f"{'':<24}" + "".join(f"{c:>9}" for c in ("x um", "y um", "z um", "phi '",
                                                        "theta '", "psi '"))
    print(header + "pos um".rjust(9) + "ang '".rjust(9))
    figures = {}
    for name, label in (("nominal", "pre-calibration"), ("seed", "paper's method (seed)"),
                        ("seed_home", "  same, home exact (*)"), ("full", "full method")):
        rms, pos, ang = pooled(np.concatenate([r[name] for r in runs]))
        figures[name] = (pos, ang)
        print(f"{label:<24}" + "".join(f"{v:>9.3f}" for v in rms) + f"{pos:>9.3f}{ang:>9.4f}")
    print("  (*) not a method: the paper's, given a noise-free home measurement, to show how "
          "much of\n      its loss comes from taking the measured home pose as exact")
    pos, ang = figures["full"]
    print(f"goal post-calibration < 3 um and < 0.5': position {pos:.3f} um "
          f"{'MET' if pos < 3 else 'NOT MET'}, angle {ang:.4f}' {'MET' if ang < 0.5 else 'NOT MET'}")
    (ratio_pos, ratio_ang), ((lo_pos, lo_ang), (hi_pos, hi_ang)) = ratio_interval(
        runs, "seed", "full", np.random.default_rng(7))
    # A ratio is only said to meet or miss the goal when its whole interval does.
    verdict = ("MET" if min(lo_pos, lo_ang) >= 5 else
               "NOT MET" if min(hi_pos, hi_ang) < 5 else "NOT SHOWN (an interval contains 5x)")
    print(f"goal >= 5x better than the seed method: position {ratio_pos:.1f}x "
          f"(90% interval over twins {lo_pos:.1f}-{hi_pos:.1f}), angle {ratio_ang:.1f}x "
          f"({lo_ang:.1f}-{hi_ang:.1f}): {verdict}")
    print(f"pre-calibration: position {figures['nominal'][0]:.1f} um, angle "
          f"{figures['nominal'][1]:.2f}' (paper's Table II: hundreds of um, 4-8')")
    print(f"probe points rejected as outliers by the full method (clean data): "
          f"{sum(r['outliers'] for r in runs)} in {twins} fits")

    twist = np.concatenate([r["full_twist"] for r in runs])
    actual = np.sqrt(np.mean(twist ** 2, axis=0))
    predicted = np.sqrt(np.mean([r["predicted_var"] for r in runs], axis=0))
    predicted = predicted * np.array([1e3] * 3 + [ARCMIN] * 3)
    actual_pos, pred_pos = np.sqrt(np.mean(actual[:3] ** 2)), np.sqrt(np.mean(predicted[:3] ** 2))
    actual_ang, pred_ang = np.sqrt(np.mean(actual[3:] ** 2)), np.sqrt(np.mean(predicted[3:] ** 2))
    print("covariance-predicted vs actual RMS (twist: dt um, rotation vector '):")
    print(f"{'':<24}" + "".join(f"{c:>9}" for c in ("dx", "dy", "dz", "wx", "wy", "wz")))
    print(f"{'predicted':<24}" + "".join(f"{v:>9.3f}" for v in predicted))
    print(f"{'actual':<24}" + "".join(f"{v:>9.3f}" for v in actual))
    print(f"actual / predicted: position {actual_pos / pred_pos:.3f}, angle "
          f"{actual_ang / pred_ang:.3f} (goal: within 25%: "
          f"{'MET' if max(abs(actual_pos / pred_pos - 1), abs(actual_ang / pred_ang - 1)) <= 0.25 else 'NOT MET'})")
    # The full method fits all probe points by maximum likelihood; its covariance is
    # the Cramer-Rao bound of the data (checked by the actual/predicted ratio above),
    # so no unbiased estimator gets below it on this data. Compared in the same
    # measure (twists), per component: 5x the paper's method's error against it.
    seed_twist = np.concatenate([r["seed_twist"] for r in runs])
    seed_pos = np.sqrt(np.mean(seed_twist[:, :3] ** 2))
    seed_ang = np.sqrt(np.mean(seed_twist[:, 3:] ** 2))
    for label, need, limit, unit in (("position", seed_pos / 5, pred_pos, "um"),
                                     ("angle", seed_ang / 5, pred_ang, "'")):
        if limit > need:
            print(f"{label}: 5x would need {need:.3f} {unit} (twist RMS) after calibration; "
                  f"the statistical limit of\n  this data (the full method's covariance, "
                  f"Cramer-Rao bound) is {limit:.3f} {unit}: out of reach of any unbiased "
                  f"estimator")
    print()


def robustness(twins):
    print(f"== Robustness: the spread-layout campaigns with 3 mis-touches of 30 um each "
          f"({twins} twins)")
    found = missed = false = 0
    drift = []
    for seed in range(twins):
        twin = make_twin(seed=seed, noise_um=1.0, points_per_plane=4)
        h = twin.calibration_motors(20)
        numbers = list(range(len(h)))
        clean = full.fit_full(twin.nominal, twin.measure(h, rng=np.random.default_rng(seed)),
                              numbers, h)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dirty = full.fit_full(twin.nominal, twin.measure(h, outliers=3, outlier_um=30.0,
                                                             rng=np.random.default_rng(seed)),
                                  numbers, h)
        injected = set(twin.injected_outliers)
        flagged = {(o["pose"], o["plane"], o["index"]) for o in dirty.outliers}
        found += len(injected & flagged)
        missed += len(injected - flagged)
        false += len(flagged - injected)
        keep = np.arange(60) % 10 != 8
        drift.append(np.max(np.abs(dirty.params.to_vector() - clean.params.to_vector())[keep]
                            / clean.std[keep]))
    print(f"mis-touches found {found} of {found + missed}, good points rejected {false}; "
          f"largest parameter change against the clean data {max(drift):.2f} sigma "
          f"(3 of 252 points gone: noise-level changes)")


def best_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def speed(quick):
    print("== 3. Speed (spread layout; one BLAS thread; best and median of repeated runs)")
    for poses, repeat in ((20, 7), (1000, 1 if quick else 3)):
        twin = make_twin(seed=123)
        h = twin.calibration_motors(poses)
        measurements = twin.measure(h)
        numbers = list(range(len(h)))
        best, median = best_time(lambda: full.fit_full(twin.nominal, measurements, numbers, h),
                                 repeat)
        goal = 0.1 if poses == 20 else 2.0
        fit = full.fit_full(twin.nominal, measurements, numbers, h)
        print(f"full method, {poses + 1} poses ({len(fit.kept)} points): best {best * 1e3:.1f} ms, "
              f"median {median * 1e3:.1f} ms ({fit.iterations} iterations) goal < {goal * 1e3:.0f} ms: "
              f"{'MET' if best < goal else 'NOT MET'}")

    twin = make_twin(seed=124)
    h = twin.calibration_motors(20)
    measurements = twin.measure(h)
    fit = full.fit_full(twin.nominal, measurements, list(range(len(h))), h)
    u0 = twin.nominal.u
    dominant, free = track_axes(u0)
    signs = np.sign(u0[np.arange(6), dominant])
    data = gather_points(measurements, list(range(len(h))))
    model = FullModel(h, data, dominant, free, signs)
    x0, mTb0, T0 = fit.unknowns, fit.mTb, fit.poses

    def residuals(z):
        # The same local coordinates as the analytic Jacobian: additive robot and
        # plane unknowns, the CMM frame moved by (dt, w) in {b}.
        x = x0.copy()
        c = ROBOT_UNKNOWNS
        x[:c] += z[:c]
        x[c + 6:] += z[c + 6:]
        motion = np.eye(4)
        motion[:3, :3] = Rotation.from_rotvec(z[c + 3:c + 6]).as_matrix()
        motion[:3, 3] = z[c:c + 3]
        T = model.poses(x, T0=T0)
        return model.evaluate(x, mTb0 @ motion, T, jacobian=False)

    def analytic():
        return model.evaluate(x0, mTb0, model.poses(x0, T0=T0))[1]

    z0 = np.zeros(UNKNOWNS)
    t_an, _ = best_time(analytic, 20)
    t_fd, _ = best_time(lambda: approx_derivative(residuals, z0, method="2-point"), 5)
    J_an = analytic()
    J_fd = approx_derivative(residuals, z0, method="3-point")
    agreement = np.max(np.abs(J_an - J_fd)) / np.max(np.abs(J_an))
    print(f"Jacobian (21 poses, {J_an.shape[0]} x {J_an.shape[1]}): analytic {t_an * 1e3:.2f} ms, "
          f"scipy 2-point finite differences {t_fd * 1e3:.1f} ms: {t_fd / t_an:.0f}x "
          f"(goal >= 20x: {'MET' if t_fd / t_an >= 20 else 'NOT MET'}); largest difference to "
          f"3-point differences {agreement:.1e} of the largest entry")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--twins", type=int, default=20,
                        help="repeated twins per probe layout (default 20)")
    parser.add_argument("--quick", action="store_true", help="fewer timing repeats")
    args = parser.parse_args()
    t0 = time.perf_counter()
    for layout in ("spread", "random"):
        accuracy(args.twins, layout)
    nominal = default_nominal()
    plan = plan_poses(nominal, 21, WorkspaceLimits(stroke=nominal.stroke),
                      rng=np.random.default_rng(1))
    for layout in ("spread", "random"):
        accuracy(args.twins, layout, "planned", plan.h)
    robustness(min(args.twins, 10))
    speed(args.quick)
    print(f"(benchmark took {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
