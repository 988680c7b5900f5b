"""Models beyond the 60 parameters (issue 15) on digital twins: drives, compliance, no effect.

Run: /usr/bin/python3 benchmarks/bench_models.py [--twins N] [--poses K]

Per twin (seed s): the geometry, CMM frame and planes of make_twin(s), 60
poses plus home (the issue's campaign), 4 points per plane, 1 um noise; held
out: 50 random desired poses driven in order from home with each parameter
set's inverse (engine/identify/model_kinematics.model_inverse_kinematics, the
drive model's inverse sequence aware), the TRUE pose reached (the twin's own
solver, drives and loaded links included) against the desired one; the
figure is the 3D position RMS over all held-out poses of all twins (um),
with the range of the twins' own figures.

1. Drive twins (scale 0.15 %, lead error 1.5-3 um at a 5 mm pitch, backlash
   4-8 um): the geometric model, the drive model, and the drives known
   exactly (the same points with the true carriage displacements as the
   motors file, geometric model, carriages then put exactly where it says).
   Goals: drive <= geometric / 2.5, drive <= 1.5 x known + 0.3 um.
2. Compliance twins (1.2-2.8 um/N, 150 N, centre of mass 30 mm off the
   platform's origin, gravity -Y_b): geometric, compliance, and a rigid
   robot of the same geometry measured the same way. Goals as above.
3. Twins without the effects: each model against the geometric one on the
   same data. Goal: at most 10 % worse.
4. Drift (not a goal of the issue, its size reported): twins whose CMM view
   of the base drifts 5 um over the session, home measured again after
   every 15 poses; the drift the calibration reports against the truth.

Uncertainty (in 1 and 2): the fit's covariance (every unknown) propagated to the
   held-out poses (accuracy_prediction.pose_error_prediction) against the
   actual errors over the repeated twins, per axis pooled. Goal: the ratio
   actual / predicted within 25 % of 1.
"""

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.engine.calibrate.accuracy_prediction import pose_error_prediction
from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.simulate.twin import DigitalTwin
from ThreePlanesWorkbench.engine.simulate.twin_effects import (make_effects_twin, random_drives,
                                                               random_load)

PITCH_MM = 5.0
GRAVITY = (0.0, -1.0, 0.0)


def calibrate_quietly(twin, h, measurements, model):
    """The calibration, its diagnostics kept in the result (not printed)."""
    return calibrate_model(twin.nominal, measurements, (np.arange(len(h)), h), model=model,
                           screw_pitch_mm=PITCH_MM, gravity=GRAVITY, diagnostics=Diagnostics())


def held_out_errors(twin, result, desired_T, rigid=False):
    """(K, 3) position errors (um) at the desired poses driven in order from home."""
    drive, compliance = models_of(result.params)
    commands, _ = model_inverse_kinematics(result.params, desired_T, drive, compliance)
    reached = (DigitalTwin.true_pose(twin, commands) if rigid else twin.true_pose(commands))
    return (reached[:, :3, 3] - desired_T[:, :3, 3]) * 1e3


def desired_poses(twin, seed, count):
    return pose_to_matrix(twin.random_poses(count, rng=np.random.default_rng(10_000 + seed)))


def run_twin(seed, effect, models, poses, held_out):
    """Held-out errors per model (and reference) of one twin; predictions per model."""
    rng = np.random.default_rng(500 + seed)
    twin = make_effects_twin(seed, drives=random_drives(rng) if effect == "drives" else None,
                             load=random_load(rng) if effect == "load" else None)
    h = twin.calibration_motors(poses)
    measurements = twin.measure(h)
    desired = desired_poses(twin, seed, held_out)
    errors, predicted = {}, {}
    for model in models:
        result = calibrate_quietly(twin, h, measurements, model)
        errors[model] = held_out_errors(twin, result, desired)
        if model != "geometric":
            predicted[model] = pose_error_prediction(result, desired).per_axis[:3] * 1e3
    if effect == "drives":
        # The same points, the motors file holding where the carriages really went.
        known = calibrate_quietly(twin, twin.carriages(h), measurements, "geometric")
        errors["known"] = held_out_errors(twin, known, desired, rigid=True)
    elif effect == "load":
        rigid = make_effects_twin(seed)
        reference = calibrate_quietly(rigid, h, rigid.measure(h), "geometric")
        errors["known"] = held_out_errors(rigid, reference, desired)
    return errors, predicted


def rms3(e):
    return float(np.sqrt(np.mean(np.sum(e ** 2, axis=1))))


def summary(per_twin, name):
    pooled = rms3(np.vstack([t[name] for t in per_twin]))
    each = [rms3(t[name]) for t in per_twin]
    return pooled, min(each), max(each)


def mark(ok):
    return "MET" if ok else "NOT MET"


