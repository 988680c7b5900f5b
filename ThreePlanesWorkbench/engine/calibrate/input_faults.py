"""Which input is at fault when measured poses and motor displacements do not fit.

A calibration that cannot fit its data blames, by default, the displacements
at the worst pose. Mistakes of the probe points look like that from
the fit's side, and are named here instead, with the file and line to fix:

- :func:`check_units_and_mirroring`: the whole campaign in the other unit,
  or its probe vectors reversed (every pose mirrored);
- :func:`check_file_units`: one file of several in the other unit (inches
  read as millimetres or the reverse), e.g. one DMIS file of twenty whose
  ``UNITS/MM`` line is wrong: the poses measured from it are scaled about the
  CMM's origin, which no correction of the whole campaign explains;
- :func:`check_points_on_their_planes`: mis-touched points, far off the plane
  the other points of the same plane and pose lie on, far more than the
  campaign's probe noise (every plane's residual tells it): such a plane
  turns its pose's frame, and the fit then fails at the poses, not at the
  points.

Lengths in mm.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import MM_PER_INCH
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.poses import relative_poses

#: A correction must explain the poses this many times better (RMS) to be named:
#: the nominal's own errors (~0.1 mm) stay far below a unit or mirror error (mm).
CORRECTION_GAIN = 10.0
#: The whole campaign is checked when its poses move at least this much (mm, largest
#: translation).
MIN_CHECK_MOTION_MM = 1.0
#: The mirror of a frame built from reversed plane normals: X kept, Y and Z reversed.
MIRROR = np.diag([1.0, -1.0, -1.0, 1.0])
#: Files tried one by one (the poses' worst misfits first, and the home files).
MAX_FILES_TRIED = 20
#: A plane whose RMS residual exceeds this many times the median of the
#: campaign's planes (each plane's RMS is about the probe noise, 1 um for a
#: good CMM; a mis-touch of a tenth of a millimetre on four points gives 40 um)...
OFF_PLANE_FACTOR = 20.0
#: ... and this (mm), so that a campaign of noise-free points names no plane.
OFF_PLANE_FLOOR_MM = 0.005


def joint_misfit(nominal, poses, predicted):
    """RMS (mm) per pose (K,) of the joint positions of ``poses`` against ``predicted``."""
    d = (np.einsum("kab,ib->kia", poses[:, :3, :3] - predicted[:, :3, :3], nominal.P)
         + (poses[:, :3, 3] - predicted[:, :3, 3])[:, None, :])
    return np.sqrt(np.mean(d ** 2, axis=(1, 2)))


def check_units_and_mirroring(nominal, measured_poses, predicted_poses, points_files=None):
    """Refuse points whose poses are those of the nominal scaled by 25.4 or mirrored.

    Two mistakes give poses that no calibration can fit, and the fit would then
    blame the data in general: points in inches read as millimetres (or the
    reverse), whose measured translations are 1/25.4 (25.4) times what the
    motors made while the rotations agree; and probe vectors reversed on all
    planes, which mirror every frame (bTp -> C bTp C, C = diag(1, -1, -1)).
    ``predicted_poses`` (K, 4, 4) are the nominal's forward kinematics at the
    poses' displacements, which predicts ``measured_poses`` (K, 4, 4) to about a
    tenth of a millimetre; when a correction explains the measured poses
    :data:`CORRECTION_GAIN` times better, the error names it. Raises
    :class:`InputError` naming the points' files; returns None otherwise.
    """
    T, M = np.asarray(predicted_poses), np.asarray(measured_poses)
    if not len(T) or np.max(np.abs(T[:, :3, 3])) < MIN_CHECK_MOTION_MM:
        return

    def misfit(poses):
        """RMS (mm) of the joint positions of ``poses`` against the prediction's."""
        return float(np.sqrt(np.mean(joint_misfit(nominal, poses, T) ** 2)))

    plain = misfit(M)
    for factor, label, units in ((MM_PER_INCH, "inches read as millimetres", "inch"),
                                 (1.0 / MM_PER_INCH, "millimetres read as inches", "mm")):
        scaled = M.copy()
        scaled[:, :3, 3] *= factor
        if misfit(scaled) * CORRECTION_GAIN < plain:
            raise InputError(f"the probe points look like {label}: the measured poses move "
                             f"{1 / factor:.4g} times as far as the motors make them while "
                             f"their rotations agree; give the points' units (--units "
                             f"{units}, or the units line of the file)", file=points_files)
    if misfit(MIRROR @ M @ MIRROR) * CORRECTION_GAIN < plain:
        raise InputError("the measured poses are the mirror images of those the motors make "
                         "(Y and Z reversed): the planes' normals point into the material; "
                         "the probe vectors i,j,k must be outward normals (negate them, or "
                         "leave them out)", file=points_files)


