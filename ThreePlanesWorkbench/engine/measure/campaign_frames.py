"""The platform frame of every pose of a campaign, from its fitted planes (paper eqn 5).

``{pose: {alpha|beta|gamma: PlaneFit}}`` -> ``{pose: mTp (4, 4)}`` in the CMM
frame {m}, mm: all poses checked (``frames.check_frame_geometry``) and built
at once, messages naming the pose and its files; ``measured_frames`` runs the
whole way from ``Measurements`` (``campaign_planes.measured_planes`` first).
"""

import numpy as np

from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.frames import (NORMALS_CONDITION_WARNING,
                                                        DegenerateFrameError,
                                                        angles_text, check_frame_geometry,
                                                        platform_frame)
from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES


def frames_from_fits(fits, measurements=None, diagnostics=None):
    """``{pose: mTp}`` from ``{pose: {alpha|beta|gamma: PlaneFit}}``, checking each triple.

    Degenerate triples raise :class:`InputError`; ill-conditioned ones give
    one warning for the whole campaign (the worst pose and how many). All
    poses are checked and built at once (vectorised); when a plane is missing
    or a triple degenerate, pose by pose, to report the first such pose.
    """
    diagnostics = collector(diagnostics)
    poses = list(fits)
    if not poses or any(name not in fits[pose] for pose in poses for name in PLANE_NAMES):
        return _frames_pose_by_pose(fits, measurements, diagnostics)
    planes = [[fits[pose][name] for pose in poses] for name in PLANE_NAMES]
    points = [np.stack([fit.point for fit in plane]) for plane in planes]
    normals = [np.stack([fit.normal for fit in plane]) for plane in planes]
    try:
        geo = check_frame_geometry(*normals, warn_condition=False)
    except DegenerateFrameError:
        return _frames_pose_by_pose(fits, measurements, diagnostics)
    mTp = platform_frame(points[0], normals[0], points[1], normals[1], points[2], normals[2],
                         check=False)
    poor = geo["condition"] > NORMALS_CONDITION_WARNING
    if poor.any():
        k = int(np.argmax(np.where(poor, geo["condition"], -np.inf)))
        more = f" (and {int(poor.sum()) - 1} more poses)" if poor.sum() > 1 else ""
        diagnostics.warn(f"pose {poses[k]}{more}: the plane geometry amplifies probe noise (condition "
                         f"number {float(geo['condition'][k]):.1f} > {NORMALS_CONDITION_WARNING:g}; "
                         f"{angles_text(geo, k)})", file=_sources(measurements, poses[k]))
    return dict(zip(poses, mTp))


def _frames_pose_by_pose(fits, measurements, diagnostics):
    frames, poor = {}, []
    for pose, planes in fits.items():
        missing = [name for name in PLANE_NAMES if name not in planes]
        if missing:
            raise InputError(f"pose {pose}: plane {missing[0]} is missing (found "
                             f"{', '.join(sorted(planes))})", file=_sources(measurements, pose))
        a, b, g = (planes[name] for name in PLANE_NAMES)
        try:
            geo = check_frame_geometry(a.normal, b.normal, g.normal, warn_condition=False,
                                       where=lambda k: f"pose {pose}")
        except DegenerateFrameError as exc:
            raise InputError(exc.message, file=_sources(measurements, pose)) from None
        if geo["condition"] > NORMALS_CONDITION_WARNING:
            poor.append((float(geo["condition"]), pose, geo))
        frames[pose] = platform_frame(a.point, a.normal, b.point, b.normal, g.point, g.normal,
                                      check=False)
    if poor:
        condition, pose, geo = max(poor, key=lambda item: item[0])
        more = f" (and {len(poor) - 1} more poses)" if len(poor) > 1 else ""
        diagnostics.warn(f"pose {pose}{more}: the plane geometry amplifies probe noise (condition number "
                         f"{condition:.1f} > {NORMALS_CONDITION_WARNING:g}; {angles_text(geo, 0)})",
                         file=_sources(measurements, pose))
    return frames


def _sources(measurements, pose):
    if measurements is None:
        return None
    files = sorted({p.source for p in measurements.planes if p.pose == pose and p.source})
    return ", ".join(files) or None


def measured_frames(measurements, sigma=None, diagnostics=None):
    """``{pose: mTp (4, 4)}``: the platform frame of every pose, from its three fitted planes.

    ``measurements`` must have its labels mapped to alpha/beta/gamma
    (``core.plane_map.map_planes``). Raises :class:`InputError` (file and line) for
    bad points, a missing plane or a degenerate triple; tells ``diagnostics``
    (``core.diagnostics``) when a triple is ill-conditioned or the probe vectors
    look reversed.
    """
    return frames_from_fits(measured_planes(measurements, sigma=sigma, diagnostics=diagnostics),
                            measurements, diagnostics)

def measured_frames_of(measurements, poses, diagnostics=None):
    """mTp(k) (K, 4, 4) of ``poses``, the platform frames in the CMM frame (eqn 5)."""
    frames = measured_frames(measurements, diagnostics=diagnostics)
    return np.array([frames[p] for p in poses])