def effect_section(title, effect, model, twins, poses, held_out, reference_name):
    print(f"\n{title}")
    per_twin, predictions, started = [], [], time.time()
    for s in range(twins):
        errors, predicted = run_twin(s, effect, ("geometric", model), poses, held_out)
        per_twin.append(errors)
        predictions.append(predicted[model])
    g, m, k = (summary(per_twin, n) for n in ("geometric", model, "known"))
    for label, (pooled, lo, hi) in (("geometric model", g), (f"{model} model", m),
                                    (reference_name, k)):
        print(f"  {label:<34s} {pooled:6.2f} um 3D RMS (twins {lo:.2f}-{hi:.2f})")
    print(f"  goal geometric / {model} >= 2.5: {g[0] / m[0]:.2f}  {mark(g[0] / m[0] >= 2.5)}")
    bound = 1.5 * k[0] + 0.3
    print(f"  goal {model} <= 1.5 x reference + 0.3 um = {bound:.2f}: {m[0]:.2f}  "
          f"{mark(m[0] <= bound)}")
    actual = np.sqrt(np.mean(np.vstack([t[model] for t in per_twin]) ** 2, axis=0))
    predicted = np.sqrt(np.mean(np.array(predictions) ** 2, axis=0))
    ratio = float(np.sqrt(np.mean(actual ** 2)) / np.sqrt(np.mean(predicted ** 2)))
    print(f"  uncertainty: actual per axis {np.round(actual, 2).tolist()} um, predicted "
          f"{np.round(predicted, 2).tolist()} um; actual / predicted {ratio:.2f}  "
          f"{mark(abs(ratio - 1.0) <= 0.25)}")
    print(f"  ({twins} twins, {time.time() - started:.0f} s)")


def cost_section(twins, poses, held_out):
    print("\n3. Twins without drive errors or load: what a term costs")
    models = ("geometric", "drive", "compliance", "drive,compliance")
    per_twin = []
    for s in range(twins):
        errors, _ = run_twin(s, None, models, poses, held_out)
        per_twin.append(errors)
    g = summary(per_twin, "geometric")
    print(f"  {'geometric model':<34s} {g[0]:6.2f} um 3D RMS (twins {g[1]:.2f}-{g[2]:.2f})")
    for model in models[1:]:
        m = summary(per_twin, model)
        print(f"  {model + ' model':<34s} {m[0]:6.2f} um 3D RMS (twins {m[1]:.2f}-{m[2]:.2f}); "
              f"cost {m[0] / g[0] - 1.0:+.1%}  {mark(m[0] <= 1.10 * g[0])}")


def drift_section(twins, poses):
    from ThreePlanesWorkbench.engine.simulate.twin_effects import random_drift
    print("\n4. Drift of 5 um over the session, home measured again after every 15 poses")
    found, true, std = [], [], []
    for s in range(twins):
        rng = np.random.default_rng(700 + s)
        twin = make_effects_twin(s, drift=random_drift(rng, 5.0))
        h = twin.calibration_motors(poses)
        rows = [h[:1]]
        for start in range(1, len(h), 15):
            rows += [h[start:start + 15], np.zeros((1, 6))]
        h = np.vstack(rows)
        result = calibrate_quietly(twin, h, twin.measure(h), "geometric")
        drift = result.statistics["model"]["drift"]
        found.append(drift["dt_um"])
        std.append(drift["dt_std_um"])
        true.append(twin.drift.dt_mm * 1e3)
    error = np.array(found) - np.array(true)
    print(f"  translation drift: true {np.mean(np.linalg.norm(true, axis=1)):.2f} um, error of "
          f"the estimate {np.sqrt(np.mean(error ** 2)):.2f} um RMS per axis, its reported std "
          f"{np.sqrt(np.mean(np.array(std) ** 2)):.2f} um")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twins", type=int, default=12)
    parser.add_argument("--poses", type=int, default=60)
    parser.add_argument("--held-out", type=int, default=50)
    args = parser.parse_args(argv)
    print(f"bench_models: {args.twins} twins per case, {args.poses} poses + home, 4 points per "
          f"plane, 1 um noise, {args.held_out} held-out poses each")
    effect_section("1. Drive errors (scale 0.15 %, lead 1.5-3 um at 5 mm, backlash 4-8 um)",
                   "drives", "drive", args.twins, args.poses, args.held_out,
                   "drives known exactly")
    effect_section("2. Compliance (1.2-2.8 um/N, 150 N, centre of mass 30 mm off, gravity -Y)",
                   "load", "compliance", args.twins, args.poses, args.held_out,
                   "rigid robot, same measurements")
    cost_section(args.twins, args.poses, args.held_out)
    drift_section(args.twins, args.poses)


if __name__ == "__main__":
    main()