def check_file_units(nominal, mTp, is_home, predicted, reached, poses, measurements):
    """Refuse one points file (of several) whose lengths are in the other unit.

    ``mTp`` (K, 4, 4) are the measured platform frames in the CMM frame,
    ``is_home`` (K,) the home measurements, ``predicted`` (K, 4, 4) the
    nominal's forward kinematics at the displacements (``reached`` (K,) where
    it converged), ``poses`` the K pose numbers. A file read in the wrong
    unit scales its poses' frame origins about the CMM's origin by 25.4 (or
    1/25.4); when scaling back the poses of one file explains the measured
    poses :data:`CORRECTION_GAIN` times better, that file is named. Files are
    tried only when there are several; a campaign of one file is
    :func:`check_units_and_mirroring`'s. Raises :class:`InputError`.
    """
    files_of = {}
    for pp in measurements.planes:
        files_of.setdefault(pp.pose, set()).add(pp.source)
    files = sorted({f for sources in files_of.values() for f in sources if f})
    reached = np.asarray(reached, dtype=bool)
    if len(files) < 2 or not reached.any():
        return
    mTp = np.asarray(mTp, dtype=float)
    is_home = np.asarray(is_home, dtype=bool)
    keep = reached

    def overall(frames):
        return float(np.sqrt(np.mean(joint_misfit(
            nominal, relative_poses(frames, is_home)[keep], predicted[keep]) ** 2)))

    per_pose = joint_misfit(nominal, relative_poses(mTp, is_home)[keep], predicted[keep])
    plain = float(np.sqrt(np.mean(per_pose ** 2)))
    if plain < 1.0:  # a unit error moves a pose's origin by ~a robot's distance from it
        return
    order = np.argsort(-per_pose)
    numbers = np.asarray(poses)[keep]
    candidates = []
    # Home first: a home file in the other unit moves every pose, not its own.
    for p in [p for p, h in zip(poses, is_home) if h] + list(numbers[order]):
        for f in sorted(files_of.get(int(p), ())):
            if f and f not in candidates:
                candidates.append(f)
    for source in candidates[:MAX_FILES_TRIED]:
        rows = np.array([files_of.get(int(p)) == {source} for p in poses])
        if not rows.any() or rows.all():
            continue
        for factor, label, units in ((MM_PER_INCH, "inches read as millimetres", "inch"),
                                     (1.0 / MM_PER_INCH, "millimetres read as inches", "mm")):
            scaled = mTp.copy()
            scaled[rows, :3, 3] *= factor
            corrected = overall(scaled)
            if corrected * CORRECTION_GAIN < plain:
                shown = ", ".join(str(p) for p in np.asarray(poses)[rows][:5])
                raise InputError(
                    f"the probe points of this file look like {label}: read in "
                    f"{'inches' if units == 'inch' else 'millimetres'}, its pose(s) {shown} "
                    f"agree with the motor displacements as the other files' do (joint "
                    f"misfit {corrected:.3g} mm RMS instead of {plain:.3g} mm); correct the "
                    f"file's units line", file=source)


def points_off_their_planes(measurements):
    """The planes of four or more points whose RMS residual exceeds :data:`OFF_PLANE_FACTOR`
    times the median plane's (and :data:`OFF_PLANE_FLOOR_MM`): mis-touched points.

    Returns None when every plane is as flat as the others, else ``(text, file,
    line)``: what is wrong with the worst plane (its odd point's line when one
    point alone is off, else its first point's) and how many planes are so.
    """
    try:
        # Its diagnostics were told when the frames were built: not again.
        fits = measured_planes(measurements, diagnostics=Diagnostics())
    except InputError:
        return None
    by_pose = measurements.by_pose()
    entries = [(pose, label, fit) for pose, planes in fits.items()
               for label, fit in planes.items() if fit.n_points >= 4]
    if not entries:
        return None
    rms = np.array([float(fit.rms) for _, _, fit in entries])
    typical = float(np.median(rms))
    odd = np.flatnonzero(rms > max(OFF_PLANE_FACTOR * typical, OFF_PLANE_FLOOR_MM))
    if not odd.size:
        return None
    worst = int(odd[np.argmax(rms[odd])])
    pose, label, fit = entries[worst]
    point, distance = _odd_point(np.asarray(fit.xyz, dtype=float))
    source, line = by_pose[pose][label].where(0 if point is None else point)
    what = (f"this point is {distance:.3g} mm off the plane of its {fit.n_points - 1} others"
            if point is not None else
            f"its {fit.n_points} points are {float(fit.flatness):.3g} mm from lying on one "
            f"plane (from this line on; which point is off, {fit.n_points} points cannot tell)")
    poses = sorted({entries[k][0] for k in odd})
    text = (f"pose {pose}, plane {label}: {what}; {odd.size} of {len(entries)} planes (at "
            f"{len(poses)} pose{'s' if len(poses) > 1 else ''}) {'are' if odd.size > 1 else 'is'} "
            f"this far off flat (RMS residual up to {rms[worst]:.3g} mm, the median plane's "
            f"{typical:.2g} mm)")
    return text, source, line


def check_points_on_their_planes(measurements, failure):
    """Refuse mis-touched points (:func:`points_off_their_planes`) after a failed fit.

    Called when a calibration failed (``failure``, its :class:`InputError`): such
    points turn their poses, and they, not the displacements the fit named, are
    the input at fault. Raises :class:`InputError` naming the worst point's file
    and line; returns None when every plane is as flat as the others.
    """
    found = points_off_their_planes(measurements)
    if found is not None:
        text, source, line = found
        raise InputError(f"{text}: mis-touched points turn their poses, so the calibration "
                         f"could not fit ({failure.message}); remeasure or remove them",
                         file=source, line=line)


def _odd_point(xyz):
    """``(index, distance mm)`` of the one point of ``xyz`` (n, 3) off the plane of the
    others, or ``(None, None)`` when no single point is (n < 5: any three are a plane)."""
    n = len(xyz)
    if n < 5:
        return None, None
    best = None
    for k in range(n):
        others = np.delete(xyz, k, axis=0)
        centre = others.mean(axis=0)
        _, s, vt = np.linalg.svd(others - centre, full_matrices=False)
        rest = s[2] / np.sqrt(n - 1)
        if best is None or rest < best[0]:
            best = (rest, k, abs(float((xyz[k] - centre) @ vt[2])))
    rest, k, distance = best
    return (k, distance) if rest * OFF_PLANE_FACTOR < distance else (None, None)
