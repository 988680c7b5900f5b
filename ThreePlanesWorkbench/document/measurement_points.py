"""A ``ThreePlanes::Measurement`` object's probe points as the engine's ``Measurements``
(in the CMM frame {m}, mm), and the planes and platform frame mTp fitted to them.

The Measurement's recompute refits them (:mod:`.objects`); a Session's calibration
reads every Measurement's points (:mod:`.session_contents`).
"""

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements, PlanePoints
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes


def measurement_points(obj):
    """The probe points of a Measurement object as engine :class:`Measurements` (one pose)."""
    out = Measurements()
    for name in PLANE_NAMES:
        prefix = name.capitalize()
        xyz = np.array([[v.x, v.y, v.z] for v in getattr(obj, f"{prefix}Points")]).reshape(-1, 3)
        ijk = np.array([[v.x, v.y, v.z] for v in getattr(obj, f"{prefix}Vectors")])
        feature = list(getattr(obj, f"{prefix}Feature"))
        fitted = (np.array(feature[:3]), np.array(feature[3:6])) if len(feature) == 6 else None
        if len(ijk) and len(ijk) != len(xyz):
            raise InputError(f"{obj.Label}: {len(ijk)} probe vectors for {len(xyz)} points "
                             f"of {name}", element=obj.Label)
        out.add(PlanePoints(pose=obj.Pose, label=name, xyz=xyz,
                            ijk=ijk.reshape(-1, 3) if len(ijk) else None,
                            source=obj.Source or obj.Label, fitted=fitted,
                            compensated=obj.Compensated,
                            probe_radius=float(obj.ProbeRadius.Value)))
    return out


def fit_measurement(obj):
    """``({plane: PlaneFit}, mTp (4, 4))`` of a Measurement object (engine.measure.campaign_*)."""
    points = measurement_points(obj)
    fits = measured_planes(points)
    mTp = frames_from_fits(fits, points)[obj.Pose]
    return fits[obj.Pose], mTp
