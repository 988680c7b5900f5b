"""Verification of a calibration (paper section IV.B, Table II).

For a list of desired poses, the motor displacements come from the inverse
kinematics of the parameters under test (nominal before calibration,
identified after); the robot is driven there and the poses it reaches are
measured (CMM and eqn 6, or a digital twin's truth). The pose errors are
``reached - desired`` per pose-vector component: x, y, z in micrometres and
phi, theta, psi in arc-minutes (SPEC.md RPY convention), summarised by RMS,
maximum absolute value and 3-sigma.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import ARCMIN_PER_DEG, UM_PER_MM
from ThreePlanesWorkbench.engine.measure.poses import measured_relative_poses
from ThreePlanesWorkbench.engine.measure.rotations import matrix_to_pose, pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics

COMPONENTS = ("x", "y", "z", "phi", "theta", "psi")
UNITS = ("um", "um", "um", "'", "'", "'")
#: Factors from (mm, deg) pose-vector differences to (um, arc-minutes).
REPORT_SCALE = np.array([UM_PER_MM] * 3 + [ARCMIN_PER_DEG] * 3)


def _as_pose_vectors(poses):
    poses = np.asarray(poses, dtype=float)
    if poses.shape[-2:] == (4, 4):
        return matrix_to_pose(poses)
    if poses.shape[-1] != 6:
        raise ValueError(f"poses must be (..., 6) vectors or (..., 4, 4) transforms, "
                         f"not {poses.shape}")
    return poses


def pose_errors(desired, reached):
    """``reached - desired`` (..., 6): x, y, z in um and phi, theta, psi in arc-minutes.

    Both arguments are pose vectors (mm, deg) or bTp transforms. Angle
    differences are wrapped into (-180, 180] deg before scaling.
    """
    diff = _as_pose_vectors(reached) - _as_pose_vectors(desired)
    diff[..., 3:] = (diff[..., 3:] + 180.0) % 360.0 - 180.0
    return diff * REPORT_SCALE


def error_statistics(errors):
    """Per-component summary of pose errors (K, 6) in (um, arc-minutes).

    Returns a dict of (6,) arrays: ``rms``, ``max`` (largest absolute
    value), ``mean`` and ``three_sigma`` (3 x sample standard deviation about
    the mean, ddof = 1; NaN for one pose), plus ``count``.
    """
    errors = np.asarray(errors, dtype=float).reshape(-1, 6)
    k = len(errors)
    return {"count": k,
            "rms": np.sqrt(np.mean(errors ** 2, axis=0)),
            "max": np.max(np.abs(errors), axis=0),
            "mean": np.mean(errors, axis=0),
            "three_sigma": 3.0 * np.std(errors, axis=0, ddof=1) if k > 1 else np.full(6, np.nan)}


@dataclass
class Verification:
    """One verification run: the displacements sent and the errors found.

    ``desired``, ``reached`` (K, 6) pose vectors (mm, deg); ``h`` (K, 6) mm
    (None when the model is not known); ``errors`` (K, 6) in (um,
    arc-minutes); ``statistics`` from :func:`error_statistics`; ``poses`` the
    pose numbers of the rows, when they came from measurements.
    """

    desired: np.ndarray
    h: np.ndarray
    reached: np.ndarray
    errors: np.ndarray
    statistics: dict
    poses: list = None


def displacements_for(params, desired):
    """Motor displacements (K, 6) that ``params`` predicts for the desired poses.

    Raises :class:`~ThreePlanesWorkbench.engine.robot.kinematics.UnreachablePoseError`.
    """
    return inverse_kinematics(params, pose_to_matrix(_as_pose_vectors(desired)))


def verify(params, desired, measure):
    """Run the paper's verification: IK of ``params``, move, measure, compare.

    ``measure`` is a callable taking displacements (K, 6) and returning the
    reached poses (K, 6 pose vectors or K, 4, 4 bTp): a real robot and CMM
    session, or a digital twin.
    """
    desired = _as_pose_vectors(desired)
    h = displacements_for(params, desired)
    reached = _as_pose_vectors(measure(h))
    errors = pose_errors(desired, reached)
    return Verification(desired=desired, h=h, reached=reached, errors=errors,
                        statistics=error_statistics(errors))


def verify_measured(params, desired, measurements, home_poses=(0,), diagnostics=None):
    """The paper's verification with CMM measurements of the poses reached.

    ``desired`` is ``{pose number: pose vector (6,)}`` (mm, deg) of the poses
    the robot was driven to with the displacements of
    :func:`displacements_for` (``params``; None: not known, ``h`` is then
    None too); ``measurements`` holds the probe
    points of those poses and of at least one home measurement (pose numbers
    in ``home_poses``, taken at h = 0). The reached poses are bTp(k) by the
    three-planes method (eqns 5-6), relative to the measured home.
    Raises :class:`~ThreePlanesWorkbench.core.errors.InputError` for a desired pose
    without points or no home measurement.
    """
    measured = measurements.poses()
    homes = [p for p in measured if p in set(home_poses)]
    if not homes:
        raise InputError(f"verification needs a home measurement (pose "
                         f"{' or '.join(str(p) for p in home_poses)} at h = 0)")
    targets = sorted(p for p in desired if p not in homes)
    if not targets:
        raise InputError("the desired poses hold no pose besides home: nothing to verify")
    missing = [p for p in targets if p not in measured]
    if missing:
        more = f" ({len(missing)} of {len(targets)} desired poses)" if len(missing) > 1 else ""
        raise InputError(f"desired pose {missing[0]} has no probe points{more}")
    unused = [p for p in measured if p not in desired and p not in homes]
    if unused:
        # Points of poses nobody desired: a wrong desired file, or pose numbers shifted.
        shown = ", ".join(str(p) for p in unused[:5]) + (", ..." if len(unused) > 5 else "")
        files = sorted({pp.source for pp in measurements.planes
                        if pp.pose in set(unused) and pp.source})
        collector(diagnostics).warn(
            f"the probe points of pose(s) {shown} ({len(unused)} of {len(measured)} measured "
            f"poses) have no desired pose and are not verified",
            file=", ".join(files[:3]) + (", ..." if len(files) > 3 else "") or None)
    order = homes + targets
    bTp = measured_relative_poses(measurements, order, np.array([p in homes for p in order]),
                                  diagnostics)
    wanted = np.array([desired[p] for p in targets], dtype=float).reshape(-1, 6)
    reached = matrix_to_pose(bTp[len(homes):])
    errors = pose_errors(wanted, reached)
    return Verification(desired=wanted,
                        h=None if params is None else displacements_for(params, wanted),
                        reached=reached, errors=errors, statistics=error_statistics(errors),
                        poses=targets)


def comparison_table(before, after, statistic="rms"):
    """Text table in the style of the paper's Table II.

    ``before`` and ``after`` are statistics dicts (:func:`error_statistics`)
    or :class:`Verification` results; ``statistic`` is ``rms``, ``max`` or
    ``three_sigma``.
    """
    rows = []
    for label, stats in (("before", before), ("after", after)):
        stats = stats.statistics if isinstance(stats, Verification) else stats
        rows.append(np.asarray(stats[statistic]))
    title = {"rms": "root-mean-square", "max": "maximum", "three_sigma": "3-sigma"}[statistic]
    if statistic == "three_sigma" and min(_pose_count(r) for r in (before, after)) < 2:
        return (f"Pose errors, {title} (um, arc-minutes): not defined for a single pose "
                f"(a standard deviation needs two)\n")
    lines = [f"Pose errors, {title} (um, arc-minutes)",
             f"{'pose variable':<14}{'pre-calibration':>18}{'post-calibration':>18}{'ratio':>9}"]
    for j, (name, unit) in enumerate(zip(COMPONENTS, UNITS)):
        ratio = rows[0][j] / rows[1][j] if rows[1][j] > 0 else np.inf
        lines.append(f"{name + ' (' + unit + ')':<14}{rows[0][j]:>18.4f}{rows[1][j]:>18.4f}"
                     f"{ratio:>9.1f}")
    return "\n".join(lines) + "\n"


def _pose_count(stats):
    """The number of poses of a statistics dict or :class:`Verification`."""
    return (stats.statistics if isinstance(stats, Verification) else stats)["count"]


def summary_dict(stats):
    """JSON-ready form of :func:`error_statistics` (component names as keys)."""
    out = {"count": int(stats["count"]), "units": dict(zip(COMPONENTS, UNITS))}
    for key in ("rms", "max", "mean", "three_sigma"):
        out[key] = {c: float(v) for c, v in zip(COMPONENTS, stats[key])}
    return out


__all__ = ["pose_errors", "error_statistics", "Verification", "displacements_for", "verify",
           "verify_measured",
           "comparison_table", "summary_dict", "COMPONENTS", "UNITS"]
