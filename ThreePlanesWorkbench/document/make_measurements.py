"""Make-functions of the ``ThreePlanes::Measurement`` objects: a campaign's measured poses
imported into a Session (a new one made when there is none), one object per pose, every
pose fitted and checked first (one transaction, :mod:`.changes`).

Typical use (``freecadcmd``)::

    from ThreePlanesWorkbench.document import make_measurements
    make_measurements.import_files(session, "points.csv", "motors.csv")
"""

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements
from ThreePlanesWorkbench.document.changes import new_object, recompute_checked, transaction
from ThreePlanesWorkbench.document.conversions import placement_from_matrix, vector
from ThreePlanesWorkbench.document.kinds import children, find, require_kind
from ThreePlanesWorkbench.document.make_result import mark_stale
from ThreePlanesWorkbench.document.objects import (PLANE_PROPERTY_PREFIX, MeasurementProxy,
                                                   SessionProxy)
from ThreePlanesWorkbench.document.make_session import make_session
from ThreePlanesWorkbench.document.session_contents import session_measurements, session_motors
from ThreePlanesWorkbench.engine.calibrate.pose_pairing import motors_table, pair_poses
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.poses import mean_transform
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors
from ThreePlanesWorkbench.usecases.pose_import_words import poses_text


def import_measurements(session, measurements, motors, replace=True, motors_source=None,
                        diagnostics=None):
    """Add the measured poses to a session: one Measurement object per pose.

    ``measurements`` are probe points with labels mapped to alpha/beta/gamma
    (``read_points(paths, plane_map)``); ``motors`` ``{pose: h}`` or
    ``(pose_numbers, h)`` as ``read_motors`` returns. Every pose is fitted
    and its frame checked BEFORE anything is added; any bad pose refuses the
    whole import. ``replace`` removes the session's previous measurements (in
    the same transaction); otherwise pose numbers must be new. Returns the
    Measurement objects, ordered by pose. What the pairing and the frames find odd
    goes to ``diagnostics`` (:class:`~ThreePlanesWorkbench.core.diagnostics.Diagnostics`;
    None: issued as warnings).
    """

    require_kind(session, SessionProxy.Type)
    doc = session.Document
    old = children(session, MeasurementProxy.Type)
    if not replace:
        known = {o.Pose for o in old}
        clash = sorted(known & set(measurements.poses()))
        if clash:
            raise InputError(f"already has the {poses_text(clash)} being added: number "
                             f"the new poses after {max(known)}, or replace the measurements",
                             element=session.Label)
        merged = Measurements(list(session_measurements(session).planes) +
                              list(measurements.planes))
        table = dict(session_motors(session))
        table.update(motors_table(motors))
        measurements, motors = merged, table
        old_objects = old
    else:
        old_objects = []
    measurements.require_planes()
    poses, h, is_home = pair_poses(measurements, motors, motors_source,
                                   diagnostics=diagnostics)
    mTp_by_pose = measured_frames(measurements, diagnostics=diagnostics)
    mTp = np.array([mTp_by_pose[p] for p in poses])
    home = mean_transform(mTp[is_home])
    home_placement = placement_from_matrix(home)
    by_pose = measurements.by_pose()
    settings = (bool(session.Compensated), float(session.ProbeRadius.Value))
    with transaction(doc, "Import measurements"):
        for obj in old if replace else []:
            doc.removeObject(obj.Name)
        if replace and old:
            mark_stale(session, f"its measurements were replaced by {len(poses)} poses")
        created = []
        for pose, row in zip(poses, h):
            if pose in {o.Pose for o in old_objects}:
                continue
            obj = new_object(doc, "App::FeaturePython", MeasurementProxy, "Measurement",
                       f"Pose {pose}")
            _fill_measurement(obj, pose, row, by_pose[pose], settings)
            session.addObject(obj)
            created.append(obj)
        for obj in old_objects + created:
            obj.HomeFrame = home_placement
        recompute_checked(doc, old_objects + created)
    return sorted(old_objects + created, key=lambda o: o.Pose)


def add_to_session(doc, session, nominal_args, measurements, motors, replace=True,
                   motors_source=None, diagnostics=None, plane_map="",
                   title="Import measurements"):
    """Add the measured poses to ``session``, or to a new session when it is None: ONE
    transaction named ``title`` (what Undo takes back), aborted on error.

    A new session takes ``nominal_args`` (``{"nominal", "robot", "nominal_source"}``, as
    the panels' nominal choice gives them), the chosen Robot's Planes, else the
    document's first Planes, and ``plane_map``; its poses replace nothing. The rest is
    :func:`import_measurements`'s. Returns ``(session, Measurement objects)``.
    """
    with transaction(doc, title):
        if session is None:
            robot = nominal_args["robot"]
            planes = find(doc, "ThreePlanes::Planes")
            session = make_session(
                doc, nominal_args["nominal"], robot=robot,
                planes=robot.Planes if robot is not None else (planes[0] if planes else None),
                nominal_source=nominal_args["nominal_source"], plane_map=plane_map)
            replace = True
        created = import_measurements(session, measurements, motors, replace=replace,
                                      motors_source=motors_source, diagnostics=diagnostics)
    return session, created


def import_files(session, points, motors, replace=True, diagnostics=None):
    """Read the CMM files and the motor displacements and import them (one transaction).

    ``points`` is a path or a list of paths (CSV, DMIS, QIF files or folders),
    read with the session's ``PlaneMap``; ``motors`` the motor displacements CSV.
    What the reading and the fits find odd goes to ``diagnostics``, as in
    :func:`import_measurements`.
    """
    require_kind(session, SessionProxy.Type)
    measurements = read_points(points, parse_plane_map(session.PlaneMap),
                               diagnostics=diagnostics)
    return import_measurements(session, measurements, read_motors(motors), replace=replace,
                               motors_source=motors, diagnostics=diagnostics)


def _fill_measurement(obj, pose, h, planes, settings):
    obj.Pose = int(pose)
    obj.MotorDisplacements = [float(v) for v in h]
    sources = sorted({p.source for p in planes.values() if p.source})
    obj.Source = ", ".join(sources)
    compensated, radius = settings
    first = next(iter(planes.values()))
    # The reader knows whether its points are compensated; the session setting
    # applies to files that cannot say (CSV).
    obj.Compensated = first.compensated and compensated
    obj.ProbeRadius = first.probe_radius if first.probe_radius else radius
    for name in PLANE_NAMES:
        pp = planes[name]
        prefix = PLANE_PROPERTY_PREFIX[name]
        setattr(obj, f"{prefix}Points", [vector(p) for p in pp.xyz])
        setattr(obj, f"{prefix}Vectors", [] if pp.ijk is None else [vector(v) for v in pp.ijk])
        setattr(obj, f"{prefix}Feature", [] if pp.fitted is None else
                [float(v) for v in np.concatenate([np.ravel(pp.fitted[0]),
                                                   np.ravel(pp.fitted[1])])])
