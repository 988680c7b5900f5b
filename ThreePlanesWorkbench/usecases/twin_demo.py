"""The demo's campaign on the digital twin: the fewest poses a method accepts, the poses
measured, the paper's verification before and after the calibration (measured by the
twin's CMM, and against the pose truly reached), and the report and files it writes.

Lengths in mm, pose errors in um and arc minutes as ``engine.verify.verification``
gives them; the twin is ``engine.simulate.twin``'s. ``cli/demo.py`` runs the demo, its
document is ``document/demo_run.py``'s.
"""

import os

import numpy as np

from ThreePlanesWorkbench.engine.identify import seed
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS
from ThreePlanesWorkbench.engine.verify import verification
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.tables import write_motors
from ThreePlanesWorkbench.report import html as report_html
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters, write_result
from ThreePlanesWorkbench.usecases.pose_rms_words import pose_rms_words


def minimum_poses(method, points_per_plane):
    """The fewest calibration poses besides home the identification method accepts."""
    if method == "seed":
        # more than FREE_PER_LINK poses, home included
        return seed.FREE_PER_LINK
    # more probe points than unknowns: (K + 1) poses x 3 planes x n points > UNKNOWNS
    return UNKNOWNS // (3 * points_per_plane)


def measure_twin(twin, poses):
    """The twin's calibration campaign, home and ``poses`` poses: ``(pose_numbers,
    h (K+1, 6) mm, Measurements)``."""
    h = twin.calibration_motors(poses)
    return np.arange(len(h)), h, twin.measure(h)


def verify_on_twin(twin, nominal, calibrated, count, diagnostics):
    """The paper's verification on the twin: ``count`` fresh desired poses driven with the
    ``nominal`` and with the ``calibrated`` parameters, each run measured by its CMM.

    Returns ``(errors, true_runs)``: ``errors`` the Result's pose errors (``kind``
    "verification", ``pose_numbers`` 1..count, ``desired`` (count, 6), ``before`` and
    ``after`` the measured errors); ``true_runs`` ``{"before", "after"}`` the
    verifications against the pose truly reached, which only the twin knows.
    """
    desired = twin.random_poses(count)
    runs, true_runs = {}, {}
    for name, params in (("before", nominal), ("after", calibrated)):
        h_run = verification.displacements_for(params, desired)
        measured = twin.measure(np.vstack([np.zeros((1, 6)), h_run]))
        targets = {k + 1: desired[k] for k in range(len(desired))}
        runs[name] = verification.verify_measured(params, targets, measured,
                                                  diagnostics=diagnostics)
        # What the CMM cannot show: the pose truly reached (the twin knows it). The
        # measured errors above also hold each pose's own measurement noise.
        true_runs[name] = verification.verify(params, desired, twin.true_pose)
    errors = {"kind": "verification", "pose_numbers": list(range(1, len(desired) + 1)),
              "desired": desired, "before": runs["before"].errors,
              "after": runs["after"].errors}
    return errors, true_runs


def parameter_errors(params, truth):
    """Largest |params - truth| per kind: joints (mm), track directions (mrad), lengths (mm)."""
    d = np.abs(params.to_vector() - truth.to_vector()).reshape(6, 10)
    return d[:, 0:6].max(), 1000 * d[:, 6:9].max(), d[:, 9].max()


def true_error_text(statistics):
    """``x 1.2, y 1.1, z 0.9 um; phi 0.11, theta 0.13, psi 0.12 '`` (RMS) of a verification."""
    return pose_rms_words(statistics["rms"], position_format=".2f", angle_format=".3f")


def demo_summary(twin, nominal, calibration, true_runs, poses, verify, noise_um, twin_seed,
                 seconds):
    """The report's summary of the demo ``{what: text}``: the campaign (``poses`` besides
    home, ``verify`` verification poses, ``noise_um`` um, the twin's ``twin_seed``), the
    parameters' errors against the twin's truth before and after, the identification's
    ``seconds``, the true pose errors of :func:`verify_on_twin` and the identifiability."""
    nj, nu, nl = parameter_errors(nominal, twin.truth)
    ij, iu, il = parameter_errors(calibration.params, twin.truth)
    summary = {
        "nominal parameters": "the Robot bound to the CAD model in the document",
        "calibration poses": f"home + {poses}",
        "verification poses": f"{verify} fresh poses, driven with each model, measured by "
                              "the CMM (eqns 5-6)",
        "CMM noise": f"{noise_um:g} um per coordinate, "
                     f"{twin.points_per_plane} points per plane ({twin.layout} layout)",
        "twin seed": str(twin_seed),
        "nominal - truth (max)": f"joints {nj:.3f} mm, tracks {nu:.2f} mrad, lengths {nl:.3f} mm",
        "identified - truth (max)": f"joints {ij:.4f} mm, tracks {iu:.3f} mrad, "
                                    f"lengths {il:.4f} mm",
        "identification time": f"{seconds:.2f} s",
        "true pose error before (RMS, twin's truth)": true_error_text(
            true_runs["before"].statistics),
        "true pose error after (RMS, twin's truth)": true_error_text(
            true_runs["after"].statistics),
        "why measured errors are larger": "each verification pose is measured by the CMM "
                                          "with the noise of its own plane fits",
    }
    ident = calibration.identifiability
    for key in ("rank", "condition", "scaled_condition", "numerical_rank"):
        value = ident.get(key)
        if isinstance(value, float):
            summary[f"identifiability: {key}"] = f"{value:.4g}"
        elif isinstance(value, (int, str)):
            summary[f"identifiability: {key}"] = str(value)
    if calibration.outliers:
        summary["outliers rejected"] = str(len(calibration.outliers))
    fit = calibration.statistics.get("pose_fit", {}).get("rms")
    if fit:
        summary["calibration-pose fit RMS"] = ", ".join(f"{k} {v:.3f}" for k, v in fit.items())
    return summary


def demo_report_data(twin, nominal, calibration, errors, true_runs, poses, verify, noise_um,
                     twin_seed, seconds):
    """The demo's report (``report.html.ReportData``): Tables I and II of the verification
    ``errors`` of :func:`verify_on_twin`, the twin's truth and :func:`demo_summary`."""
    return report_html.ReportData(
        nominal=nominal, identified=calibration.params, errors_before=errors["before"],
        errors_after=errors["after"], std=calibration.std, truth=twin.truth,
        pose_numbers=np.array(errors["pose_numbers"]), method=calibration.method,
        title="ThreePlanes demo: the embedded default robot on a digital twin",
        summary=demo_summary(twin, nominal, calibration, true_runs, poses=poses,
                             verify=verify, noise_um=noise_um, twin_seed=twin_seed,
                             seconds=seconds),
        adequacy=calibration.statistics.get("adequacy"))


def write_demo_files(out, data, twin, measured, nominal, calibration):
    """The report of ``data`` with its figures and the campaign's files in the folder
    ``out``: points.csv and motors.csv of ``measured`` (:func:`measure_twin`'s),
    nominal.json, calibrated.json and the twin's truth.json; all new or none (a
    caller's ``all_or_none`` block takes them in). Returns the report's path."""
    pose_numbers, h, measurements = measured
    with all_or_none():
        page = report_html.write_report(out, data)
        write_points_csv(os.path.join(out, "points.csv"), measurements)
        write_motors(os.path.join(out, "motors.csv"), pose_numbers, h)
        write_parameters(os.path.join(out, "nominal.json"), nominal)
        write_result(os.path.join(out, "calibrated.json"), calibration)
        write_parameters(os.path.join(out, "truth.json"), twin.truth)
    return page
